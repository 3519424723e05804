"""The head joining a directed clip's large gaze shifts, and the eyes' counter-rotation.

Input: the clip's gaze in the head's rest frame (yaw, pitch deg per 60 Hz frame: the rendered directed
track) and its shifts (gan.events.directed: when each saccade to a new target starts, and the target).
The head turns towards each new target by a share that grows with the shift: none up to
``HEAD_FREE_DEG``, then ``HEAD_SLOPE`` of the amplitude beyond it. Freedman & Sparks (1997) find the
head's contribution growing roughly linearly from 20-25 deg, and the eye saturating near 35 deg in the
orbit: with the slope chosen, a 40 deg shift gives the head 12 deg. The amplitude is the target's angle
from where the head points. The head turns further where the eyes would otherwise hold the target more
than ``EYES_REACH_DEG`` (yaw, pitch) from straight ahead in the head, inside their 30 x 23 deg field: a
target 45 deg to the side turns the head 18 deg and leaves the eyes 27.
The head starts ``HEAD_LAG_S`` after the eyes (the eyes lead in head-free shifts) and moves more
slowly: for ``HEAD_BASE_S`` + ``HEAD_S_PER_DEG`` x its amplitude, on a minimum-jerk profile; between
shifts it holds. Glances away do not move it: they are the personality's own landing points around where
the head points (gan.events.directed's glance headings, ``head_steps``' running sum).

Output: the head's yaw and pitch per frame, and the eyes' direction in the turned head (the gaze turned
back by the head's rotation), held at the edge of the eyes' field (device space): a shift beyond it
lands as the head brings the eyes' limit to the target, as in head-free shifts whose eyes saturate in
the orbit; once they have landed, while the head still turns, the eyes counter-rotate, as the
vestibulo-ocular reflex does, and the gaze stays on target.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.gaze import angles_to_device, angles_to_directions, device_to_angles
from gazeexport.core.targets import GazeTargets

from .scanpath import RATE_HZ

HEAD_FREE_DEG = 20.0
HEAD_SLOPE = 0.6
HEAD_LAG_S = 0.04
HEAD_BASE_S = 0.2
HEAD_S_PER_DEG = 0.005
EYES_REACH_DEG = np.array([27.0, 20.0])


def minimum_jerk(w: np.ndarray) -> np.ndarray:
    """Share of a movement done at time fraction w in [0, 1] (Flash & Hogan 1985)."""
    w = np.clip(w, 0.0, 1.0)
    return w**3 * (10.0 - 15.0 * w + 6.0 * w * w)


def head_share_deg(amplitude_deg: float) -> float:
    """Degrees the head turns for a target ``amplitude_deg`` from where it points (module docstring)."""
    return HEAD_SLOPE * max(0.0, amplitude_deg - HEAD_FREE_DEG)


def head_steps(targets: GazeTargets) -> np.ndarray:
    """(n, 2) yaw, pitch (deg) the head turns at the shift to each of the n targets, taken in order from
    rest (module docstring); their running sum is where it points during each target's hold."""
    steps, now = np.zeros((len(targets), 2)), np.zeros(2)
    for k, target in enumerate(np.column_stack(device_to_angles(targets.x, targets.y))):
        offset = target - now
        amplitude = float(np.hypot(*offset))
        step = offset * (head_share_deg(amplitude) / max(amplitude, 1e-9))
        steps[k] = offset - np.clip(offset - step, -EYES_REACH_DEG, EYES_REACH_DEG)  # the eyes within their reach
        now = now + steps[k]
    return steps


def head_angles(frames: int, shifts_s: np.ndarray, steps_deg: np.ndarray) -> np.ndarray:
    """(frames, 2) head yaw, pitch (deg) at 60 Hz, from rest, for turns of ``steps_deg`` ((k, 2), head_steps)
    whose shifts start at ``shifts_s`` (k,) s."""
    times = np.arange(frames) / RATE_HZ
    head = np.zeros((frames, 2))
    for start_s, step in zip(np.asarray(shifts_s, float), steps_deg):
        turn = float(np.hypot(*step))
        if turn > 0.0:
            duration = HEAD_BASE_S + HEAD_S_PER_DEG * turn
            head += step[None, :] * minimum_jerk((times - start_s - HEAD_LAG_S) / duration)[:, None]
    return head


def eyes_in_head(yaw_deg: np.ndarray, pitch_deg: np.ndarray, head_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Device x, y of the gaze (yaw, pitch deg in the head's rest frame) seen from the turned head
    (``head_deg`` (frames, 2) yaw, pitch: the Fick rotation R = R_y(yaw) R_x(-pitch) of
    gazeexport.core.gaze.look_rotations), held within the eyes' field: R^T applied to each gaze ray."""
    x, y, z = angles_to_directions(yaw_deg, pitch_deg).T
    turn, tilt = np.radians(head_deg[:, 0]), np.radians(head_deg[:, 1])
    x, z = np.cos(turn) * x - np.sin(turn) * z, np.sin(turn) * x + np.cos(turn) * z  # R_y(-yaw)
    y, z = np.cos(tilt) * y - np.sin(tilt) * z, np.sin(tilt) * y + np.cos(tilt) * z  # then R_x(pitch)
    eye_x, eye_y = angles_to_device(np.degrees(np.arctan2(x, z)), np.degrees(np.arcsin(np.clip(y, -1.0, 1.0))))
    return np.clip(eye_x, 0.0, 1.0), np.clip(eye_y, 0.0, 1.0)


def turn_head(track: np.ndarray, shifts_s: np.ndarray, steps_deg: np.ndarray) -> np.ndarray:
    """(frames, 6) x, y (the eyes in the turned head), pupil, blink, head yaw, head pitch (deg) of a rendered
    directed (frames, 4) ``track`` whose shifts start at ``shifts_s`` and turn the head by ``steps_deg``."""
    head = head_angles(len(track), shifts_s, steps_deg)
    x, y = eyes_in_head(*device_to_angles(track[:, 0], track[:, 1]), head)
    return np.column_stack([x, y, track[:, 2], track[:, 3], head])
