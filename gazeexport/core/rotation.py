"""Rotation algebra: unit quaternions (x, y, z, w), 3x3 matrices, 4x4 rigid transforms.

Matrices act on column vectors (p' = M @ p). Quaternion products follow the matrix order:
``multiply(a, b)`` rotates by b first, then by a.
"""

from __future__ import annotations

import numpy as np


def quaternion_matrix(q) -> np.ndarray:
    """3x3 rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_quaternion(matrix: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w), w >= 0, of a 3x3 rotation matrix (Shepperd's method)."""
    m = np.asarray(matrix, dtype=float)
    trace = np.trace(m)
    candidates = np.array([trace, m[0, 0], m[1, 1], m[2, 2]])
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = np.array([(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4])
    else:
        i, j, n = (k - 1), k % 3, (k + 1) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[n, n])
        q = np.empty(4)
        q[i] = s / 4
        q[j] = (m[j, i] + m[i, j]) / s
        q[n] = (m[n, i] + m[i, n]) / s
        q[3] = (m[n, j] - m[j, n]) / s
    q /= np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Quaternion products a * b (rotate by b, then a); broadcasts over leading axes."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def transform_matrix(translation, rotation, scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """4x4 transform: scale, then rotate by the quaternion, then translate (glTF's TRS)."""
    return transform_matrices([translation], [rotation], [scale])[0]


def transform_matrices(translations, rotations, scales) -> np.ndarray:
    """(N, 4, 4) transform_matrix of each row of (N, 3) translations, (N, 4) quaternions and (N, 3) scales."""
    t, q = np.asarray(translations, dtype=float).reshape(-1, 3), np.asarray(rotations, dtype=float).reshape(-1, 4)
    matrices = np.zeros((len(q), 4, 4))
    matrices[:, :3, :3] = np.moveaxis(quaternion_matrix(q.T), (0, 1), (-2, -1))
    matrices[:, :3, :3] *= np.asarray(scales, dtype=float).reshape(-1, 1, 3)
    matrices[:, :3, 3] = t
    matrices[:, 3, 3] = 1.0
    return matrices


def decompose(matrix: np.ndarray) -> tuple[tuple, tuple, tuple]:
    """(translation, rotation quaternion, scale) of a 4x4 column-vector transform; ValueError
    for shear, mirroring or zero scale (no translation-rotation-scale reproduces those)."""
    m = np.asarray(matrix, dtype=float)
    scale = np.linalg.norm(m[:3, :3], axis=0)
    if np.any(scale <= 1e-12):
        raise ValueError("zero scale")
    rotation = m[:3, :3] / scale
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-4) or np.linalg.det(rotation) < 0:
        raise ValueError("shear or mirroring")
    return tuple(m[:3, 3]), tuple(matrix_quaternion(rotation)), tuple(scale)
