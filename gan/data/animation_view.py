"""The animation view: what a viewer of the animated eyes sees, for real and synthetic tracks alike.

Recordings carry one-frame tracker spikes and pupil measurement noise that no eye makes; a
model should not be judged on (or trained to copy) them. The view takes them out the same
way from every source before any comparison or fit:
- x, y and pupil: a running median over ``MEDIAN_FRAMES`` (5 frames, 83 ms at 60 Hz);
- pupil: then a running mean over ``PUPIL_MEAN_FRAMES`` (9 frames, 150 ms);
- blink flags unchanged. Edges repeat the first / last value.
Input and output: (..., T, 4) x, y (device space), pupil (mm), blink (0/1) at 60 Hz.
"""

from __future__ import annotations

import numpy as np

MEDIAN_FRAMES = 5
PUPIL_MEAN_FRAMES = 9


def _windows(values: np.ndarray, width: int) -> np.ndarray:
    """(..., T, width) running windows along the last axis, edges repeated."""
    pad = [(0, 0)] * (values.ndim - 1) + [(width // 2, width // 2)]
    return np.lib.stride_tricks.sliding_window_view(np.pad(values, pad, mode="edge"), width, axis=-1)


def running_median(values: np.ndarray, width: int = MEDIAN_FRAMES) -> np.ndarray:
    """Running median along the last axis (odd ``width``), edges repeated."""
    return np.median(_windows(np.asarray(values, np.float64), width), axis=-1)


def running_mean(values: np.ndarray, width: int = PUPIL_MEAN_FRAMES) -> np.ndarray:
    """Running mean along the last axis (odd ``width``), edges repeated."""
    return _windows(np.asarray(values, np.float64), width).mean(axis=-1)


def animation_view(frames: np.ndarray) -> np.ndarray:
    """(..., T, 4) frames as a viewer sees them (module docstring), float64; one channel at a time, so the
    running windows of a long track hold one channel's frames at once."""
    out = np.array(frames, np.float64)
    for channel in range(3):
        out[..., channel] = running_median(out[..., channel])
    out[..., 2] = running_mean(out[..., 2])
    return out
