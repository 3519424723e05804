"""The evaluation's report folder: report.md (``markdown``), metrics.json (``metrics_json``) and the per-bin and
event figures (``figure_files``, PNG bytes from gan.evaluation.figures)."""

from __future__ import annotations

import json

import numpy as np

from ..data.labels import TRAITS
from ..data.saccades import MEASURES
from . import figures, realism_report
from .classifier import HEADS
from .measures import GAN_LABELS, JOINT_SETS, PROTOCOLS, SyntheticSet, bin_cells, nanmean, trait_bins
from .targets import BLINK_TOLERANCE, IS_TOLERANCE, PAPER

FIGURES = ("eval_gaze.png", "eval_pupil.png", "eval_blinks.png", "eval_events.png", "eval_traces.png")


def figure_files(
    real: np.ndarray,
    bins: np.ndarray,
    sets: dict[str, SyntheticSet],
    found_events: dict,
    blink_rates: dict,
    windows: int,
    seed: int,
) -> dict[str, bytes]:
    """The PNG figures but the traces: mean gaze and pupil per trait and bin (at most ``windows`` real windows
    drawn at random beside the trait models, or the joint model where a trait model is missing), blink rates,
    event histograms. found_events: gan.evaluation.measures.events's result."""
    rng = np.random.default_rng([seed, 3])
    use_trait_models = all(trait in sets for trait in TRAITS) or "joint" not in sets
    real_by_bin, synthetic_by_bin = {trait: {} for trait in TRAITS}, {trait: {} for trait in TRAITS}
    for cell in trait_bins(bins, sets, every=True):
        real_by_bin[cell.trait][cell.bin] = real[rng.permutation(np.flatnonzero(cell.real))[:windows]]
        for s, mask in cell.synthetic:
            if s.name == (cell.trait if use_trait_models else "joint"):
                synthetic_by_bin[cell.trait][cell.bin] = s.windows[mask]
    source = "trait model" if use_trait_models else "joint model"
    histograms = {}
    for view, found in found_events.items():
        histograms[view] = {}
        for measure in MEASURES:
            pooled = {"real": found["real"][measure][0]}
            traits = [found[t][measure][0] for t in TRAITS if t in found]
            if traits:
                pooled["trait models"] = np.concatenate(traits)
            pooled |= {label: found[name][measure][0] for name, label in JOINT_SETS.items() if name in found}
            pooled["baseline"] = found["baseline"][measure][0]
            histograms[view][measure] = pooled
    return {
        "eval_gaze.png": figures.mean_traces(real_by_bin, synthetic_by_bin, ("x", "y"), source),
        "eval_pupil.png": figures.mean_traces(real_by_bin, synthetic_by_bin, ("pupil (mm)",), source),
        "eval_blinks.png": figures.blink_rates(blink_rates),
        "eval_events.png": figures.event_histograms(histograms, MEASURES),
    }


def _clean(value):
    """JSON-ready: numpy scalars to Python, NaN and infinities to None, floats rounded to 4 places."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, (np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (float, np.floating)):
        return round(float(value), 4) if np.isfinite(value) else None
    return value


def metrics_json(metrics: dict) -> bytes:
    """metrics.json: ``_clean``'s metrics, indented one space, with a final newline."""
    return (json.dumps(_clean(metrics), indent=1, allow_nan=False) + "\n").encode()


def _f(value, digits: int = 2) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)] + [
        "| " + " | ".join(row) + " |" for row in rows
    ]


def protocol_table(scores: dict) -> list[str]:
    """The Table 1 comparison of one protocol: inception scores and accuracies per head."""
    real, synthetic = scores["real"], scores["synthetic"]

    def row(label, values, digits=2):
        return [label] + [_f(v, digits) for v in values]

    def of(name, key):  # per head, a synthetic set's score (None where the set is absent)
        return [synthetic.get(name, {}).get(h, {}).get(key) for h in HEADS]

    trait_models = {
        key: [synthetic.get(h, {}).get(h, {}).get(key) for h in TRAITS] + [None]
        for key in ("inception_score", "accuracy")
    }
    rows = [
        row("paper: synthetic IS", [PAPER["synthetic"][h] for h in HEADS]),
        row("paper: real test IS", [PAPER["real test"][h] for h in HEADS]),
        row("real test IS", [real[h]["inception_score"] for h in HEADS]),
        row("synthetic IS, trait models", trait_models["inception_score"]),
        *[row(f"synthetic IS, {label}", of(name, "inception_score")) for name, label in JOINT_SETS.items()],
        row("procedural baseline IS (no personality)", of("baseline", "inception_score")),
        row("real test accuracy", [real[h]["accuracy"] for h in HEADS], 3),
        row("majority-class accuracy", [real[h]["majority"] for h in HEADS], 3),
        row("chance", [real[h]["chance"] for h in HEADS], 3),
        row("accuracy on the requested bin, trait models", trait_models["accuracy"], 3),
        *[
            row(f"accuracy on the requested bin, {label}", of(name, "accuracy"), 3)
            for name, label in JOINT_SETS.items()
        ],
    ]
    return _table(["", *HEADS], rows)


def blink_table(rates: dict) -> list[str]:
    """Blinks per minute per trait and bin: real, each GAN source, baseline."""
    sources = ["real", *GAN_LABELS, "baseline"]
    rows = [[trait, letter] + [_f(row.get(source), 1) for source in sources] for trait, letter, row in bin_cells(rates)]
    return _table(["trait", "bin", *[f"{s} (blinks/min)" for s in sources]], rows)


def distribution_summary(distributions: dict, targets: dict) -> list[str]:
    """Per view and measure: the real median and each source's mean W1 over the cells; the cells each GAN source
    wins against the baseline."""
    rows = []
    for view, found in distributions.items():
        for measure, unit in MEASURES.items():
            means = found["mean_w1"][measure]
            medians = [per_measure[measure]["real_median"] for _, _, per_measure in bin_cells(found["per_bin"])]
            rows.append(
                [view, f"{measure.replace('_', ' ')} ({unit})", _f(nanmean(medians), 3)]
                + [_f(means[label], 3) for label in (*GAN_LABELS, "baseline")]
            )
        judged = targets[view]
        wins = [
            f"{judged[label]['closer']} of {judged[label]['cells']}" if label in judged else "-" for label in GAN_LABELS
        ]
        rows.append([view, "cells (trait, bin, measure) closer to the real data than the baseline's", ""] + wins + [""])
    header = [
        "view",
        "measure",
        "real median (mean over bins)",
        *[f"W1 {label}" for label in GAN_LABELS],
        "W1 baseline",
    ]
    return _table(header, rows)


def distribution_detail(distributions: dict) -> list[str]:
    """Per view, W1 per trait, bin, measure and source."""
    lines = []
    for view, found in distributions.items():
        short = {
            "trait model": "trait",
            "joint model": "joint",
            "joint model (data codes)": "joint (data)",
            "baseline": "base",
        }
        header = ["trait", "bin"] + [
            f"{m.split('_')[0]} {m.split('_')[1][:3]}: {short[label]}" for m in MEASURES for label in short
        ]
        rows = [
            [trait, letter] + [_f(cells[m].get(label), 3) for m in MEASURES for label in short]
            for trait, letter, cells in bin_cells(found["per_bin"])
        ]
        lines += [f"**{view}** (Wasserstein-1; deg for saccade amplitude, s otherwise)", "", *_table(header, rows), ""]
    return lines


def _verdicts(targets: dict) -> list[str]:
    lines = []
    for protocol in PROTOCOLS:
        checks = targets["inception_score"].get(protocol, {})
        detail = ", ".join(f"{k} {v['ratio']:.2f}x" for k, v in checks.items())
        lines.append(
            f"- Synthetic IS within ±{IS_TOLERANCE:.0%} of the real test IS ({protocol}): "
            f"{sum(v['met'] for v in checks.values())} of {len(checks)} (ratios: {detail})."
        )
        recognised = targets["recognition"].get(protocol, {})
        detail = ", ".join(f"{k} {v['synthetic']:.3f} vs {v['real']:.3f}" for k, v in recognised.items())
        lines.append(
            f"- Requested bin recognised at least as often as real test windows ({protocol}): "
            f"{sum(v['met'] for v in recognised.values())} of {len(recognised)} ({detail})."
        )
    for label, per_trait in targets["blink_rate"].items():
        detail = ", ".join(
            f"{t} {v['max_deviation']:.0%}" + ("" if v["same_order"] else " order differs")
            for t, v in per_trait.items()
        )
        lines.append(
            f"- Blink rate within ±{BLINK_TOLERANCE:.0%} per bin and same ordering ({label}): "
            f"{sum(v['met'] for v in per_trait.values())} of {len(per_trait)} traits "
            f"(largest deviation: {detail})."
        )
    for view, per_label in targets["distributions"].items():
        for label, verdict in per_label.items():
            lines.append(
                f"- {label.capitalize()} closer to the real data than the baseline ({view}): "
                f"{verdict['closer']} of {verdict['cells']} trait-bin-measure cells "
                f"({'met' if verdict['met'] else 'not met'}: the target is most)."
            )
    return lines


def markdown(metrics: dict) -> str:
    """report.md: setup, both protocols' tables, blink rates, distributions, targets, figures."""
    lines = _setup(metrics)
    for protocol in PROTOCOLS:
        lines += [f"## Protocol: {protocol}", ""] + protocol_table(metrics["protocols"][protocol]) + [""]
    lines += ["## Blink rate per trait and bin", ""] + blink_table(metrics["blink_rates"]) + [""]
    lines += _collapse_sections(metrics)
    lines += ["## Distributions (event detector: gan.data.saccades; raw windows, and after the animation's filter)", ""]
    lines += distribution_summary(metrics["distributions"], metrics["targets"]["distributions"]) + [""]
    lines += distribution_detail(metrics["distributions"])
    lines += [
        "## Realism as a viewer sees it (gan.evaluation.realism)",
        "",
        (
            "The recordings through the animation view (a 5-frame median on gaze and pupil and a 150 ms mean on the "
            "pupil take the tracker's spikes and pupil noise out), each model's windows as its exported file plays "
            "them (the event model renders through the same view, the paper model's gaze plays through the export's "
            "clean-up filter), the baseline through the view; joint models with the real windows' codes, the "
            "baseline given random real windows' bins."
        ),
        "",
    ]
    lines += realism_report.markdown(metrics["realism"])
    lines += ["## Targets", ""] + _verdicts(metrics["targets"]) + [""]
    lines += ["## Figures", ""] + [f"![{name}]({name})" for name in FIGURES] + [""]
    return "\n".join(lines)


def _setup(metrics: dict) -> list[str]:
    """The report's title and its first paragraphs: the data, models, synthetic sets and run, and the protocols."""
    config, data = metrics["config"], metrics["data"]
    return [
        "# Evaluation report",
        "",
        f"Data: {data['windows']} windows (300 frames, 5 s, every 60 frames, blink-aware filter) from "
        f"{len(data['used'])} participants ({len(data['skipped'])} skipped). Models: {', '.join(metrics['models'])}. "
        "Synthetic windows: "
        + ", ".join(f"{k} {v}" for k, v in metrics["synthetic_sets"].items())
        + f" (conditions uniform per trait, as the paper's code drew them). Seed {config['seed']}, classifier epochs "
        f"{config['epochs']}, torch threads {metrics['threads']}, wall time {metrics['wall_time_s']:.0f} s.",
        "",
        (
            f"Protocols: **paper** — one random window split, {config['test_fraction']:.0%} of the windows for test "
            "(the paper's code: 1 %, half of it for validation); test windows overlap training windows of the same "
            f"participants. **participant-disjoint** — {config['folds_used']} grouped folds over participants; every "
            "real window is scored by the classifier that never saw its participant, synthetic windows by every fold's "
            "classifier (pooled)."
        ),
        "",
    ]


def _collapse_sections(metrics: dict) -> list[str]:
    """The two mode-collapse sections: the spread between windows and the mean-curve movement, each a table."""
    lines = [
        "## Spread between windows (mode collapse)",
        "",
        (
            "Standard deviation over windows at each frame, averaged over the frames and the 15 trait bins (the "
            'baseline: over its pooled windows; "within one code": over the windows of one joint code, averaged '
            "over codes)."
        ),
        "",
    ]
    lines += _table(
        ["source", "x", "y", "pupil (mm)"],
        [[source] + [_f(v, 3) for v in values] for source, values in metrics["spread"].items()],
    ) + [""]
    lines += [
        "## Shared trajectory (mean-curve movement)",
        "",
        (
            f"Standard deviation over the frames of the mean over at most {metrics['config']['windows']} windows of a "
            "trait bin (real windows drawn at random), averaged over the 15 bins: real windows start at arbitrary "
            "times, so their mean curve is flat up to sampling noise; windows that share one trajectory move it."
        ),
        "",
    ]
    lines += _table(
        ["source", "x", "y", "pupil (mm)"],
        [[source] + [_f(v, 4) for v in values] for source, values in metrics["mean_curve_movement"].items()],
    ) + [""]
    return lines
