"""Blink flags to an eyelid closure weight with a physiological profile.

The tracker flags ``Blink`` once the lid already covers the pupil, so the lids must cover it
on every flagged sample. For a blink run (flag 1 from its first flagged sample until the
next unflagged one) the lids start closing ``LEAD_S`` (55 ms) before the first flagged
sample, close over ``CLOSE_S`` (80 ms; closure ``PUPIL_COVERED`` or more from the first
flagged sample on, full 25 ms later), hold closed until the run ends, then open over
``OPEN_S`` (150 ms, about 1.9 times slower than closing, as real blinks do). Both phases are
smoothstep ramps, so the weight never jumps.
"""

from __future__ import annotations

import numpy as np

from .runs import runs

LEAD_S = 0.055
CLOSE_S = 0.08
OPEN_S = 0.15
PUPIL_COVERED = 0.75
"""Closure at which the reference head's upper lid edge (24 deg above the eye's centre open,
19.6 deg below closed, blended linearly) lies under the lower edge of a 3 mm pupil looking
straight ahead (7.2 deg below the centre): 24 - 43.6 * 0.75 = -8.7 deg."""


def covered_after_s() -> float:
    """Seconds the lids still cover the pupil (closure at least ``PUPIL_COVERED``) after a run of at least
    ``CLOSE_S - LEAD_S`` ends: the opening ramp's time to fall to ``PUPIL_COVERED`` (49 ms)."""
    low, high = 0.0, 1.0
    for _ in range(60):  # smoothstep is increasing: bisect 1 - smoothstep(u) = PUPIL_COVERED
        middle = (low + high) / 2
        low, high = (middle, high) if 1.0 - _smoothstep(np.array(middle)) > PUPIL_COVERED else (low, middle)
    return float(low * OPEN_S)


def blink_runs(time: np.ndarray, blink: np.ndarray) -> np.ndarray:
    """(B, 2) start and end times (s) of each run of blink == 1."""
    starts, stops = runs(np.asarray(blink).astype(bool))
    ends = np.asarray(time)[np.minimum(stops, len(time) - 1)]
    return np.stack([np.asarray(time)[starts], ends], axis=-1).reshape(-1, 2)


def _smoothstep(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u)


def covered(closure: np.ndarray) -> np.ndarray:
    """1 where a lid closure (0 open, 1 closed) covers the pupil (at least ``PUPIL_COVERED``), else 0: the frames an
    eye tracker filming the character would flag as a blink."""
    return (np.asarray(closure) >= PUPIL_COVERED - 1e-6).astype(np.uint8)


def eyelid_weights(runs: np.ndarray, times: np.ndarray) -> np.ndarray:
    """(N,) lid closure in [0, 1] at ``times`` (s) for blink ``runs`` (from blink_runs)."""
    weights = np.zeros(len(times))
    for start, end in runs:
        closing_from = start - LEAD_S
        closed_until = max(end, closing_from + CLOSE_S)
        window = slice(*np.searchsorted(times, (closing_from, closed_until + OPEN_S)))
        t = times[window]
        closing = _smoothstep((t - closing_from) / CLOSE_S)
        opening = 1.0 - _smoothstep((t - closed_until) / OPEN_S)
        weights[window] = np.maximum(weights[window], np.minimum(closing, opening))
    return weights
