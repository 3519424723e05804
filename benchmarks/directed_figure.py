"""The directed-gaze figures of docs/directing.md, from exported .glb files as they play.

Usage: python benchmarks/directed_figure.py [--out docs/directing.png] [--share docs/directing_head_share.png]
       [--code HMLHL] [--seed 0]

``--out``: ``sample --look-at examples/look_at_wide.csv --head`` for 10 s (attention 0.75: the glances show),
animated to .glb at 60 fps as ``sample`` writes it and read back with gazeexport.animation.clip. Two panels, yaw
and pitch (deg): the targets, the world gaze (the eyes turned by the head), the head, and the eyes in the head;
blinks shaded. ``--share``: the head's turn at each shift against the shift's amplitude from where the head
pointed, over ``SHARE_CLIPS`` clips of targets drawn every 2.5 s (yaw within 80 deg, pitch within 25), with the
model gan.events.head follows (its linear share beyond 20 deg; above it where the eyes would otherwise hold
the target beyond their reach).
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np
from directed_gaze import world_directions

from gan.events.head import EYES_REACH_DEG, HEAD_FREE_DEG, HEAD_SLOPE, head_share_deg
from gan.sampling import sample_code
from gazeexport.animation.animate import animate
from gazeexport.animation.clip import read_clip
from gazeexport.core.direction import Direction
from gazeexport.core.gaze import angles_to_device, device_to_angles, directions_to_angles
from gazeexport.core.rates import RATE_HZ
from gazeexport.core.targets import GazeTargets, LookAt, read_look_at_csv
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

REPO = Path(__file__).resolve().parents[1]
SECONDS = 10.0
SHARE_CLIPS = 8
SHARE_CHANGE_S = 2.5


def played(code: str, seed: int, targets, seconds: float = SECONDS, attention: float = 0.75) -> object:
    """The played clip of one directed, head-turning sample."""
    sampled = sample_code(code, seconds, seed, direction=Direction(LookAt(targets, attention), head=True))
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

    world_yaw, world_pitch = directions_to_angles(world_directions(clip))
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


def head_share(code: str) -> tuple[np.ndarray, np.ndarray]:
    """(amplitude deg, head turn deg) of every shift of SHARE_CLIPS played clips (module docstring)."""
    amplitudes, turns = [], []
    for seed in range(SHARE_CLIPS):
        rng = np.random.default_rng(seed)
        times = np.arange(0.0, 60.0, SHARE_CHANGE_S)
        yaw, pitch = rng.uniform(-80, 80, len(times)), rng.uniform(-25, 25, len(times))
        targets = GazeTargets(times, *angles_to_device(yaw, pitch))
        clip = played(code, seed, targets, 60.0, attention=1.0)
        for k in range(1, len(times)):
            before = int(np.searchsorted(clip.time, times[k]))
            after = int(np.searchsorted(clip.time, times[k] + SHARE_CHANGE_S)) - 1
            head = np.array([[clip.head_yaw_deg[i], clip.head_pitch_deg[i]] for i in (before, after)])
            amplitudes.append(float(np.hypot(yaw[k] - head[0, 0], pitch[k] - head[0, 1])))
            turns.append(float(np.hypot(*(head[1] - head[0]))))
    return np.array(amplitudes), np.array(turns)


def share_figure(amplitudes: np.ndarray, turns: np.ndarray) -> bytes:
    """The head's turn against the shift's amplitude, with the model's linear share, as PNG bytes."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axis = plt.subplots(figsize=(9, 6), dpi=100)
    axis.scatter(amplitudes, turns, s=12, alpha=0.6, label="played: head turn at a shift")
    line = np.linspace(0, amplitudes.max(), 200)
    share = [head_share_deg(a) for a in line]
    axis.plot(line, share, color="black", lw=2, label=f"model: {HEAD_SLOPE:g} x (amplitude - {HEAD_FREE_DEG:g} deg)")
    reach = EYES_REACH_DEG[0]
    axis.plot(
        line,
        np.maximum(line - reach, 0),
        color="black",
        ls="--",
        lw=1,
        label=f"amplitude - {reach:g} deg: the eyes' reach",
    )
    axis.set_xlabel("shift amplitude from where the head points (deg)")
    axis.set_ylabel("head turn (deg)")
    axis.set_title("The head's share of directed gaze shifts")
    axis.grid(alpha=0.3)
    axis.legend()
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    return buffer.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "docs" / "directing.png")
    parser.add_argument("--share", type=Path, default=REPO / "docs" / "directing_head_share.png")
    parser.add_argument("--code", default="HMLHL")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    targets = read_look_at_csv(REPO / "examples" / "look_at_wide.csv")
    clip = played(args.code, args.seed, targets)
    command = f"sample --ocean {args.code} --seed {args.seed} --look-at examples/look_at_wide.csv --head"
    title = f"{command}, as the .glb plays it"
    args.out.write_bytes(figure(clip, targets, title))
    amplitudes, turns = head_share(args.code)
    args.share.write_bytes(share_figure(amplitudes, turns))
    beyond = amplitudes > HEAD_FREE_DEG
    print(f"wrote {args.out} and {args.share} ({len(turns)} shifts, {beyond.sum()} beyond {HEAD_FREE_DEG:g} deg)")


if __name__ == "__main__":
    main()
