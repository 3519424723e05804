"""Seams of long sampled tracks: mean gaze step at the seams over the mean step elsewhere.

Usage: python benchmarks/seam_ratio.py [--models gan/weights] [--minutes 10] [CODE ...]
For each full OCEAN code (default: a spread of codes, HMLHL first) the joint model samples
``--minutes`` of track; the issue's bar is a ratio of at most 1.5.
"""

import argparse
from pathlib import Path

from gan.data.labels import joint_class, parse_code
from gan.data.stats import seam_ratio
from gan.paper.generate import generate_channels
from gan.sampling import SHIPPED_SETS, load_model

CODES = ["HMLHL", "MHMLM", "LLLLL", "MMMMM", "HHHHH", "LHLHL", "HLHLH"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("codes", nargs="*", default=CODES)
    parser.add_argument("--models", type=Path, default=SHIPPED_SETS["paper"])
    parser.add_argument("--minutes", type=float, default=10.0)
    args = parser.parse_args()
    model = load_model(args.models / "joint")
    for code in args.codes:
        channels, seams = generate_channels(
            model.generator, joint_class(parse_code(code)), int(args.minutes * 3600), seed=0
        )
        print(f"{code}: {len(seams)} seams, ratio {seam_ratio(model.normaliser.decode(channels), seams):.2f}")


if __name__ == "__main__":
    main()
