"""Per-bin statistics of windows: what the evidence table compares (real vs synthetic).

Per trait and bin: window count, blink rate (blink onsets per minute at 60 Hz), mean x,
mean y and mean pupil (mm). Also the seam ratio of a long sampled track, and the pupil pulses of a trace:
a peak or trough that stands at least ``PULSE_MM`` above (below) every value in the ``PULSE_S`` before it
and in the ``PULSE_S`` after it (a swell and its return within half a second each way, which slow pupils
never make), what the strong test's features (gan.evaluation.rich_features) and the hippus fit
(gan.events.scanpath) count alike.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.gaze import angles_to_directions, device_to_angles
from gazeexport.core.rates import RATE_HZ
from gazeexport.core.runs import runs

from .labels import BIN_LETTERS, TRAITS

PULSE_MM = 0.5
PULSE_S = 0.5


def blinks_per_minute(blink: np.ndarray) -> float:
    """Blink onsets per minute over (W, T) 0/1 flags (an onset: 0 -> 1, or 1 at a window start)."""
    flags = np.asarray(blink) > 0.5
    onsets = flags[:, 0].sum() + np.sum(flags[:, 1:] & ~flags[:, :-1])
    return float(onsets / (flags.size / RATE_HZ / 60.0))


def window_stats(windows: np.ndarray) -> dict:
    """Statistics of (W, T, 4) raw windows (x, y, pupil_mm, blink)."""
    return {
        "windows": len(windows),
        "blinks_per_min": round(blinks_per_minute(windows[..., 3]), 2),
        "mean_x": round(float(windows[..., 0].mean()), 4),
        "mean_y": round(float(windows[..., 1].mean()), 4),
        "mean_pupil_mm": round(float(windows[..., 2].mean()), 3),
    }


def per_bin_stats(windows: np.ndarray, bins: np.ndarray) -> dict:
    """{"O": {"L": stats, "M": ..., "H": ...}, ...} over raw windows and their (W, 5) bins."""
    result = {}
    for index, trait in enumerate(TRAITS):
        result[trait] = {
            letter: window_stats(windows[bins[:, index] == b])
            for b, letter in enumerate(BIN_LETTERS)
            if np.any(bins[:, index] == b)
        }
    return result


def seam_ratio(raw: np.ndarray, seams: list[int]) -> float:
    """Mean gaze step (degrees between consecutive rays) at the seams over the mean step
    elsewhere, for (N, >=2) raw frames (x, y device space) and the seams' first frames."""
    directions = angles_to_directions(*device_to_angles(raw[:, 0], raw[:, 1]))
    steps = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", directions[1:], directions[:-1]), -1, 1)))
    at = np.array(seams) - 1  # the step from frame seam - 1 to the seam
    return float(steps[at].mean() / np.delete(steps, at).mean())


def pulses(pupil: np.ndarray, usable: np.ndarray | None = None) -> int:
    """Pupil pulses (module docstring) in a (T,) pupil trace (mm); ``usable`` (T,) bool marks the frames
    a pulse may stand on (default all)."""
    pupil = np.asarray(pupil, np.float64)
    reach = int(PULSE_S * RATE_HZ)
    if len(pupil) < 2 * reach + 1:
        return 0
    windows = np.lib.stride_tricks.sliding_window_view(pupil, 2 * reach + 1)
    centre = windows[:, reach]
    before, after = windows[:, :reach], windows[:, reach + 1 :]
    peak = (centre - before.max(axis=1) >= 0) & (centre - before.min(axis=1) >= PULSE_MM)
    peak &= (centre - after.max(axis=1) >= 0) & (centre - after.min(axis=1) >= PULSE_MM)
    trough = (before.min(axis=1) - centre >= 0) & (before.max(axis=1) - centre >= PULSE_MM)
    trough &= (after.min(axis=1) - centre >= 0) & (after.max(axis=1) - centre >= PULSE_MM)
    found = np.zeros(len(pupil), bool)
    found[reach : len(pupil) - reach] = peak | trough
    if usable is not None:
        found &= usable
    return len(runs(found)[0])
