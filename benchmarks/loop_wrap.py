"""How a looping clip's wrap compares with its other frames: `gazeexport sample --loop` as engines play it.

Usage: python benchmarks/loop_wrap.py [--code HMLHL] [--duration 30] [--seeds 20]
For each seed, a looping clip from the shipped joint event model: the gaze step (degrees) from the
frame before the last to the last frame (which equals the first, so the engine's jump from the
last key to the first moves nothing), its percentile among all of the clip's frame-to-frame steps,
and the pupil change there (mm). Prints the median and the largest over the seeds.
"""

import argparse

import numpy as np

from gan.data.labels import joint_class, parse_code
from gan.sampling import SHIPPED, load_model, sample
from gazeexport.core.gaze import device_to_angles


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--code", default="HMLHL")
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    model = load_model(SHIPPED / "joint")
    wraps, ranks, pupils = [], [], []
    for seed in range(args.seeds):
        clip = sample(model, joint_class(parse_code(args.code)), args.duration, seed, loop=True)
        yaw, pitch = device_to_angles(clip.x, clip.y)
        steps = np.hypot(np.diff(yaw), np.diff(pitch))
        wraps.append(steps[-1])
        ranks.append(100 * np.mean(steps < steps[-1]))
        pupils.append(abs(clip.pupil_mm[-1] - clip.pupil_mm[-2]))
    print(
        f"{args.seeds} looping clips of {args.duration:g} s ({args.code}): step into the wrap "
        f"median {np.median(wraps):.3f} deg, largest {max(wraps):.3f} deg; its percentile among the clip's steps "
        f"median {np.median(ranks):.0f}, largest {max(ranks):.0f}; pupil change there at most {max(pupils):.4f} mm"
    )


if __name__ == "__main__":
    main()
