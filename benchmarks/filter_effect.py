"""What the gaze filter does to recorded data: frame-to-frame steps before and after.

Usage: python benchmarks/filter_effect.py [HOPPE_DIR]   (default $GAZEEXPORT_DATA or ../shared/datasets/hoppe2018)
For each complete participant: the cleaned recording (gazeexport.core.hoppe) at 60 fps, the
cyclopean gaze angle step per frame without and with gazeexport.core.filter; printed pooled over
all participants: median step, 99th percentile, and the share of steps faster than the
eye's physiological peak (700 deg/s).
"""

import os
import sys
from pathlib import Path

import numpy as np

from gazeexport.animation.animate import frame_times
from gazeexport.core.errors import InputError
from gazeexport.core.filter import PEAK_VELOCITY_DEG_S, filter_gaze
from gazeexport.core.gaze import angles_to_directions, device_to_angles
from gazeexport.core.hoppe import read_participant

FPS = 60.0


def steps_deg(yaw, pitch):
    d = angles_to_directions(yaw, pitch)
    return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", d[1:], d[:-1]), -1, 1)))


def main():
    root = Path(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GAZEEXPORT_DATA", "../shared/datasets/hoppe2018"))
    raw, filtered, used = [], [], []
    for participant in range(42):
        try:
            track, _ = read_participant(root, participant)
        except InputError:
            continue
        times = frame_times(track.duration, FPS) + track.time[0]
        yaw, pitch = device_to_angles(np.interp(times, track.time, track.x), np.interp(times, track.time, track.y))
        raw.append(steps_deg(yaw, pitch))
        filtered.append(steps_deg(*filter_gaze(yaw, pitch, FPS)))
        used.append(participant)
    limit = PEAK_VELOCITY_DEG_S / FPS
    print(f"{len(used)} participants, {sum(map(len, raw))} frame steps at {FPS:g} fps")
    for name, steps in (("raw (--no-filter)", np.concatenate(raw)), ("filtered (default)", np.concatenate(filtered))):
        print(
            f"{name:20s} median {np.median(steps):.3f} deg/frame, p99 {np.percentile(steps, 99):.2f} deg/frame, "
            f"faster than {PEAK_VELOCITY_DEG_S:g} deg/s: {100 * np.mean(steps > limit + 1e-9):.3f} %"
        )


if __name__ == "__main__":
    main()
