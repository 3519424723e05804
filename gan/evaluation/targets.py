"""The evaluation's pass/fail judgements (issue 6's targets), and the seed paper's Table 1 they are read beside."""

from __future__ import annotations

import numpy as np

from ..data.labels import TRAITS
from .classifier import HEADS
from .measures import GAN_LABELS, JOINT_SETS, bin_cells

PAPER = {  # the seed paper's Table 1
    "synthetic": {"O": 2.38, "C": 2.25, "E": 2.56, "A": 2.41, "N": 2.56, "joint": 6.23},
    "real test": {"O": 2.87, "C": 2.63, "E": 2.88, "A": 2.78, "N": 2.89, "joint": 15.62},
}
IS_TOLERANCE = 0.15  # target: synthetic IS within this share of the real test IS
BLINK_TOLERANCE = 0.25  # target: synthetic blink rate within this share of the real one, per bin


def judge(metrics: dict) -> dict:
    """Each target, per protocol and model, with the numbers it was judged on; metrics: the protocols, blink
    rates and distributions of gan.evaluation.measures."""
    result = {"inception_score": {}, "recognition": {}, "blink_rate": {}, "distributions": {}}
    for protocol, scores in metrics["protocols"].items():
        result["inception_score"][protocol], result["recognition"][protocol] = _classifier_targets(scores)
    for label in GAN_LABELS:
        per_trait = _blink_targets(metrics["blink_rates"], label)
        if per_trait:
            result["blink_rate"][label] = per_trait
    for view, found in metrics["distributions"].items():
        result["distributions"][view] = {}
        for label in GAN_LABELS:
            verdict = _distribution_target(found, label)
            if verdict is not None:
                result["distributions"][view][label] = verdict
    return result


def _classifier_targets(scores: dict) -> tuple[dict, dict]:
    """(inception score within IS_TOLERANCE of the real test windows', accuracy on the requested bin at
    least the real windows'), each by model and head, for one protocol's scores (the baseline left out)."""
    checks, recognised = {}, {}
    for name in scores["synthetic"]:
        if name == "baseline":
            continue
        heads = [name] if name in TRAITS else list(HEADS)
        for head in heads:
            key = f"{name} model" if name in TRAITS else f"{JOINT_SETS[name]}, {head} head"
            synthetic, real = scores["synthetic"][name][head], scores["real"][head]
            ratio = synthetic["inception_score"] / real["inception_score"]
            checks[key] = {
                "synthetic": synthetic["inception_score"],
                "real": real["inception_score"],
                "ratio": ratio,
                "met": bool(abs(ratio - 1) <= IS_TOLERANCE),
            }
            if synthetic["accuracy"] is not None:
                recognised[key] = {
                    "synthetic": synthetic["accuracy"],
                    "real": real["accuracy"],
                    "met": bool(synthetic["accuracy"] >= real["accuracy"]),
                }
    return checks, recognised


def _blink_targets(blink_rates: dict, label: str) -> dict:
    """By trait: the model ``label``'s blink rate within BLINK_TOLERANCE of the real one in every bin, in the
    same order over the bins (traits whose bins have no rate for ``label`` left out)."""
    per_trait = {}
    for trait, rows in blink_rates.items():
        letters = [letter for letter, row in rows.items() if row.get(label) is not None]
        if not letters:
            continue
        real = np.array([rows[letter]["real"] for letter in letters])
        ours = np.array([rows[letter][label] for letter in letters])
        deviation = float(np.max(np.abs(ours / real - 1)))
        same = bool(np.array_equal(np.argsort(real), np.argsort(ours)))
        per_trait[trait] = {
            "max_deviation": deviation,
            "same_order": same,
            "met": bool(deviation <= BLINK_TOLERANCE and same),
        }
    return per_trait


def _distribution_target(found: dict, label: str) -> dict | None:
    """Whether the model ``label`` is closer to the real data than the baseline in most trait-bin-measure
    cells of one view's distributions (cells without finite distances left out); None when no cell has one."""
    pairs = [
        (entry.get(label), entry["baseline"])
        for _, _, per_measure in bin_cells(found["per_bin"])
        for entry in per_measure.values()
    ]
    pairs = [(a, b) for a, b in pairs if a is not None and np.isfinite(a) and np.isfinite(b)]
    if not pairs:
        return None
    wins = sum(a < b for a, b in pairs)
    return {"closer": wins, "cells": len(pairs), "met": bool(wins > len(pairs) / 2)}
