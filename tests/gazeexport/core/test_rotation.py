"""gazeexport.core.rotation: quaternions and rotation matrices."""

import numpy as np

from gazeexport.core.rotation import matrix_quaternion, quaternion_matrix


def test_quaternion_round_trip():
    rng = np.random.default_rng(0)
    for q in rng.normal(size=(50, 4)):
        q /= np.linalg.norm(q)
        back = matrix_quaternion(quaternion_matrix(q))
        assert min(np.abs(back - q).max(), np.abs(back + q).max()) < 1e-12
