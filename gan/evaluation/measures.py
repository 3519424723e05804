"""The evaluation's numbers: classifier protocols, events, blink rate, spread, mean-curve movement, distributions.

Windows are raw (n, 300, 4): x, y (device space), pupil (mm), blink (0/1) at 60 Hz. Bins are (n, 5), one column
per trait of TRAITS: 0 low, 1 medium, 2 high, -1 where a synthetic set requested none. Per-bin measures walk
``trait_bins``: every trait bin that real windows have, with the synthetic sets that speak for it (the trait's model
and the joint sets); the baseline has no personality, so its one pooled set stands beside every bin.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from ..data.labels import BIN_LETTERS, JOINT, TRAITS
from ..data.saccades import MEASURES, detect
from ..data.stats import blinks_per_minute
from ..data.windows import labels_for
from .classifier import HEADS, targets, train_classifier
from .metrics import accuracy, inception_score, mean_curve_movement, wasserstein_1

VIEWS = {"raw": False, "filtered": True}  # event detection on the windows as they are / after gazeexport's filter
PROTOCOLS = ("paper", "participant-disjoint")
JOINT_SETS = {"joint": "joint model", "joint-data": "joint model (data codes)"}  # set name -> label
GAN_LABELS = ("trait model", *JOINT_SETS.values())


@dataclass(frozen=True, eq=False)
class SyntheticSet:
    """One synthetic set: raw ``windows`` (n, 300, 4) and the ``bins`` (n, 5) each was requested with.

    name: a trait letter (that trait's model), a JOINT_SETS name, or "baseline" (every bin -1)."""

    name: str
    windows: np.ndarray
    bins: np.ndarray

    @property
    def label(self) -> str:
        """What the tables call it: "trait model", a JOINT_SETS label, or "baseline"."""
        return "trait model" if self.name in TRAITS else JOINT_SETS.get(self.name, self.name)


@dataclass(frozen=True, eq=False)
class TraitBin:
    """One bin of one trait: masks over the real windows and over each synthetic set that speaks for the trait."""

    trait: str
    bin: int  # 0 low, 1 medium, 2 high
    real: np.ndarray  # (n real,) bool
    synthetic: tuple[tuple[SyntheticSet, np.ndarray], ...]  # (set, (n set,) bool): trait model, then joint sets

    @property
    def letter(self) -> str:
        return BIN_LETTERS[self.bin]


def trait_bins(bins: np.ndarray, sets: dict[str, SyntheticSet], every: bool = False) -> Iterator[TraitBin]:
    """The trait bins in TRAITS order, bins low to high: those real windows (``bins``) have, or ``every`` one."""
    for index, trait in enumerate(TRAITS):
        speaking = [s for s in sets.values() if s.name == trait or s.name in JOINT_SETS]
        for b in range(3):
            real = bins[:, index] == b
            if every or real.any():
                yield TraitBin(trait, b, real, tuple((s, s.bins[:, index] == b) for s in speaking))


def bin_cells(per_trait: dict) -> Iterator[tuple[str, str, dict]]:
    """(trait, bin letter, cell) of a {trait: {bin letter: cell}} result."""
    for trait, by_bin in per_trait.items():
        for letter, cell in by_bin.items():
            yield trait, letter, cell


def nanmean(values) -> float | None:
    """The mean of the finite values (None counts as missing); None when there are none."""
    kept = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(kept)) if kept else None


def _mode(labels: np.ndarray) -> int:
    return int(np.bincount(labels[labels >= 0]).argmax())


def protocol(
    name: str,
    splits,
    real,
    bins,
    owners,
    joint_classes,
    sets: dict[str, SyntheticSet],
    epochs: int,
    seed: int,
    progress: bool,
) -> dict:
    """Scores of one protocol: per head, real test windows and every synthetic set.

    splits: (train, test) window indices per classifier (classifier k trains with seed + k); synthetic windows are
    scored by every classifier, pooled. Per head: inception score, accuracy on the true or requested bin, and for the
    real windows the majority-class accuracy (the training side's most common class) and chance (1 / outputs)."""
    real_p, real_t, majority = ({h: [] for h in HEADS} for _ in range(3))
    synthetic_p = {s: {h: [] for h in HEADS} for s in sets}
    for k, (train, test) in enumerate(splits):
        classifier = train_classifier(
            real[train],
            bins[train],
            joint_classes,
            epochs,
            seed + k,
            progress,
            desc=f"{name} classifier {k + 1}/{len(splits)}",
        )
        predicted = classifier.predict(real[test])
        truth, known = targets(bins[test], joint_classes), targets(bins[train], joint_classes)
        for h in HEADS:
            real_p[h].append(predicted[h])
            real_t[h].append(truth[h])
            majority[h].append(np.full(len(test), _mode(known[h])))
        for s in sets.values():
            for h, probabilities in classifier.predict(s.windows).items():
                synthetic_p[s.name][h].append(probabilities)
    return {
        "classifiers": len(splits),
        "train_windows": [len(train) for train, _ in splits],
        "test_participants": [np.unique(owners[test]).tolist() for _, test in splits],
        "real": _real_scores(real_p, real_t, majority),
        "synthetic": {
            s.name: _synthetic_scores(synthetic_p[s.name], targets(s.bins, joint_classes), len(splits), len(s.windows))
            for s in sets.values()
        },
    }


def _real_scores(predicted: dict, truth: dict, majority: dict) -> dict:
    """Per head: the inception score, accuracy, majority-class accuracy and chance of the real test windows, from
    each classifier's predicted probabilities, true classes (-1: none) and majority guesses (lists, by head)."""
    scores = {}
    for h in HEADS:
        p, t, m = (np.concatenate(parts[h]) for parts in (predicted, truth, majority))
        ok = t >= 0
        scores[h] = {
            "inception_score": inception_score(p),
            "accuracy": accuracy(p[ok], t[ok]),
            "majority": float(np.mean(m[ok] == t[ok])),
            "chance": 1 / p.shape[1],
            "windows": len(p),
        }
    return scores


def _synthetic_scores(predicted: dict, wanted: dict, classifiers: int, windows: int) -> dict:
    """Per head: the inception score and accuracy on the requested class (``wanted``: -1 where none was
    requested; None when none was) of a synthetic set's ``windows``, each scored by every classifier."""
    scores = {}
    for h in HEADS:
        p, t = np.concatenate(predicted[h]), np.tile(wanted[h], classifiers)
        ok = t >= 0
        scores[h] = {
            "inception_score": inception_score(p),
            "accuracy": accuracy(p[ok], t[ok]) if ok.any() else None,
            "scored": int(ok.sum() // classifiers),
            "windows": windows,
        }
    return scores


def events(real: np.ndarray, sets: dict[str, SyntheticSet], progress: bool) -> dict:
    """{view: {"real" or set name: gan.data.saccades measures}}."""
    sources = {"real": real} | {s.name: s.windows for s in sets.values()}
    jobs = [(view, source) for view in VIEWS for source in sources]
    result = {view: {} for view in VIEWS}
    for view, source in tqdm(jobs, desc="events", disable=not progress, leave=False):
        result[view][source] = detect(sources[source], filtered=VIEWS[view]).measures()
    return result


def _spread(windows: np.ndarray) -> np.ndarray:
    """[x, y, pupil]: the standard deviation over windows at each frame, averaged over frames."""
    return windows[..., :3].std(axis=0).mean(axis=0)


def spread(real: np.ndarray, bins: np.ndarray, sets: dict[str, SyntheticSet]) -> dict:
    """Between-window spread of x, y, pupil, {source: [x, y, pupil]}: the mean over trait bins, and within one
    joint code (weighted by its windows). Mode collapse shows as a spread near 0."""
    per_source = {"real": [], **{label: [] for label in GAN_LABELS}}
    for cell in trait_bins(bins, sets):
        per_source["real"].append(_spread(real[cell.real]))
        for s, mask in cell.synthetic:
            per_source[s.label].append(_spread(s.windows[mask]))
    result = {source: np.mean(values, axis=0).tolist() for source, values in per_source.items() if values}
    result["baseline"] = _spread(sets["baseline"].windows).tolist()
    coded = {"real, within one code": (real, bins)}
    if "joint-data" in sets:
        coded[f"{JOINT_SETS['joint-data']}, within one code"] = (sets["joint-data"].windows, sets["joint-data"].bins)
    for source, (windows, codes) in coded.items():  # the same, per joint code (weighted by its windows)
        _, classes = np.unique(labels_for(codes, JOINT), return_inverse=True)
        groups = [group for group in (windows[classes == c] for c in range(classes.max() + 1)) if len(group) > 1]
        result[source] = np.average([_spread(g) for g in groups], axis=0, weights=[len(g) for g in groups]).tolist()
    return result


def curve_movement(real: np.ndarray, bins: np.ndarray, sets: dict[str, SyntheticSet], windows: int, seed: int) -> dict:
    """{source: [x, y, pupil]}: metrics.mean_curve_movement of at most ``windows`` windows per trait bin (real
    windows drawn at random, so that sampling noise is alike), averaged over the bins."""
    rng = np.random.default_rng(seed)
    per_source = {"real": [], **{label: [] for label in GAN_LABELS}}
    for cell in trait_bins(bins, sets):
        chosen = np.flatnonzero(cell.real)
        picked = rng.choice(chosen, size=min(len(chosen), windows), replace=False)
        per_source["real"].append(mean_curve_movement(real[picked, :, :3]))
        for s, mask in cell.synthetic:
            per_source[s.label].append(mean_curve_movement(s.windows[mask][:windows, :, :3]))
    result = {source: np.mean(values, axis=0).tolist() for source, values in per_source.items() if values}
    result["baseline"] = mean_curve_movement(sets["baseline"].windows[:windows, :, :3]).tolist()
    return result


def blink_rates(real: np.ndarray, bins: np.ndarray, sets: dict[str, SyntheticSet]) -> dict:
    """{trait: {bin letter: {source: blinks per minute}}} for the bins real windows have."""
    pooled = blinks_per_minute(sets["baseline"].windows[..., 3])
    result = {trait: {} for trait in TRAITS}
    for cell in trait_bins(bins, sets):
        row = {"real": blinks_per_minute(real[cell.real, :, 3])}
        for s, mask in cell.synthetic:
            row[s.label] = blinks_per_minute(s.windows[mask, :, 3])
        row["baseline"] = pooled
        result[cell.trait][cell.letter] = row
    return result


def distributions(found_events: dict, bins: np.ndarray, sets: dict[str, SyntheticSet]) -> dict:
    """Per view: Wasserstein-1 per trait, bin and measure (trait model, joint sets, baseline vs real) and their mean
    over the cells. found_events: ``events``'s result."""
    result = {}
    for view, found in found_events.items():
        cells = {trait: {} for trait in TRAITS}
        for cell in trait_bins(bins, sets):
            per_measure = cells[cell.trait][cell.letter] = {}
            for measure in MEASURES:
                values, windows = found["real"][measure]
                real = values[cell.real[windows]]
                entry = {"real_samples": len(real), "real_median": float(np.median(real)) if len(real) else None}
                for s, mask in cell.synthetic:
                    ours, where = found[s.name][measure]
                    entry[s.label] = wasserstein_1(real, ours[mask[where]])
                entry["baseline"] = wasserstein_1(real, found["baseline"][measure][0])
                per_measure[measure] = entry
        summary = {}
        for measure in MEASURES:
            flat = [per_measure[measure] for _, _, per_measure in bin_cells(cells)]
            summary[measure] = {
                label: nanmean([entry.get(label) for entry in flat]) for label in (*GAN_LABELS, "baseline")
            }
        result[view] = {"per_bin": cells, "mean_w1": summary}
    return result
