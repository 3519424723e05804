"""Animate: GazeTrack -> Behaviour (rig-free, per frame) -> Curves on a Rig (eye joint rotations, morph weights).

- Frames at k / fps from the track's first sample (time 0 in the animation) to its last.
- Gaze: the track's x, y are interpolated linearly at the frame times, turned into yaw and
  pitch, cleaned by gazeexport.core.filter (unless ``smooth=False``: then the eyes follow the
  track exactly), and both eyes converge on one target ``focus_m`` metres ahead
  (gazeexport.core.gaze). The reference rig's eyes rest looking along +Z with identity rotation.
- Blinks: gazeexport.core.blink's closure profile drives ``eyeBlinkLeft/Right``.
- Lids follow vertical gaze: ``eyeLookUp*`` = clip(pitch / look_pitch, 0, 1) and
  ``eyeLookDown*`` = clip(-pitch / look_pitch, 0, 1), both scaled by (1 - blink) so a
  closed lid is exactly the blink shape.
- Pupil: weight = (pupil_mm - low) / (high - low) over the rig's ``pupil_range_mm``, clipped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gazeexport.core.blink import blink_runs, eyelid_weights
from gazeexport.core.curves import Curves
from gazeexport.core.errors import InputError
from gazeexport.core.filter import filter_gaze
from gazeexport.core.gaze import angles_to_directions, converge, device_to_angles, look_rotations
from gazeexport.core.limits import MAX_FOCUS_M, MAX_FPS, MIN_FOCUS_M, MIN_FPS
from gazeexport.core.rates import ANIMATION_FPS
from gazeexport.core.rig import EYE_JOINTS, EYE_SIDES, HEAD_JOINT, Rig
from gazeexport.core.track import GazeTrack


def frame_times(duration_s: float, fps: float) -> np.ndarray:
    """Times (s) of the frames k / fps that cover [0, duration_s]."""
    count = int(np.floor(duration_s * fps + 1e-9)) + 1
    return np.arange(count) / fps


@dataclass(frozen=True)
class Behaviour:
    """What the eyes do at each frame, before any rig: the part every rig shares.

    ``times`` (N,) s at k / fps; ``yaw``, ``pitch`` (N,) degrees of the head-space gaze
    (gazeexport.core.gaze conventions), filtered unless asked not to; ``closure`` (N,) lid closure
    0..1 from gazeexport.core.blink; ``pupil_mm`` (N,) pupil diameter; ``head_yaw``, ``head_pitch`` (N,)
    degrees of the head's turn from rest (the gaze is then relative to the turned head), or None;
    ``focus_m`` (N,) metres to the point both eyes converge on, or None (the animation's one distance).
    """

    fps: float
    times: np.ndarray
    yaw: np.ndarray
    pitch: np.ndarray
    closure: np.ndarray
    pupil_mm: np.ndarray
    head_yaw: np.ndarray | None = None
    head_pitch: np.ndarray | None = None
    focus_m: np.ndarray | None = None

    def directions(self) -> np.ndarray:
        """(N, 3) unit gaze directions in head space (+X left, +Y up, +Z forward)."""
        return angles_to_directions(self.yaw, self.pitch)

    def focus(self, default_m: float) -> float | np.ndarray:
        """Metres to the point the eyes converge on: the behaviour's own (N,) when it has them, else ``default_m``."""
        return default_m if self.focus_m is None else self.focus_m


def bake(track: GazeTrack, fps: float = ANIMATION_FPS, smooth: bool = True) -> Behaviour:
    """Sample the track at ``fps`` frames per second: gaze angles, lid closure, pupil."""
    check_fps(fps)
    start = track.time[0]
    times = frame_times(track.duration, fps)
    yaw, pitch = device_to_angles(
        np.interp(times + start, track.time, track.x), np.interp(times + start, track.time, track.y)
    )
    if smooth:
        yaw, pitch = filter_gaze(yaw, pitch, fps)
    closure = eyelid_weights(blink_runs(track.time - start, track.blink), times)
    head = (None, None)
    if track.has_head:
        head = tuple(
            np.interp(times + start, track.time, angles) for angles in (track.head_yaw_deg, track.head_pitch_deg)
        )
    focus = None if track.focus_m is None else np.interp(times + start, track.time, track.focus_m)
    pupil = np.interp(times + start, track.time, track.pupil_mm)
    return Behaviour(fps, times, yaw, pitch, closure, pupil, *head, focus)


def check_focus(focus_m: float) -> None:
    """InputError unless the convergence distance is a sensible length (m; core.limits)."""
    if not MIN_FOCUS_M <= focus_m <= MAX_FOCUS_M:
        raise InputError(f"focus distance must be {MIN_FOCUS_M:g} to {MAX_FOCUS_M:g} m, not {focus_m:g}")


def check_fps(fps: float) -> None:
    """InputError unless the animation rate is one the tool makes (frames per second; core.limits)."""
    if not MIN_FPS <= fps <= MAX_FPS:
        raise InputError(f"fps must be {MIN_FPS:g} to {MAX_FPS:g}, not {fps:g}")


def animate(
    track: GazeTrack, rig: Rig, fps: float = ANIMATION_FPS, focus_m: float = 1.5, smooth: bool = True
) -> Curves:
    """Bake the track onto the rig's eye joints and morph targets at ``fps`` frames per second."""
    return rig_curves(bake(track, fps, smooth), rig, focus_m)


def rig_curves(behaviour: Behaviour, rig: Rig, focus_m: float = 1.5) -> Curves:
    """A baked Behaviour on a built-in rig's eye joints and morph targets (and its ``HEAD_JOINT`` when the
    behaviour turns the head), the eyes converging at ``focus_m`` metres (the behaviour's own distances where
    it has them); at the behaviour's frame rate."""
    check_focus(focus_m)
    centres = {name: rig.joint_position(name) for name in EYE_JOINTS}
    eye_directions = converge(behaviour.directions(), centres, behaviour.focus(focus_m))
    closure = behaviour.closure
    low, high = rig.pupil_range_mm
    pupil = np.clip((behaviour.pupil_mm - low) / (high - low), 0.0, 1.0)
    weights: dict[str, np.ndarray] = {}
    for joint, direction in eye_directions.items():
        side = EYE_SIDES[joint]
        eye_pitch = np.degrees(np.arcsin(np.clip(direction[:, 1], -1.0, 1.0)))
        weights[f"eyeBlink{side}"] = closure
        weights[f"eyeLookUp{side}"] = np.clip(eye_pitch / rig.look_pitch_deg, 0.0, 1.0) * (1.0 - closure)
        weights[f"eyeLookDown{side}"] = np.clip(-eye_pitch / rig.look_pitch_deg, 0.0, 1.0) * (1.0 - closure)
        weights[f"pupilDilate{side}"] = pupil
    rig_targets = set(rig.target_names)
    rotations = {joint: look_rotations(direction) for joint, direction in eye_directions.items()}
    if behaviour.head_yaw is not None:  # the eyes' joints are the head's children: their rotations are in it
        if HEAD_JOINT not in {joint.name for joint in rig.joints}:
            raise InputError(f"the {rig.name} rig has no {HEAD_JOINT} joint to turn")
        rotations[HEAD_JOINT] = look_rotations(angles_to_directions(behaviour.head_yaw, behaviour.head_pitch))
    return Curves(
        behaviour.fps, behaviour.times, rotations, {name: w for name, w in weights.items() if name in rig_targets}
    )
