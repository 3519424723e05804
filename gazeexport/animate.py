"""Animate: GazeTrack + Rig -> Curves (eye joint rotations and morph target weights).

- Frames at k / fps from the track's first sample (time 0 in the animation) to its last.
- Gaze: the track's x, y are interpolated linearly at the frame times, turned into yaw and
  pitch, cleaned by gazeexport.filter (unless ``smooth=False``: then the eyes follow the
  track exactly), and both eyes converge on one target ``focus_m`` metres ahead
  (gazeexport.gaze). The reference rig's eyes rest looking along +Z with identity rotation.
- Blinks: gazeexport.blink's closure profile drives ``eyeBlinkLeft/Right``.
- Lids follow vertical gaze: ``eyeLookUp*`` = clip(pitch / look_pitch, 0, 1) and
  ``eyeLookDown*`` = clip(-pitch / look_pitch, 0, 1), both scaled by (1 - blink) so a
  closed lid is exactly the blink shape.
- Pupil: weight = (pupil_mm - low) / (high - low) over the rig's ``pupil_range_mm``, clipped.
"""

from __future__ import annotations

import numpy as np

from .blink import blink_runs, eyelid_weights
from .curves import Curves
from .errors import InputError
from .filter import filter_gaze
from .gaze import angles_to_directions, converge, device_to_angles, look_rotations
from .rig import EYE_JOINTS, Rig
from .track import GazeTrack

SIDES = {"LeftEye": "Left", "RightEye": "Right"}


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Times (s) of the frames k / fps that cover [0, duration_s]."""
    count = int(np.floor(duration_s * fps + 1e-9)) + 1
    return np.arange(count) / fps


def animate(track: GazeTrack, rig: Rig, fps: float = 60.0, focus_m: float = 1.5, smooth: bool = True) -> Curves:
    """Bake the track onto the rig's eye joints and morph targets at ``fps`` frames per second."""
    if not fps > 0:
        raise InputError(f"fps must be positive, not {fps:g}")
    if not focus_m > 0.05:
        raise InputError(f"focus distance must exceed 0.05 m, not {focus_m:g}")
    start = track.time[0]
    times = frame_times(track.duration, fps)
    yaw, pitch = device_to_angles(np.interp(times + start, track.time, track.x), np.interp(times + start, track.time, track.y))
    if smooth:
        yaw, pitch = filter_gaze(yaw, pitch, fps)
    centres = {name: rig.joint_position(name) for name in EYE_JOINTS}
    eye_directions = converge(angles_to_directions(yaw, pitch), centres, focus_m)

    closure = eyelid_weights(blink_runs(track.time - start, track.blink), times)
    low, high = rig.pupil_range_mm
    pupil = np.clip((np.interp(times + start, track.time, track.pupil_mm) - low) / (high - low), 0.0, 1.0)
    weights: dict[str, np.ndarray] = {}
    for joint, direction in eye_directions.items():
        side = SIDES[joint]
        eye_pitch = np.degrees(np.arcsin(np.clip(direction[:, 1], -1.0, 1.0)))
        weights[f"eyeBlink{side}"] = closure
        weights[f"eyeLookUp{side}"] = np.clip(eye_pitch / rig.look_pitch_deg, 0.0, 1.0) * (1.0 - closure)
        weights[f"eyeLookDown{side}"] = np.clip(-eye_pitch / rig.look_pitch_deg, 0.0, 1.0) * (1.0 - closure)
        weights[f"pupilDilate{side}"] = pupil
    rig_targets = set(rig.target_names)
    rotations = {joint: look_rotations(direction) for joint, direction in eye_directions.items()}
    return Curves(fps, times, rotations, {name: w for name, w in weights.items() if name in rig_targets})
