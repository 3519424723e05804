"""How closely Blender and three.js play our glTF files: worst eye angle and weight error.

Usage: python benchmarks/client_agreement.py [HOPPE_DIR] [--every 7]
Exports participant 12, 60-90 s, with --no-filter to every format, probes every N-th
frame with each client that reads the format (tests/clients/), and prints the worst angle between the deformed
pupils' direction and the track's, and the worst morph weight difference.
"""

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from gazeexport.animation.animate import animate  # noqa: E402
from gazeexport.core.gaze import converge, device_to_directions  # noqa: E402
from gazeexport.core.hoppe import read_participant  # noqa: E402
from helpers.probes import CLIENT_FORMATS, export, probe  # noqa: E402
from rigs import load_rig  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", nargs="?", default=os.environ.get("GAZEEXPORT_DATA", "../shared/datasets/hoppe2018"))
    parser.add_argument("--every", type=int, default=7)
    args = parser.parse_args()
    source = ["--hoppe", args.root, "--participant", "12", "--start", "60", "--duration", "30"]
    files = export(Path(tempfile.mkdtemp()), "p12", *source)
    track, _ = read_participant(Path(args.root), 12, 60.0, 30.0)
    rig = load_rig("reference")
    curves = animate(track, rig, smooth=False)
    frames = list(range(0, len(curves), args.every))
    at = curves.times[frames] + track.time[0]
    centres = {name: rig.joint_position(name) for name in ("LeftEye", "RightEye")}
    expected = converge(
        device_to_directions(np.interp(at, track.time, track.x), np.interp(at, track.time, track.y)), centres, 1.5
    )
    for client, fmt in CLIENT_FORMATS:
        samples = probe(client, files[fmt], [float(curves.times[f]) for f in frames])
        angles, errors = [], []
        for index, (frame, sample) in enumerate(zip(frames, samples)):
            for side, joint in (("left", "LeftEye"), ("right", "RightEye")):
                seen = np.array(sample["pupils"][side]) - centres[joint]
                cosine = np.clip(seen @ expected[joint][index] / np.linalg.norm(seen), -1, 1)
                angles.append(np.degrees(np.arccos(cosine)))
            errors += [abs(sample["weights"][name] - values[frame]) for name, values in curves.weights.items()]
        print(
            f"{client:8s} {fmt:5s} {len(frames)} frames: worst eye angle {max(angles):.5f} deg, worst weight error "
            f"{max(errors):.2g}"
        )


if __name__ == "__main__":
    main()
