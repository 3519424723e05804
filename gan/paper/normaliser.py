"""The paper model's channel scale: raw features <-> [-1, 1] channels.

Features per frame: x, y (device space), pupil (mm), blink (0/1). The model sees them
normalised to [-1, 1]: x, y -> 2v - 1; pupil -> min-max over the training windows; blink ->
a soft closure 2 g - 1, g the flag smoothed by a Gaussian of ``BLINK_SIGMA_FRAMES`` (a
differentiable channel the discriminator can judge). Decoding reads closure > 0 as closed
and drops closures shorter than ``MIN_BLINK_FRAMES`` (the data's 50 ms lower bound for a
blink). ``Normaliser`` is also the checkpoint metadata's ``normaliser``, typed (gan.checkpoint_schema checks it).
"""

from __future__ import annotations

import numpy as np
from msgspec import Struct

from ..common.schema import real

BLINK_SIGMA_FRAMES = 1.0
MIN_BLINK_FRAMES = 3  # 50 ms at 60 Hz: the shortest blink the cleaning keeps; shorter closures are dropped


class Normaliser(Struct, frozen=True):
    """Maps raw features to the model's [-1, 1] channels and back (module docstring)."""

    pupil_min_mm: real(ge=0.0, le=20.0)
    pupil_max_mm: real(ge=0.0, le=20.0)

    def __post_init__(self) -> None:
        if not self.pupil_min_mm < self.pupil_max_mm:
            raise ValueError("pupil_min_mm is not below pupil_max_mm")

    @classmethod
    def fit(cls, windows: np.ndarray) -> Normaliser:
        low, high = float(windows[..., 2].min()), float(windows[..., 2].max())
        return cls(low, max(high, low + 1e-3))  # a constant pupil (tiny data sets) must not divide by zero

    def encode(self, windows: np.ndarray) -> np.ndarray:
        """(W, T, 4) raw -> (W, T, 4) in [-1, 1]."""
        out = np.empty_like(windows, dtype=np.float32)
        out[..., :2] = 2 * windows[..., :2] - 1
        out[..., 2] = 2 * (windows[..., 2] - self.pupil_min_mm) / (self.pupil_max_mm - self.pupil_min_mm) - 1
        out[..., 3] = 2 * _gaussian_smooth(windows[..., 3], BLINK_SIGMA_FRAMES) - 1
        return out

    def decode(self, channels: np.ndarray) -> np.ndarray:
        """(..., 4) model channels -> raw x, y, pupil_mm (clipped to the training range), blink 0/1."""
        out = np.empty(channels.shape, np.float64)
        out[..., :2] = np.clip((channels[..., :2] + 1) / 2, 0, 1)
        pupil = (channels[..., 2] + 1) / 2 * (self.pupil_max_mm - self.pupil_min_mm) + self.pupil_min_mm
        out[..., 2] = np.clip(pupil, self.pupil_min_mm, self.pupil_max_mm)
        out[..., 3] = _drop_short_runs(channels[..., 3] > 0, MIN_BLINK_FRAMES)
        return out

    def to_json(self) -> dict:
        return {"pupil_min_mm": self.pupil_min_mm, "pupil_max_mm": self.pupil_max_mm}


def _drop_short_runs(flags: np.ndarray, length: int) -> np.ndarray:
    """Flags along the last axis with runs shorter than ``length`` removed (a morphological opening)."""
    pad = [(0, 0)] * (flags.ndim - 1)
    padded = np.pad(flags, pad + [(0, length - 1)])
    eroded = np.logical_and.reduce([padded[..., k : k + flags.shape[-1]] for k in range(length)])
    padded = np.pad(eroded, pad + [(length - 1, 0)])
    return np.logical_or.reduce([padded[..., k : k + flags.shape[-1]] for k in range(length)])


def _gaussian_smooth(flags: np.ndarray, sigma: float) -> np.ndarray:
    radius = int(np.ceil(3 * sigma))
    kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(flags, [(0, 0)] * (flags.ndim - 1) + [(radius, radius)], mode="edge")
    return np.apply_along_axis(lambda row: np.convolve(row, kernel, mode="valid"), -1, padded)
