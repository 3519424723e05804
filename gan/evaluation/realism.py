"""Realism measures of windows as a viewer sees them: numpy only.

Input: (W, T, 4) windows at 60 Hz as a viewer sees them: x, y in device space ([0, 1], y grows
downward), pupil in mm, blink 0/1; recordings through gan.data.animation_view (which takes their tracker
spikes and pupil noise out), synthetic tracks as their exported file plays them (gan.sampling.as_played);
where needed (W, 5) O, C, E, A, N bins (0..2) and (W,) owners (participant ids).

Units: gaze steps and spreads in device units (a step is sqrt(dx^2 + dy^2) from frame k to k + 1);
pupil in mm; saccade amplitudes in degrees and durations in seconds (gan.data.saccades); blink rates in
blinks per minute. A step "touches a blink" when frame k or k + 1 is a blink frame; such steps are
left out of the step measures (gaze and pupil there are interpolated by the cleaning).

- ``realism``: pooled measures (border, spread, steps, stillness, pupil steps);
- ``event_distances``: Wasserstein-1 per trait, bin and gan.data.saccades measure against the real windows
  of the bin, and ``real_floor``: the same between two halves of the real participants;
- ``main_sequence`` and ``peak_speed``: saccade duration against amplitude, and peak speeds;
- ``per_bin_summary``: gan.data.stats' per-bin blink rate and means.
"""

from __future__ import annotations

import numpy as np

from ..data.labels import BIN_LETTERS, TRAITS
from ..data.saccades import MEASURES, RATE_HZ, detect, step_speed
from ..data.stats import per_bin_stats
from .metrics import wasserstein_1

BORDER = 0.02  # device units: a frame closer than this to an edge of [0, 1] is at the border
STILL = 0.005  # device units: a step shorter than this is still


def realism(windows: np.ndarray) -> dict[str, float]:
    """Pooled measures of windows as seen (module docstring for units)."""
    seen = np.asarray(windows, np.float64)
    clear = _clear_steps(seen)
    steps = _gaze_steps(seen)[clear]
    pupil = _pupil_steps(seen)[clear]
    result = {
        "border": float(_at_border(seen).mean()),
        "spread_x": float(np.median(seen[..., 0].std(axis=1))),
        "spread_y": float(np.median(seen[..., 1].std(axis=1))),
    }
    result |= dict(zip(("step_p50", "step_p90"), np.percentile(steps, [50, 90]).tolist()))
    result["still"] = float(np.mean(steps < STILL))
    pupil_names = ("pupil_step_p50", "pupil_step_p90", "pupil_step_p99")
    result |= dict(zip(pupil_names, np.percentile(pupil, [50, 90, 99]).tolist()))
    return result


def event_distances(
    windows: np.ndarray, bins: np.ndarray, real: np.ndarray, real_bins: np.ndarray
) -> dict[tuple[str, str, str], float]:
    """{(trait, bin letter, measure): W1} between the gan.data.saccades measures (unfiltered)
    of the windows of that bin and of the real windows of that bin; NaN where a side has no event."""
    ours, theirs = _events(windows), _events(real)
    result = {}
    for index, trait in enumerate(TRAITS):
        for b, letter in enumerate(BIN_LETTERS):
            for measure in MEASURES:
                (mine, where), (real_values, real_where) = ours[measure], theirs[measure]
                result[trait, letter, measure] = wasserstein_1(
                    mine[bins[where, index] == b], real_values[real_bins[real_where, index] == b]
                )
    return result


def real_floor(
    real: np.ndarray, real_bins: np.ndarray, real_owners: np.ndarray, seed: int = 0
) -> dict[tuple[str, str, str], float]:
    """event_distances between the real windows of two random halves of the participants (a bin whose
    participants all fell in one half gives NaN)."""
    first = _first_half(np.asarray(real_owners), np.random.default_rng(seed))
    return event_distances(real[first], real_bins[first], real[~first], real_bins[~first])


def saccades(windows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Amplitude (deg), duration (s: (end - first) / 60) and peak step speed (deg/s) of each saccade that
    gan.data.saccades detects."""
    events = detect(np.asarray(windows, np.float64))
    found = events.saccades
    speed = step_speed(events.directions)
    peaks = np.array([speed[w, first:end].max() for w, first, end in zip(found.window, found.first, found.end)])
    return events.measures()["saccade_amplitude"][0], (found.end - found.first) / RATE_HZ, peaks


def main_sequence(windows: np.ndarray) -> tuple[float, float]:
    """(slope s/deg, intercept s) of the least-squares line of saccade duration against amplitude."""
    amplitude, duration, _ = saccades(windows)
    slope, intercept = np.polyfit(amplitude, duration, 1)
    return float(slope), float(intercept)


def peak_speed(windows: np.ndarray, min_amplitude_deg: float = 10.0) -> float:
    """Median peak speed (deg/s) of the saccades larger than ``min_amplitude_deg`` (NaN if none)."""
    amplitude, _, peaks = saccades(windows)
    large = peaks[amplitude > min_amplitude_deg]
    return float(np.median(large)) if len(large) else float("nan")


def per_bin_summary(windows: np.ndarray, bins: np.ndarray) -> dict:
    """gan.data.stats.per_bin_stats: per trait and bin letter, window count, blinks per minute, mean x, mean y and
    mean pupil (mm)."""
    return per_bin_stats(np.asarray(windows, np.float64), bins)


def _gaze_steps(view: np.ndarray) -> np.ndarray:
    """(W, T - 1) gaze step lengths, device units."""
    return np.hypot(np.diff(view[..., 0], axis=1), np.diff(view[..., 1], axis=1))


def _pupil_steps(view: np.ndarray) -> np.ndarray:
    """(W, T - 1) |pupil change| per frame, mm."""
    return np.abs(np.diff(view[..., 2], axis=1))


def _clear_steps(view: np.ndarray) -> np.ndarray:
    """(W, T - 1) bool: the step touches no blink frame."""
    closed = view[..., 3] > 0.5
    return ~(closed[:, 1:] | closed[:, :-1])


def _at_border(view: np.ndarray) -> np.ndarray:
    """(W, T) bool: x or y closer than BORDER to 0 or 1."""
    gaze = view[..., :2]
    return np.any((gaze < BORDER) | (gaze > 1 - BORDER), axis=-1)


def _first_half(owners: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(W,) bool: the windows of a random half of the participants (the smaller half if odd)."""
    participants = rng.permutation(np.unique(owners))
    return np.isin(owners, participants[: len(participants) // 2])


def _events(windows: np.ndarray) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """gan.data.saccades measures (samples, window of each) of windows as seen, unfiltered."""
    return detect(np.asarray(windows, np.float64), filtered=False).measures()
