"""Realism of synthetic windows as a viewer sees them (issue 10): gan.realism, real vs each source and the baseline.

Usage: python benchmarks/realism.py [--data DIR] [--source NAME=MODELDIR ...]
                                    [--windows 600] [--seed 0]
Real windows: gan.data's blink-aware windows of every usable participant. Sources: each ``--source
NAME=MODELDIR`` (repeatable; default: the shipped sets, ``events`` and ``paper``) loads MODELDIR/joint with gan.sampling.load_model
and samples ``--windows`` windows with gan.sampling.sample_windows, their labels the joint classes of
real windows drawn at random (so the bins follow the data's mix). The baseline: gan.baseline fitted to
the real windows, ``--windows`` windows, each given the bins of a random real window (a source without
personality, compared with every bin). All measures are taken on gan.realism.animation_view.
Printed as markdown: the realism measures; the two-sample accuracy per source beside the real-vs-real
control; event distances per measure (median over the 15 trait bins, the real floor between two halves
of the participants, and the cells where a source is closer to the real windows than the baseline); the
main sequence; the per-bin summary's largest deviations from the real windows; how long each step took.
"""

import argparse
import os
import time
from pathlib import Path

import numpy as np

from gan import baseline
from gan.data import labels_for, load_recordings, make_windows
from gan.events import MEASURES
from gan.realism import (event_distances, main_sequence, peak_speed, per_bin_summary, real_floor, realism,
                         saccades, two_sample_accuracy, two_sample_control)
from gan.sampling import SHIPPED_SETS, load_model, sample_windows

REPO = Path(__file__).resolve().parents[1]
REALISM_ROWS = {  # gan.realism.realism key -> row label
    "border": "border (fraction of frames within 0.02 of an edge)",
    "spread_x": "spread x (median per-window std, device)",
    "step_p50": "gaze step p50 (device)",
    "step_p90": "gaze step p90 (device)",
    "still": "still (fraction of steps < 0.005)",
    "pupil_step_p50": "pupil step p50 (mm)",
    "pupil_step_p90": "pupil step p90 (mm)",
    "pupil_step_p99": "pupil step p99 (mm)",
}


def source(text: str) -> tuple[str, Path]:
    """NAME=MODELDIR -> (name, folder)."""
    name, sep, folder = text.partition("=")
    if not sep or not name or not folder or name in ("real", "baseline"):
        raise argparse.ArgumentTypeError(f"expected NAME=MODELDIR (NAME not real or baseline), not {text!r}")
    return name, Path(folder)


def table(header: list[str], rows: list[list[str]]) -> None:
    print("| " + " | ".join(header) + " |")
    print("|" + " --- |" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print()


class Clock:
    """Seconds per named step, in the order the steps ran."""

    def __init__(self) -> None:
        self.steps: dict[str, float] = {}
        self.last = time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.steps[name] = now - self.last
        self.last = now


def synthetic_sets(args, recordings, real, bins, clock: Clock) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{source name: (raw windows, their (n, 5) bins)}: every --source, then the baseline."""
    sets = {}
    for index, (name, folder) in enumerate(args.source):
        rng = np.random.default_rng([args.seed, 1 + index])
        model = load_model(folder / "joint")
        drawn = bins[rng.integers(len(bins), size=args.windows)]
        sets[name] = (sample_windows(model, labels_for(drawn, "joint"), rng), drawn)
        clock.lap(f"sampling {name} ({args.windows} windows)")
    rng = np.random.default_rng([args.seed, 0])
    fitted = baseline.fit(recordings, real)
    sets["baseline"] = (baseline.sample(fitted, args.windows, rng), bins[rng.integers(len(bins), size=args.windows)])
    clock.lap(f"fitting and sampling the baseline ({args.windows} windows)")
    return sets


def with_real(real, sets) -> dict[str, np.ndarray]:
    """{"real": the real windows, then each source's windows}."""
    return {"real": real} | {name: windows for name, (windows, _) in sets.items()}


def print_realism(real, sets, clock: Clock) -> None:
    measures = {name: realism(windows) for name, windows in with_real(real, sets).items()}
    table(["measure", *measures], [[label, *(f"{m[key]:.4g}" for m in measures.values())]
                                   for key, label in REALISM_ROWS.items()])
    clock.lap("realism measures")


def print_two_sample(real, owners, sets, seed: int, clock: Clock) -> None:
    rows = [[name, f"{two_sample_accuracy(real, owners, windows, seed=seed):.3f}"]
            for name, (windows, _) in sets.items()]
    rows.append(["control: real vs real (two halves of the participants)",
                 f"{two_sample_control(real, owners, seed=seed):.3f}"])
    table(["real vs", "held-out accuracy (0.5: indistinguishable)"], rows)
    clock.lap("two-sample accuracy")


def print_event_distances(real, bins, owners, sets, seed: int, clock: Clock) -> None:
    distances = {name: event_distances(windows, drawn, real, bins) for name, (windows, drawn) in sets.items()}
    floor = real_floor(real, bins, owners, seed)
    models = [name for name in sets if name != "baseline"]

    def closer(name: str, measure: str | None) -> int:
        return sum(value < distances["baseline"][key] for key, value in distances[name].items()
                   if measure in (None, key[2]))

    def median(cells: dict, measure: str) -> str:
        return f"{np.nanmedian([v for key, v in cells.items() if key[2] == measure]):.4g}"

    header = ["measure (W1, median over the 15 trait bins)", "real floor",
              *(f"{n} (cells closer than baseline)" for n in models), "baseline"]
    rows = [[f"{measure} ({unit})", median(floor, measure),
             *(f"{median(distances[n], measure)} ({closer(n, measure)} of 15)" for n in models),
             median(distances["baseline"], measure)] for measure, unit in MEASURES.items()]
    rows.append(["cells closer to real than the baseline", "", *(f"{closer(n, None)} of 60" for n in models), ""])
    table(header, rows)
    missing = sum(np.isnan(v) for v in floor.values())
    if missing:
        print(f"({missing} of the real floor's 60 cells are empty: all participants of that bin fell in one half)\n")
    clock.lap("event distances and real floor")


def print_main_sequence(real, sets, clock: Clock) -> None:
    rows = []
    for name, windows in with_real(real, sets).items():
        slope, intercept = main_sequence(windows)
        rows.append([name, str(len(saccades(windows)[0])), f"{slope * 1000:.2f}", f"{intercept * 1000:.1f}",
                     f"{peak_speed(windows):.0f}"])
    table(["source", "saccades", "slope (ms/deg)", "intercept (ms)", "median peak speed, saccades > 10 deg (deg/s)"],
          rows)
    clock.lap("main sequence")


def print_per_bin(real, bins, sets, clock: Clock) -> None:
    theirs = per_bin_summary(real, bins)
    rows = []
    for name, (windows, drawn) in sets.items():
        ours = per_bin_summary(windows, drawn)
        cells = [(ours[t][b], theirs[t][b]) for t in theirs for b in theirs[t] if b in ours[t]]
        worst = [max(abs(o[key] - r[key]) for o, r in cells) for key in ("mean_x", "mean_y", "mean_pupil_mm")]
        ratio = [o["blinks_per_min"] / r["blinks_per_min"] for o, r in cells]
        rows.append([name, str(len(cells)), *(f"{w:.3f}" for w in worst), f"{min(ratio):.2f}-{max(ratio):.2f}"])
    table(["source", "trait bins", "max abs dev. mean x", "max abs dev. mean y", "max abs dev. pupil (mm)",
           "blink rate / real"], rows)
    clock.lap("per-bin summary")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_data = os.environ.get("GAZEEXPORT_DATA") or REPO / ".." / "shared" / "datasets" / "hoppe2018"
    parser.add_argument("--data", type=Path, default=Path(default_data))
    parser.add_argument("--source", type=source, action="append", help="NAME=MODELDIR, repeatable")
    parser.add_argument("--windows", type=int, default=600, help="synthetic windows per source")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    args.source = args.source or list(SHIPPED_SETS.items())
    clock = Clock()
    recordings, _ = load_recordings(args.data)
    real, bins, owners = make_windows(recordings)
    print(f"{len(real)} real windows from {len(np.unique(owners))} participants; sources: "
          + ", ".join(f"{name} = {folder / 'joint'}" for name, folder in args.source) + "\n")
    clock.lap("loading the real windows")
    sets = synthetic_sets(args, recordings, real, bins, clock)
    print_realism(real, sets, clock)
    print_two_sample(real, owners, sets, args.seed, clock)
    print_event_distances(real, bins, owners, sets, args.seed, clock)
    print_main_sequence(real, sets, clock)
    print_per_bin(real, bins, sets, clock)
    table(["step", "s"], [[name, f"{seconds:.1f}"] for name, seconds in clock.steps.items()]
          + [["total", f"{sum(clock.steps.values()):.1f}"]])


if __name__ == "__main__":
    main()
