"""Blink flags to an eyelid closure weight with a physiological profile.

A blink run (flag 1 from its first flagged sample until the next unflagged one) closes the
lids over ``CLOSE_S`` (about 90 ms), holds them closed until the run ends, then opens
them over ``OPEN_S`` (about 200 ms). Both phases are smoothstep ramps, so the weight
never jumps: fast close, slower open, as real blinks are.
"""

from __future__ import annotations

import numpy as np

from .runs import runs

CLOSE_S = 0.09
OPEN_S = 0.20


def blink_runs(time: np.ndarray, blink: np.ndarray) -> np.ndarray:
    """(B, 2) start and end times (s) of each run of blink == 1."""
    starts, stops = runs(np.asarray(blink).astype(bool))
    ends = np.asarray(time)[np.minimum(stops, len(time) - 1)]
    return np.stack([np.asarray(time)[starts], ends], axis=-1).reshape(-1, 2)


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def eyelid_weights(runs: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(N,) lid closure in [0, 1] at ``times`` (s) for blink ``runs`` (from blink_runs)."""
    weights = np.zeros(len(times))
    for start, end in runs:
        closed_until = max(end, start + CLOSE_S)
        window = slice(*np.searchsorted(times, (start, closed_until + OPEN_S)))
        t = times[window]
        closing = _smoothstep((t - start) / CLOSE_S)
        opening = 1.0 - _smoothstep((t - closed_until) / OPEN_S)
        weights[window] = np.maximum(weights[window], np.minimum(closing, opening))
    return weights
