"""Whether a joint model's windows of one class share a trajectory: mean_curve_movement per class
(gan.evaluation.metrics).

Usage: python benchmarks/shared_trajectory.py [--models gan/weights] [--windows 2000] [--seed 0]
For each class label below (HMLHL, LLLLL and three others spread over the codes), generates
``--windows`` windows of the joint model in ``--models``, keeps the 120 frames that sampling
uses (gan.paper.generate.MARGIN on each side dropped) and prints the standard deviation over those
frames of the mean over the windows, in the generator's channel units (x, y and pupil in
[-1, 1]); then the mean over the classes. Windows that start at arbitrary times, as real ones
do, have a flat mean curve; a generator that gives a class a fixed trajectory moves it.
"""

import argparse
from pathlib import Path

import numpy as np

from gan.data.labels import BIN_LETTERS, class_bins
from gan.evaluation.metrics import mean_curve_movement
from gan.paper.generate import MARGIN
from gan.sampling import SHIPPED_SETS, load_model

LABELS = (195, 0, 121, 242, 60)  # HMLHL, LLLLL, MMMMM, HHHHH, LHLHL


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", type=Path, default=SHIPPED_SETS["paper"])
    parser.add_argument("--windows", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    model = load_model(args.models / "joint")
    rng = np.random.default_rng(args.seed)
    moves = []
    for label in LABELS:
        noise = rng.standard_normal((args.windows, model.generator.latent)).astype(np.float32)
        windows = model.generator.windows(noise, np.full(args.windows, label))
        moves.append(mean_curve_movement(windows[:, MARGIN : model.generator.length - MARGIN, :3]))
        code = "".join(BIN_LETTERS[b] for b in class_bins(label))
        print(
            f"{code}: mean-curve movement x {moves[-1][0]:.4f}, y {moves[-1][1]:.4f}, pupil {moves[-1][2]:.4f} "
            "(channel units)"
        )
    mean = np.mean(moves, axis=0)
    print(
        f"mean over {len(LABELS)} classes ({args.models / 'joint'}, {model.meta.get('epochs_done')} epochs): "
        f"x {mean[0]:.4f}, y {mean[1]:.4f}, pupil {mean[2]:.4f}"
    )


if __name__ == "__main__":
    main()
