"""What the art-direction controls change on a sampled clip, and what they keep.

Usage: python benchmarks/art_direction.py [--code HMLHL] [--seeds 20] [--duration 120]

For each row (no direction, --blink-rate 6 and 0.5x, --gaze-range 0.5 and 1.3, --pupil-offset 1.5), ``--seeds``
clips of ``--duration`` s from the default model: blinks per minute and the median blink (flagged frames),
sd x + sd y of the gaze, the main sequence through the 60 Hz detector (gan.evaluation.realism.main_sequence,
the first 120 s of each clip) and the mean pupil. Printed as markdown, after the personality's own blink rate.
"""

import argparse

import numpy as np

from gan.common import blinks
from gan.data.labels import JOINT, joint_class, parse_code
from gan.evaluation.realism import main_sequence
from gan.sampling import load_named, sample
from gazeexport.core.direction import BlinkRate, Direction
from gazeexport.core.runs import runs

ROWS = {
    "none": Direction(),
    "--blink-rate 6": Direction(blink_rate=BlinkRate.parse("6")),
    "--blink-rate 0.5x": Direction(blink_rate=BlinkRate.parse("0.5x")),
    "--gaze-range 0.5": Direction(gaze_range=0.5),
    "--gaze-range 1.3": Direction(gaze_range=1.3),
    "--pupil-offset 1.5": Direction(pupil_offset_mm=1.5),
}


def row(model, label: int, direction: Direction, seeds: int, seconds: float) -> str:
    tracks = [sample(model, label, seconds, seed, direction=direction) for seed in range(seeds)]
    lengths = np.concatenate([np.subtract(*runs(t.blink > 0)[::-1]) for t in tracks])
    per_minute = len(lengths) / (sum(t.duration for t in tracks) / 60)
    frames = np.stack([t.frames()[:7200] for t in tracks])
    slope, intercept = main_sequence(frames)
    spread = np.mean([t.x.std() + t.y.std() for t in tracks])
    pupil = np.mean([t.pupil_mm.mean() for t in tracks])
    blink_ms = np.median(lengths) / 60 * 1000
    return (
        f"{per_minute:.1f} | {blink_ms:.0f} | {spread:.3f} | {slope * 1000:.2f}, {intercept * 1000:.1f} | {pupil:.2f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--code", default="HMLHL")
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--duration", type=float, default=120.0)
    args = parser.parse_args()
    model = load_named(None, JOINT, args.code)
    label = joint_class(tuple(parse_code(args.code)))
    print(f"{args.code}'s own blink rate: {blinks.rate(model.checkpoint.event_fit.blinks, label):.1f} a minute\n")
    print("| direction | blinks/min | median blink (ms) | sd x + sd y | main sequence (ms/deg, ms) | mean pupil (mm) |")
    print("| --- | --- | --- | --- | --- | --- |")
    for name, direction in ROWS.items():
        print(f"| {name} | {row(model, label, direction, args.seeds, args.duration)} |")


if __name__ == "__main__":
    main()
