"""Realism of synthetic windows as a viewer sees them: gan.evaluation.realism, real vs each source and the baseline.

Usage: python benchmarks/realism.py [--data DIR] [--source NAME=MODELDIR ...]
                                    [--windows 600] [--seed 0]
Real windows: gan.data.windows' blink-aware windows of every usable participant. Sources: each ``--source
NAME=MODELDIR`` (repeatable; default: the shipped sets, ``events`` and ``paper``) loads MODELDIR/joint with
gan.sampling.load_model
and samples ``--windows`` windows with gan.sampling.sample_windows, their labels the joint classes of
real windows drawn at random (so the bins follow the data's mix). The baseline: gan.evaluation.baseline fitted to
the real windows, ``--windows`` windows, each given the bins of a random real window (a source without
personality, compared with every bin). Everything is measured as a viewer sees it: the recordings and the baseline
(which draws the recordings' steps) through gan.data.animation_view, each source's windows as its exported file
plays them (gan.sampling.as_played).
Printed as markdown: the realism measures; the boosted two-sample accuracy per source against the real
windows and against the well-tracked ones (no loss at all), each beside its real-vs-real control; event
distances per measure (median over the 15 trait bins, the real floor between two halves of the
participants, and the cells where a source is closer to the real windows than the baseline); the main
sequence; the per-bin summary's largest deviations from the real windows; how long each step took.
"""

import argparse
import os
import time
from pathlib import Path

import numpy as np

from gan.data.animation_view import animation_view
from gan.data.labels import JOINT
from gan.data.windows import labels_for, load_recordings, make_windows
from gan.evaluation import baseline
from gan.evaluation.realism_report import compare, markdown, well_tracked_reference
from gan.sampling import SHIPPED_SETS, as_played, load_model, sample_windows

REPO = Path(__file__).resolve().parents[1]


def source(text: str) -> tuple[str, Path]:
    """NAME=MODELDIR -> (name, folder)."""
    name, sep, folder = text.partition("=")
    if not sep or not name or not folder or name in ("real", "baseline"):
        raise argparse.ArgumentTypeError(f"expected NAME=MODELDIR (NAME not real or baseline), not {text!r}")
    return name, Path(folder)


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
    """{source name: (windows as seen, their (n, 5) bins)}: every --source as played, then the baseline in the
    animation view."""
    sets = {}
    for index, (name, folder) in enumerate(args.source):
        rng = np.random.default_rng([args.seed, 1 + index])
        model = load_model(folder / "joint")
        drawn = bins[rng.integers(len(bins), size=args.windows)]
        sets[name] = (as_played(model, sample_windows(model, labels_for(drawn, JOINT), rng)), drawn)
        clock.lap(f"sampling {name} ({args.windows} windows)")
    rng = np.random.default_rng([args.seed, 0])
    fitted = baseline.fit(recordings, real)
    made = animation_view(baseline.sample(fitted, args.windows, rng))
    sets["baseline"] = (made, bins[rng.integers(len(bins), size=args.windows)])
    clock.lap(f"fitting and sampling the baseline ({args.windows} windows)")
    return sets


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
    print(
        f"{len(real)} real windows from {len(np.unique(owners))} participants; sources: "
        + ", ".join(f"{name} = {folder / 'joint'}" for name, folder in args.source)
        + "\n"
    )
    clock.lap("loading the real windows")
    sets = synthetic_sets(args, recordings, real, bins, clock)
    well_tracked = well_tracked_reference(recordings)
    print("\n".join(markdown(compare(real, bins, owners, sets, args.seed, clock.lap, well_tracked))))
    print("| step | s |\n| --- | --- |")
    for name, seconds in [*clock.steps.items(), ("total", sum(clock.steps.values()))]:
        print(f"| {name} | {seconds:.1f} |")


if __name__ == "__main__":
    main()
