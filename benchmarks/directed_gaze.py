"""Directed gaze as the exported .glb plays it: time on target, error during holds, latency.

Usage: python benchmarks/directed_gaze.py [--seeds 4] [--duration 60]

For each attention share and code, clips of ``--duration`` s whose targets change every ``CHANGE_S`` s,
cycling through ``POINTS`` (device space), are sampled with the default model, exported to .glb at 60 fps
as ``sample`` writes them and read back with gazeexport.animation.clip. Measured on frames at least
``SETTLE_S`` after a change and 0.1 s clear of blinks: the share within ``ON_TARGET_DEG`` of the target and
the 50th / 95th percentile error of those frames; per change, the time until the gaze has moved 1 deg
(leaving) and until it is within ``ON_TARGET_DEG`` of the new target (arriving). Printed as markdown, with the
main sequence of the full-attention clips' saccades (gan.evaluation.realism, on 5 s windows).
Then with ``--head`` (attention 1): targets every ``CHANGE_S`` s through ``WIDE_DEG`` (yaw, pitch), the world
gaze (the eyes turned by the head, as the file plays them) after it has arrived on each target (within
``ON_TARGET_DEG``), including while the head still turns; per shift, the head's turn and peak speed and
the time to arrive.
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np

from gan.evaluation import realism
from gan.sampling import sample_code
from gazeexport.animation.animate import animate
from gazeexport.animation.clip import read_clip
from gazeexport.core.direction import Direction
from gazeexport.core.gaze import angles_to_device, angles_to_directions, device_to_angles
from gazeexport.core.rates import RATE_HZ
from gazeexport.core.targets import GazeTargets, LookAt
from gazeexport.writers.gltf import glb_bytes
from rigs import load_rig

CODES = ("HMLHL", "LLLLL", "HHHHH", "MHLMH")
ATTENTION = (1.0, 0.75, 0.5)
POINTS = ((0.5, 0.5), (0.2, 0.4), (0.8, 0.6), (0.45, 0.3), (0.6, 0.55))
CHANGE_S = 4.0
WIDE_DEG = ((0.0, 0.0), (45.0, 5.0), (-50.0, -10.0), (10.0, 0.0), (25.0, -5.0), (-20.0, 8.0))
SETTLE_S = 0.6
ON_TARGET_DEG = 2.0
WINDOW = 300  # frames of a 5 s window, for the main-sequence fit


def played_errors(code: str, seed: int, look_at: LookAt, seconds: float, folder: Path):
    """(error deg per played frame, played clip) of one directed clip."""
    sampled = sample_code(code, seconds, seed, direction=Direction(look_at))
    path = folder / "clip.glb"
    rig = load_rig("reference")
    path.write_bytes(glb_bytes(animate(sampled.track, rig, fps=RATE_HZ, smooth=not sampled.clean), rig))
    clip = read_clip(path)
    targets = look_at.targets
    index = np.searchsorted(targets.time, clip.time, side="right") - 1
    yaw, pitch = device_to_angles(clip.x, clip.y)
    target_yaw, target_pitch = device_to_angles(targets.x[index], targets.y[index])
    return np.hypot(yaw - target_yaw, pitch - target_pitch), clip


def world_directions(clip) -> np.ndarray:
    """(N, 3) the played world gaze: the eyes' direction in the head turned by the head (yaw, then pitch)."""
    x, y, z = angles_to_directions(*device_to_angles(clip.x, clip.y)).T
    yaw, pitch = np.radians(clip.head_yaw_deg), np.radians(clip.head_pitch_deg)
    y, z = np.cos(pitch) * y + np.sin(pitch) * z, -np.sin(pitch) * y + np.cos(pitch) * z
    x, z = np.cos(yaw) * x + np.sin(yaw) * z, -np.sin(yaw) * x + np.cos(yaw) * z
    return np.stack([x, y, z], axis=1)


def world_error(clip, targets: GazeTargets) -> np.ndarray:
    """(N,) deg between the played world gaze and the target."""
    row = np.searchsorted(targets.time, clip.time, side="right") - 1
    aim = angles_to_directions(*device_to_angles(targets.x[row], targets.y[row]))
    return np.degrees(np.arccos(np.clip(np.sum(world_directions(clip) * aim, axis=1), -1.0, 1.0)))


def head_rows(seeds: int, folder: Path) -> None:
    """The --head table (module docstring)."""
    times = np.arange(len(WIDE_DEG)) * CHANGE_S
    angles = np.array(WIDE_DEG)
    targets = GazeTargets(times, *angles_to_device(angles[:, 0], angles[:, 1]))
    direction = Direction(LookAt(targets, 1.0), head=True)
    rig = load_rig("reference")
    held, per_shift = [], {}
    for code in CODES:
        for seed in range(seeds):
            sampled = sample_code(code, times[-1] + CHANGE_S, seed, direction=direction)
            (folder / "head.glb").write_bytes(glb_bytes(animate(sampled.track, rig, fps=RATE_HZ, smooth=False), rig))
            clip = read_clip(folder / "head.glb")
            error, row = world_error(clip, targets), np.searchsorted(times, clip.time, side="right") - 1
            clear = np.convolve(clip.blink > 0, np.ones(13), "same") == 0
            for k in range(1, len(times)):
                mine = row == k
                arrived = clip.time[mine][int(np.argmax(error[mine] < ON_TARGET_DEG))]
                held.append(error[mine & clear & (clip.time > arrived + 0.05)])
                turn = clip.head_yaw_deg[mine][-1] - clip.head_yaw_deg[mine][0]
                speed = np.abs(np.diff(clip.head_yaw_deg[mine])).max() * RATE_HZ
                per_shift.setdefault(k, []).append((turn, speed, arrived - times[k]))
    error = np.concatenate(held)
    p50, p95 = np.percentile(error, [50, 95])
    print(f"\n--head: world gaze after arriving, p50 / p95 {p50:.2f} / {p95:.2f} deg\n")
    print("| shift (yaw deg) | head turn (deg) | head peak speed (deg/s) | arriving (s) |\n| --- | --- | --- | --- |")
    for k, values in per_shift.items():
        turn, speed, arriving = np.median(np.array(values), axis=0)
        print(f"| {WIDE_DEG[k - 1][0]:g} to {WIDE_DEG[k][0]:g} | {turn:.1f} | {speed:.0f} | {arriving:.3f} |")


def change_times(clip, error: np.ndarray, targets: GazeTargets) -> tuple[list[float], list[float]]:
    """Per target change: seconds until the gaze moved 1 deg, and until it is on the new target."""
    yaw, pitch = device_to_angles(clip.x, clip.y)
    leaving, arriving = [], []
    for change in targets.time[1:]:
        at = int(np.searchsorted(clip.time, change))
        moved = np.hypot(yaw[at:] - yaw[at], pitch[at:] - pitch[at]) > 1.0
        if moved.any():
            leaving.append(float(clip.time[at + int(np.argmax(moved))] - change))
        on = error[at:] < ON_TARGET_DEG
        if on.any():
            arriving.append(float(clip.time[at + int(np.argmax(on))] - change))
    return leaving, arriving


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--duration", type=float, default=60.0)
    args = parser.parse_args()
    times = np.arange(0.0, args.duration, CHANGE_S)
    points = np.array([POINTS[k % len(POINTS)] for k in range(len(times))])
    print(
        "| attention | on target | hold error p50 / p95 (deg) | leaving p10 / p50 / p90 (s) | arriving p50 / p90 (s) |"
    )
    print("| --- | --- | --- | --- | --- |")
    windows = []  # the played clips at full attention, as 5 s windows
    with tempfile.TemporaryDirectory() as folder:
        for attention in ATTENTION:
            look_at = LookAt(GazeTargets(times, points[:, 0], points[:, 1]), attention)
            on, held, leaving, arriving = [], [], [], []
            for code in CODES:
                for seed in range(args.seeds):
                    error, clip = played_errors(code, seed, look_at, args.duration, Path(folder))
                    since = clip.time - times[np.searchsorted(times, clip.time, side="right") - 1]
                    clear = np.convolve(clip.blink > 0, np.ones(13), "same") == 0
                    kept = error[(since >= SETTLE_S) & clear]
                    on.append(np.mean(kept < ON_TARGET_DEG))
                    held.append(kept[kept < ON_TARGET_DEG] if attention < 1 else kept)
                    more_leaving, more_arriving = change_times(clip, error, look_at.targets)
                    leaving += more_leaving
                    arriving += more_arriving
                    if attention == 1.0:
                        frames = clip.frames()
                        whole = len(frames) // WINDOW * WINDOW
                        windows.append(frames[:whole].reshape(-1, WINDOW, 4))
            held_error = np.concatenate(held)
            print(
                f"| {attention:g} | {np.mean(on):.3f} | {np.percentile(held_error, 50):.2f} / "
                f"{np.percentile(held_error, 95):.2f} | "
                + " / ".join(f"{v:.3f}" for v in np.percentile(leaving, [10, 50, 90]))
                + " | "
                + " / ".join(f"{v:.3f}" for v in np.percentile(arriving, [50, 90]))
                + " |"
            )
    print(
        f"\n{len(CODES)} codes x {args.seeds} seeds x {args.duration:g} s per attention; a target every {CHANGE_S:g} s"
    )
    slope, intercept = realism.main_sequence(np.concatenate(windows))
    peak = realism.peak_speed(np.concatenate(windows))
    print(
        f"\nsaccades at full attention, through the 60 Hz detector: main sequence {slope * 1e3:.2f} ms/deg + "
        f"{intercept * 1e3:.1f} ms, median peak speed over 10 deg {peak:.0f} deg/s"
    )
    with tempfile.TemporaryDirectory() as folder:
        head_rows(args.seeds, Path(folder))


if __name__ == "__main__":
    main()
