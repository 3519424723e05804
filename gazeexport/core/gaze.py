"""Gaze geometry: device space to angles, directions and eye rotations.

Device space (the data set's): x in [0, 1] left to right, y in [0, 1] growing downward,
(0.5, 0.5) straight ahead, over the SMI glasses' 60 x 46 degree field of view.
Head space (glTF): +X the character's left, +Y up, +Z forward. The gaze ray is the ray
through the scene camera's image plane:  d = normalize((-(2x-1) tan 30deg, (1-2y) tan 23deg, 1)).
Angles: yaw (degrees, + toward +X, the character's left) and pitch (degrees, + up).
Eye rotations are Fick-gimbal look rotations (yaw about +Y, then pitch about the rotated +X)
that take +Z to the gaze direction, with no roll.
"""

from __future__ import annotations

import numpy as np

FIELD_OF_VIEW_DEG = (60.0, 46.0)
_HALF_TAN = np.tan(np.radians(np.array(FIELD_OF_VIEW_DEG) / 2))


def device_to_angles(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Yaw and pitch (degrees) of the gaze ray through device point (x, y)."""
    dx = -(2.0 * np.asarray(x) - 1.0) * _HALF_TAN[0]
    dy = (1.0 - 2.0 * np.asarray(y)) * _HALF_TAN[1]
    return np.degrees(np.arctan(dx)), np.degrees(np.arctan2(dy, np.hypot(dx, 1.0)))


def angles_to_device(yaw_deg: np.ndarray, pitch_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Device point (x, y) of the gaze ray with yaw and pitch (degrees): the inverse of device_to_angles."""
    dx = np.tan(np.radians(yaw_deg))
    dy = np.tan(np.radians(pitch_deg)) * np.hypot(dx, 1.0)
    return (1.0 - dx / _HALF_TAN[0]) / 2.0, (1.0 - dy / _HALF_TAN[1]) / 2.0


def angles_to_directions(yaw_deg: np.ndarray, pitch_deg: np.ndarray) -> np.ndarray:
    """(N, 3) unit gaze directions in head space from yaw and pitch (degrees)."""
    yaw, pitch = np.radians(yaw_deg), np.radians(pitch_deg)
    return np.stack([np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)], axis=-1)


def directions_to_angles(directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(yaw, pitch) degrees of (N, 3) unit head-space directions: the inverse of angles_to_directions."""
    return (
        np.degrees(np.arctan2(directions[:, 0], directions[:, 2])),
        np.degrees(np.arcsin(np.clip(directions[:, 1], -1.0, 1.0))),
    )


def device_to_directions(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(N, 3) unit gaze directions in head space for device points (device_to_angles, then angles_to_directions)."""
    return angles_to_directions(*device_to_angles(x, y))


def converge(
    directions: np.ndarray, eye_centres: dict[str, np.ndarray], focus_m: float | np.ndarray
) -> dict[str, np.ndarray]:
    """Each eye's (N, 3) unit direction to the common target midpoint + focus_m * direction (``focus_m``
    metres: one distance, or (N,) one per direction)."""
    midpoint = np.mean(list(eye_centres.values()), axis=0)
    target = midpoint + np.reshape(focus_m, (-1, 1)) * directions
    result = {}
    for name, centre in eye_centres.items():
        ray = target - centre
        result[name] = ray / np.linalg.norm(ray, axis=-1, keepdims=True)
    return result


def look_rotations(directions: np.ndarray) -> np.ndarray:
    """(N, 4) unit quaternions (x, y, z, w) turning +Z onto each direction, without roll."""
    yaw = np.arctan2(directions[:, 0], directions[:, 2])
    pitch = np.arcsin(np.clip(directions[:, 1], -1.0, 1.0))
    # q = q_yaw(about +Y) * q_pitch(about +X by -pitch, since +X rotation turns +Z down)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    cp, sp = np.cos(-pitch / 2), np.sin(-pitch / 2)
    quaternions = np.stack([cy * sp, sy * cp, -sy * sp, cy * cp], axis=-1)
    return continuous_sign(quaternions)


def continuous_sign(quaternions: np.ndarray) -> np.ndarray:
    """Flip quaternions so consecutive ones have a non-negative dot product (no 360deg spins)."""
    dots = np.einsum("ij,ij->i", quaternions[1:], quaternions[:-1])
    flips = np.concatenate([[1.0], np.cumprod(np.where(dots < 0, -1.0, 1.0))])
    return quaternions * flips[:, None]
