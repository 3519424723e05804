"""The directed-gaze figure of docs/directing.md: 10 s of a directed clip as its exported .glb plays it.

Usage: python benchmarks/directed_figure.py [--out docs/directing.png] [--code HMLHL] [--seed 0]

``sample --look-at examples/look_at_wide.csv --head`` (attention 0.75: the glances show), animated to .glb at
60 fps as ``sample`` writes it and read back with gazeexport.animation.clip. Two panels, yaw and pitch (deg):
the targets, the world gaze (the eyes turned by the head), the head, and the eyes in the head; blinks shaded.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np
from directed_gaze import world_directions

from gan.sampling import sample_code
from gazeexport.animation.animate import animate
from gazeexport.animation.clip import read_clip
from gazeexport.core.direction import Direction
from gazeexport.core.gaze import device_to_angles
from gazeexport.core.rates import RATE_HZ
from gazeexport.core.targets import LookAt, read_look_at_csv
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

REPO = Path(__file__).resolve().parents[1]
SECONDS = 10.0


def played(code: str, seed: int, targets) -> object:
    """The played clip of one directed, head-turning sample."""
    sampled = sample_code(code, SECONDS, seed, direction=Direction(LookAt(targets), head=True))
    rig = load_rig("reference")
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "clip.glb"
        path.write_bytes(glb_bytes(animate(sampled.track, rig, fps=RATE_HZ, smooth=not sampled.clean), rig))
        return read_clip(path)


def figure(clip, targets, title: str) -> bytes:
    """The two panels as PNG bytes."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    world = world_directions(clip)
    world_yaw = np.degrees(np.arctan2(world[:, 0], world[:, 2]))
    world_pitch = np.degrees(np.arcsin(np.clip(world[:, 1], -1, 1)))
    eye_yaw, eye_pitch = device_to_angles(clip.x, clip.y)
    target_yaw, target_pitch = device_to_angles(targets.x, targets.y)
    steps = np.append(targets.time, SECONDS)
    fig, axes = plt.subplots(2, 1, figsize=(16, 7), dpi=100, sharex=True)
    panels = (
        ("yaw (deg, + to the character's left)", target_yaw, world_yaw, clip.head_yaw_deg, eye_yaw),
        ("pitch (deg, + up)", target_pitch, world_pitch, clip.head_pitch_deg, eye_pitch),
    )
    closed = clip.blink > 0
    for axis, (label, target, gaze, head, eyes) in zip(axes, panels):
        axis.step(steps, np.append(target, target[-1]), where="post", color="black", lw=2.5, label="target")
        axis.plot(clip.time, gaze, color="tab:blue", lw=1.2, label="gaze (eyes turned by the head)")
        axis.plot(clip.time, head, color="tab:orange", lw=2, label="head")
        axis.plot(clip.time, eyes, color="tab:green", lw=1, alpha=0.8, label="eyes in the head")
        axis.fill_between(
            clip.time, 0, 1, where=closed, transform=axis.get_xaxis_transform(), color="0.85", label="blink"
        )
        axis.set_ylabel(label)
        axis.grid(alpha=0.3)
    axes[0].legend(loc="upper right", ncol=5, fontsize=9)
    axes[0].set_title(title)
    axes[1].set_xlabel("time (s)")
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "directing.png")
    parser.add_argument("--code", default="HMLHL")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    targets = read_look_at_csv(REPO / "examples" / "look_at_wide.csv")
    clip = played(args.code, args.seed, targets)
    command = f"sample --ocean {args.code} --seed {args.seed} --look-at examples/look_at_wide.csv --head"
    title = f"{command}, as the .glb plays it"
    args.out.write_bytes(figure(clip, targets, title))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
