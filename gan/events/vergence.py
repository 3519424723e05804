"""How far both eyes converge in a directed clip whose targets are points (gazeexport.core.targets).

The vergence (in dioptres, 1 / distance in metres) is each target's from the saccade that shifts the
gaze to it (gan.events.directed's shifts): it moves there on a minimum-jerk profile lasting
``VERGENCE_S`` from the previous target's, and holds through the target's glances. Before the first
shift it is the first target's. ``VERGENCE_S`` is our choice, not a fit (the data set records no
vergence): vergence is slower than a saccade, and quicker when a saccade carries it than alone.
"""

from __future__ import annotations

import numpy as np

from .head import minimum_jerk
from .scanpath import RATE_HZ

VERGENCE_S = 0.4


def focus_distances(
    frames: int, shifts_s: np.ndarray, shift_targets: np.ndarray, distances_m: np.ndarray
) -> np.ndarray:
    """(frames,) metres to the point the eyes converge on at 60 Hz (module docstring), for saccades to targets
    ``shift_targets`` (k,) starting at ``shifts_s`` (k,) s (-inf: held from before the clip), targets
    ``distances_m`` metres away."""
    times = np.arange(frames) / RATE_HZ
    levels = 1.0 / np.asarray(distances_m, float)[np.asarray(shift_targets, int)]
    if not len(levels):
        return np.full(frames, float(distances_m[0]))
    dioptres = np.full(frames, levels[0])
    for start_s, step in zip(np.asarray(shifts_s, float)[1:], np.diff(levels)):
        dioptres += step * minimum_jerk((times - start_s) / VERGENCE_S)
    return 1.0 / dioptres
