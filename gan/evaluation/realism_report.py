"""Realism of synthetic sources next to the recordings: numbers (``compare``) and markdown (``markdown``).

Used by ``gazeexport evaluate`` (gan.evaluation) and ``benchmarks/realism.py``. Everything is compared as a
viewer sees it: the recordings through gan.data.animation_view (``compare`` views both references), and a source as
(windows as seen, their (n, 5) bins): a model's as its exported file plays them (gan.sampling.as_played), the
procedural baseline's through the view, as the recordings whose steps it draws. A source without personality
(the baseline) gets the bins of random real windows, so its per-bin cells compare it with every bin. The
source named ``baseline`` is what the event distances count against. All measures are realism's
(gan.evaluation), but the two-sample test: two_sample's boosted trees on rich_features,
against each real reference (``bridged``: the windows compared everywhere else, losses up to 0.2 s
bridged; ``well-tracked``: windows with no loss, when given), folded by participant, with the
real-vs-real control (two halves of the reference's participants) beside it. Each synthetic window is
an independent draw, so the synthetic windows are dealt to the reference's participants' folds in turn.
``TARGETS`` are the bars docs/realism.md states.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.errors import InputError

from ..data.animation_view import animation_view
from ..data.saccades import MEASURES
from ..data.windows import WELL_TRACKED, make_windows
from . import rich_features, two_sample
from .realism import event_distances, main_sequence, peak_speed, per_bin_summary, real_floor, realism, saccades

REALISM_ROWS = {  # gan.evaluation.realism.realism key -> row label
    "border": "border (fraction of frames within 0.02 of an edge)",
    "spread_x": "spread x (median per-window std, device)",
    "spread_y": "spread y (median per-window std, device)",
    "step_p50": "gaze step p50 (device)",
    "step_p90": "gaze step p90 (device)",
    "still": "still (fraction of steps < 0.005)",
    "pupil_step_p50": "pupil step p50 (mm)",
    "pupil_step_p90": "pupil step p90 (mm)",
    "pupil_step_p99": "pupil step p99 (mm)",
}
FOLDS = 5  # participant-grouped folds of the two-sample test (fewer when there are fewer participants)
TARGETS = (
    "boosted two-sample accuracy <= 0.65 against both references; border <= 2 x real; step p50 and p90 within "
    "30 % of real; still within 25 % of real; pupil step p99 <= 0.1 mm; event cells closer than the baseline "
    ">= 45 of 60; main-sequence slope and intercept within 15 % of real; per bin: blink rate within 10 %, "
    "mean x and y within 0.05, pupil within 0.15 mm"
)


def well_tracked_reference(recordings) -> two_sample.Windows | None:
    """The recordings' windows with no tracker loss at all (the data's 50-500 ms blinks bridged), grouped by
    participant; None when no window is clear."""
    try:
        frames, _, owners = make_windows(recordings, max_bridged_s=WELL_TRACKED)
    except InputError:
        return None
    return two_sample.Windows(frames, owners)


def compare(
    real: np.ndarray,
    bins: np.ndarray,
    owners: np.ndarray,
    sources: dict,
    seed: int,
    lap=lambda name: None,
    well_tracked: two_sample.Windows | None = None,
) -> dict:
    """Every measure for the ``real`` windows and each source (module docstring); ``lap(step)`` after each step;
    ``well_tracked``: the second reference of the two-sample test (well_tracked_reference). Both references as
    gan.data.windows makes them: they are taken through the animation view here."""
    real = animation_view(real)
    everything = {"real": real} | {name: windows for name, (windows, _) in sources.items()}
    result = {"realism": {name: realism(windows) for name, windows in everything.items()}}
    lap("realism measures")
    references = {"bridged": two_sample.Windows(real, np.asarray(owners))}
    if well_tracked is not None and len(np.unique(well_tracked.groups)) >= 2:
        references["well-tracked"] = two_sample.Windows(animation_view(well_tracked.frames), well_tracked.groups)
    result["two_sample"], result["two_sample_control"] = two_sample_tests(references, sources, seed)
    lap("two-sample tests")
    distances = {name: event_distances(windows, drawn, real, bins) for name, (windows, drawn) in sources.items()}
    result["event_floor"] = _by_measure(real_floor(real, bins, owners, seed))
    result["events"] = {name: _by_measure(cells) for name, cells in distances.items()}
    if "baseline" in distances:
        result["closer_than_baseline"] = {
            name: {
                measure: int(sum(v < distances["baseline"][key] for key, v in cells.items() if key[2] == measure))
                for measure in MEASURES
            }
            for name, cells in distances.items()
            if name != "baseline"
        }
    lap("event distances and real floor")
    result["main_sequence"] = {}
    for name, windows in everything.items():
        slope, intercept = main_sequence(windows)
        result["main_sequence"][name] = {
            "saccades": int(len(saccades(windows)[0])),
            "slope_ms_per_deg": slope * 1000,
            "intercept_ms": intercept * 1000,
            "peak_speed_deg_s": peak_speed(windows),
        }
    lap("main sequence")
    theirs = per_bin_summary(real, bins)
    result["per_bin"] = {}
    for name, (windows, drawn) in sources.items():
        ours = per_bin_summary(windows, drawn)
        cells = [(ours[t][b], theirs[t][b]) for t in theirs for b in theirs[t] if b in ours[t]]
        ratio = [o["blinks_per_min"] / r["blinks_per_min"] for o, r in cells]
        result["per_bin"][name] = {
            f"max_dev_{key}": max(abs(o[key] - r[key]) for o, r in cells)
            for key in ("mean_x", "mean_y", "mean_pupil_mm")
        }
        result["per_bin"][name] |= {"cells": len(cells), "blink_ratio_min": min(ratio), "blink_ratio_max": max(ratio)}
    lap("per-bin summary")
    return result


def two_sample_tests(references: dict[str, two_sample.Windows], sources: dict, seed: int) -> tuple[dict, dict]:
    """({reference: {source: boosted accuracy}}, {reference: control accuracy, NaN under 4 participants}) of
    ``sources`` ({name: (windows as seen, bins)}) against each reference (windows as seen)."""
    made = {source: (windows, rich_features.features(windows)) for source, (windows, _) in sources.items()}
    accuracies, controls = {}, {}
    for name, reference in references.items():
        people = np.unique(reference.groups)
        features = rich_features.features(reference.frames)
        accuracies[name] = {}
        for source, (windows, drawn_features) in made.items():
            drawn = two_sample.Windows(windows, people[np.arange(len(windows)) % len(people)])
            result = two_sample.boosted(reference, drawn, seed, min(FOLDS, len(people)), (features, drawn_features))
            accuracies[name][source] = result.accuracy
        halves = min(FOLDS, len(people) // 2)
        controls[name] = float("nan")
        if halves >= 2:
            one, other = two_sample.halves(reference, seed)
            split = np.isin(reference.groups, one.groups)
            controls[name] = two_sample.boosted(one, other, seed, halves, (features[split], features[~split])).accuracy
    return accuracies, controls


def _by_measure(cells: dict) -> dict:
    """Median W1 over the trait bins of each event measure."""
    return {measure: float(np.nanmedian([v for key, v in cells.items() if key[2] == measure])) for measure in MEASURES}


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows] + [""]


def markdown(result: dict) -> list[str]:
    """The comparison as markdown tables: the realism measures, the two-sample tests, the event distances, the
    main sequence and the per-bin summary, then the targets."""
    names = list(result["realism"])
    lines = _table(
        ["measure", *names],
        [[label, *(f"{result['realism'][n][key]:.4g}" for n in names)] for key, label in REALISM_ROWS.items()],
    )
    lines += _two_sample_table(result, names[1:])
    lines += _event_table(result, names[1:])
    lines += _table(
        ["source", "saccades", "slope (ms/deg)", "intercept (ms)", "median peak speed, saccades > 10 deg (deg/s)"],
        [
            [
                n,
                str(m["saccades"]),
                f"{m['slope_ms_per_deg']:.2f}",
                f"{m['intercept_ms']:.1f}",
                f"{m['peak_speed_deg_s']:.0f}",
            ]
            for n, m in result["main_sequence"].items()
        ],
    )
    lines += _per_bin_table(result["per_bin"])
    return lines + [f"Targets: {TARGETS}.", ""]


def _two_sample_table(result: dict, sources: list[str]) -> list[str]:
    """The boosted two-sample accuracy of each source against each reference, and the real-vs-real control."""
    references = list(result["two_sample"])
    return _table(
        ["boosted two-sample accuracy (0.5: indistinguishable)", *(f"vs {r}" for r in references)],
        [[n, *(f"{result['two_sample'][r][n]:.3f}" for r in references)] for n in sources]
        + [
            [
                "control: real vs real (two halves of the participants)",
                *(f"{result['two_sample_control'][r]:.3f}" for r in references),
            ]
        ],
    )


def _event_table(result: dict, sources: list[str]) -> list[str]:
    """Each event measure's median W1 for the real floor, each model of ``sources`` (with its cells closer to
    real than the baseline's) and the baseline, and the models' totals of closer cells."""
    closer = result.get("closer_than_baseline", {})
    models = [n for n in sources if n in closer]
    header = [
        "measure (W1, median over the 15 trait bins)",
        "real floor",
        *(f"{n} (cells closer than baseline)" for n in models),
        "baseline",
    ]
    rows = [
        [
            f"{measure} ({unit})",
            f"{result['event_floor'][measure]:.4g}",
            *(f"{result['events'][n][measure]:.4g} ({closer[n][measure]} of 15)" for n in models),
            f"{result['events']['baseline'][measure]:.4g}" if "baseline" in result["events"] else "",
        ]
        for measure, unit in MEASURES.items()
    ]
    totals = [f"{sum(closer[n].values())} of 60" for n in models]
    rows.append(["cells closer to real than the baseline", "", *totals, ""])
    return _table(header, rows)


def _per_bin_table(per_bin: dict) -> list[str]:
    """Each source's largest deviations from the real data over the trait bins, and its blink-rate ratios."""
    return _table(
        [
            "source",
            "trait bins",
            "max abs dev. mean x",
            "max abs dev. mean y",
            "max abs dev. pupil (mm)",
            "blink rate / real",
        ],
        [
            [
                n,
                str(p["cells"]),
                f"{p['max_dev_mean_x']:.3f}",
                f"{p['max_dev_mean_y']:.3f}",
                f"{p['max_dev_mean_pupil_mm']:.3f}",
                f"{p['blink_ratio_min']:.2f}-{p['blink_ratio_max']:.2f}",
            ]
            for n, p in per_bin.items()
        ],
    )
