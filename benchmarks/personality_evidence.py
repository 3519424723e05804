"""Evidence that the models learned personality: per trait and bin, synthetic vs real.

Usage: python benchmarks/personality_evidence.py [--models gan/weights] [--windows 1000] [--seed 0]
For each trait, its model generates ``--windows`` windows (300 frames, 5 s; gaze and pupil from
the generator, blinks from the blink model) per bin; the joint
model generates the same number per bin with the other traits drawn from the training
windows' codes. Printed as a markdown table next to the real training windows' statistics
(stored in each checkpoint's metadata): blink rate (blinks/min), mean x, mean y, mean pupil (mm);
then the joint model's median frame-to-frame gaze step, raw and after the animation's filter.
"""

import argparse
from pathlib import Path

import numpy as np

from gan.data.labels import BIN_LETTERS, TRAITS, class_bins
from gan.data.stats import window_stats
from gan.sampling import SHIPPED, load_model, sample_windows
from gazeexport.core.filter import filter_gaze
from gazeexport.core.gaze import angles_to_directions, device_to_angles


def median_step_deg(windows: np.ndarray, filtered: bool) -> float:
    """Median frame-to-frame gaze step (degrees) over (W, T, 4) raw windows, optionally after gazeexport.core.filter."""
    steps = []
    for window in windows:
        yaw, pitch = device_to_angles(window[:, 0], window[:, 1])
        if filtered:
            yaw, pitch = filter_gaze(yaw, pitch, 60.0)
        d = angles_to_directions(yaw, pitch)
        steps.append(np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", d[1:], d[:-1]), -1, 1))))
    return float(np.median(np.concatenate(steps)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", type=Path, default=SHIPPED)
    parser.add_argument("--windows", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    joint = load_model(args.models / "joint")
    classes = np.array(list(joint.class_windows))
    weights = np.array(list(joint.class_windows.values()), float)
    print(
        "| trait | bin | blinks/min real | trait model | joint model | mean x real | trait | joint "
        "| mean y real | trait | joint | pupil mm real | trait | joint |"
    )
    print("|" + " --- |" * 14)
    for index, trait in enumerate(TRAITS):
        model = load_model(args.models / trait)
        for b, letter in enumerate(BIN_LETTERS):
            real = model.meta["data"]["per_bin"][trait].get(letter)
            if real is None:
                continue
            ours = window_stats(sample_windows(model, np.full(args.windows, b), rng))
            agree = np.array([class_bins(c)[index] == b for c in classes])
            drawn = rng.choice(classes[agree], size=args.windows, p=weights[agree] / weights[agree].sum())
            theirs = window_stats(sample_windows(joint, drawn, rng))
            cells = [
                f"{real[k]:.2f} | {ours[k]:.2f} | {theirs[k]:.2f}"
                if k != "blinks_per_min"
                else f"{real[k]:.1f} | {ours[k]:.1f} | {theirs[k]:.1f}"
                for k in ("blinks_per_min", "mean_x", "mean_y", "mean_pupil_mm")
            ]
            print(f"| {trait} | {letter} | " + " | ".join(cells) + " |")
    drawn = rng.choice(classes, size=args.windows, p=weights / weights.sum())
    ours = sample_windows(joint, drawn, rng)
    print(
        f"\nmedian gaze step, joint model over {args.windows} windows: {median_step_deg(ours, False):.2f} deg/frame "
        "raw, "
        f"{median_step_deg(ours, True):.2f} after gazeexport's filter (the animation's default)"
    )


if __name__ == "__main__":
    main()
