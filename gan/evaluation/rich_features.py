"""Rich per-window features for the strong two-sample test: what a viewer of 5 s of eyes could notice.

Input: (W, T, 4) windows at 60 Hz (x, y device space, pupil mm, blink 0/1) as a viewer sees them: recordings
through ``gan.data.animation_view.animation_view``, synthetic tracks as their exported file plays them
(gan.sampling.as_played). Output: (W, len(NAMES)) floats,
columns as ``NAMES``; a window without the events a feature needs gets the feature's neutral value
(0, or the window length for an interval), so every row is finite.

Definitions (device units: the view's [0, 1] square; a step is the gaze's move from frame k to k + 1):
- a step "touches a blink" when frame k or k + 1 is within one frame of a blink frame; such steps are
  left out of the gaze and pupil step measures (the recordings interpolate gaze and pupil there);
- a saccade is a run of clear steps longer than ``SACCADE_STEP`` (0.03 units a frame, about 110 deg/s
  through the glasses' field of view); its amplitude is the distance from the frame before the run
  to the frame after it; a fixation is the time between two consecutive saccades of a window with
  no blink between them;
- a pupil pulse (gan.data.stats.pulses) is a peak or trough that stands at least 0.5 mm above (below)
  every value in the half second before it and in the half second after it, away from blinks: a swell
  and its return within half a second each way, which slow pupils never make;
- pupil speed and acceleration are taken over ``PUPIL_RATE_S`` (0.1 s) and ``PUPIL_ACCEL_S`` (0.25 s),
  not from frame to frame: the recordings' diameters jitter by a few hundredths of a millimetre from
  frame to frame even in the animation view (measurement noise no viewer sees, and no target), which a
  per-frame second difference measures instead of the pupil's motion; gaze steps start at the 25th
  percentile for the same reason (their 10th percentile is under 0.02 deg);
- spectra: the share of a window's (mean-removed, Hann-windowed) power in each band of ``GAZE_BANDS``
  (gaze velocity, x and y summed) or ``PUPIL_BANDS`` (pupil level);
- blink duration: frames of a blink run / 60 (runs cut by the window's edges are left out).
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.rates import RATE_HZ
from gazeexport.core.runs import runs

from ..data.stats import PULSE_S, pulses

SACCADE_STEP = 0.03  # device units per frame
BORDER = 0.02
STEP_QUANTILES = (25, 50, 75, 90, 95, 99)
PUPIL_RATE_S = 0.1
PUPIL_ACCEL_S = 0.25
PUPIL_SPEED_QUANTILES = (50, 90, 99)
GAZE_BANDS = ((0.0, 1.0), (1.0, 3.0), (3.0, 8.0), (8.0, 30.0))  # Hz
PUPIL_BANDS = ((0.0, 0.3), (0.3, 1.0), (1.0, 3.0), (3.0, 30.0))  # Hz
PUPIL_LAGS_S = (0.25, 1.0)

NAMES = (
    "mean_x",
    "mean_y",
    "std_x",
    "std_y",
    "border",
    *(f"step_p{q}" for q in STEP_QUANTILES),
    "fixation_step_p25",
    "fixation_step_p50",
    "step_accel_p90",  # second differences of the gaze, device units per frame^2
    "saccades",
    "saccade_amplitude_mean",
    "saccade_amplitude_max",
    "saccade_frames_mean",
    "fixation_duration_mean",
    "fixation_duration_max",
    "velocity_autocorr_1",
    *(f"gaze_band_{low:g}_{high:g}hz" for low, high in GAZE_BANDS),
    "pupil_mean",
    "pupil_std",
    "pupil_range",
    *(f"pupil_speed_p{q}" for q in PUPIL_SPEED_QUANTILES),  # mm/s
    "pupil_accel_p90",  # mm/s^2
    "pupil_pulses",
    *(f"pupil_autocorr_{lag:g}s" for lag in PUPIL_LAGS_S),
    *(f"pupil_band_{low:g}_{high:g}hz" for low, high in PUPIL_BANDS),
    "blinks",
    "closed",
    "blink_duration_mean",
    "blink_duration_max",
    "blink_interval_min",
    "blink_gaze_shift",  # device units from the frame before a blink to the frame after it
)
# The measures the realism tables print (a subset of NAMES), in the order they print.
TABLE = (
    "saccades",
    "saccade_amplitude_mean",
    "fixation_duration_mean",
    "std_x",
    "std_y",
    "step_p25",
    "step_p95",
    "pupil_speed_p50",
    "pupil_speed_p90",
    "blink_duration_mean",
)


def features(windows: np.ndarray) -> np.ndarray:
    """(W, len(NAMES)) features of (W, T, 4) windows as seen (module docstring)."""
    windows = np.asarray(windows, np.float64)
    return np.array([_one(frames) for frames in windows]).reshape(len(windows), len(NAMES))


def _band_shares(values: np.ndarray, bands) -> list[float]:
    """Share of the (mean-removed, Hann-windowed) power of ``values`` in each band (Hz)."""
    if values.shape[-1] < 8:
        return [0.0] * len(bands)
    power = np.abs(np.fft.rfft((values - values.mean(axis=-1, keepdims=True)) * np.hanning(values.shape[-1]))) ** 2
    power = power.reshape(-1, power.shape[-1]).sum(axis=0)
    frequency = np.fft.rfftfreq(values.shape[-1], 1.0 / RATE_HZ)
    total = max(float(power[1:].sum()), 1e-300)
    return [float(power[(frequency > low) & (frequency <= high)].sum() / total) for low, high in bands]


def _autocorrelation(values: np.ndarray, lag: int) -> float:
    values = values - values.mean()
    if len(values) <= lag or np.dot(values, values) <= 0:
        return 0.0
    return float(np.dot(values[:-lag], values[lag:]) / np.dot(values, values))


def _quantiles(values: np.ndarray, q) -> list[float]:
    return np.percentile(values, q).tolist() if len(values) else [0.0] * len(q)


def _one(frames: np.ndarray) -> list[float]:
    """The NAMES of one (T, 4) window as seen."""
    closed = frames[:, 3] > 0.5
    x, y, pupil = frames[:, 0], frames[:, 1], frames[:, 2]
    return [*_position(frames), *_gaze_motion(x, y, closed), *_pupil(pupil, closed), *_blinks(x, y, closed)]


def _position(frames: np.ndarray) -> list[float]:
    """mean_x .. border: where the gaze is and how widely it ranges over the (T, 4) window."""
    x, y = frames[:, 0], frames[:, 1]
    return [
        x.mean(),
        y.mean(),
        x.std(),
        y.std(),
        float(np.any((frames[:, :2] < BORDER) | (frames[:, :2] > 1 - BORDER), axis=1).mean()),
    ]


def _gaze_motion(x: np.ndarray, y: np.ndarray, closed: np.ndarray) -> list[float]:
    """step_p25 .. the gaze bands: the gaze's steps, saccades, fixations and spectrum, over the steps clear of
    the (T,) ``closed`` frames (module docstring)."""
    count = len(x)
    near = closed.copy()
    near[1:] |= closed[:-1]
    near[:-1] |= closed[1:]
    clear = ~(near[1:] | near[:-1])  # (T - 1,) steps clear of blinks
    dx, dy = np.diff(x), np.diff(y)
    step = np.hypot(dx, dy)
    fast = (step > SACCADE_STEP) & clear
    first, stop = runs(fast)
    inside = (first > 0) & (stop < count - 1)
    amplitude = np.hypot(x[stop] - x[first], y[stop] - y[first])[inside] if len(first) else np.zeros(0)
    blinks_before = np.concatenate([[0], np.cumsum(closed)])
    gaps = [
        (first[k + 1] - stop[k]) / RATE_HZ
        for k in range(len(first) - 1)
        if blinks_before[first[k + 1] + 1] == blinks_before[stop[k]]
    ]
    in_fixation = clear & ~fast
    for start, end in zip(first, stop):  # the frames next to a saccade are part of it
        in_fixation[max(start - 1, 0) : end + 1] = False
    accel = np.hypot(np.diff(dx), np.diff(dy))[clear[1:] & clear[:-1]]
    velocity = np.stack([dx, dy])[:, clear]
    return [
        *_quantiles(step[clear], STEP_QUANTILES),
        *_quantiles(step[in_fixation], (25, 50)),
        *_quantiles(accel, (90,)),
        float(inside.sum()),
        float(amplitude.mean()) if len(amplitude) else 0.0,
        float(amplitude.max()) if len(amplitude) else 0.0,
        float((stop - first)[inside].mean()) if inside.any() else 0.0,
        float(np.mean(gaps)) if gaps else count / RATE_HZ,
        float(np.max(gaps)) if gaps else count / RATE_HZ,
        _autocorrelation(velocity.ravel(), 1) if velocity.size > 2 else 0.0,
        *_band_shares(np.stack([dx, dy]), GAZE_BANDS),
    ]


def _pupil(pupil: np.ndarray, closed: np.ndarray) -> list[float]:
    """pupil_mean .. the pupil bands: the (T,) pupil's level, speed, acceleration, pulses, autocorrelation
    and spectrum, speeds and pulses away from the ``closed`` frames (module docstring)."""
    rate_lag, accel_lag = int(PUPIL_RATE_S * RATE_HZ), int(PUPIL_ACCEL_S * RATE_HZ)
    away = ~_near(closed, 1)
    speed = _lagged(pupil, rate_lag, away) / PUPIL_RATE_S
    slope = (pupil[accel_lag:] - pupil[:-accel_lag]) / PUPIL_ACCEL_S
    slope_clear = _span_clear(away, accel_lag)
    pupil_accel = np.abs(slope[accel_lag:] - slope[:-accel_lag])[slope_clear[accel_lag:] & slope_clear[:-accel_lag]]
    pupil_accel /= PUPIL_ACCEL_S
    return [
        pupil.mean(),
        pupil.std(),
        float(pupil.max() - pupil.min()),
        *_quantiles(speed, PUPIL_SPEED_QUANTILES),
        *_quantiles(pupil_accel, (90,)),
        float(pulses(pupil, ~_near(closed, int(PULSE_S * RATE_HZ)))),
        *(_autocorrelation(pupil, int(lag * RATE_HZ)) for lag in PUPIL_LAGS_S),
        *_band_shares(pupil, PUPIL_BANDS),
    ]


def _blinks(x: np.ndarray, y: np.ndarray, closed: np.ndarray) -> list[float]:
    """blinks .. blink_gaze_shift: the runs of ``closed`` frames, their lengths (runs cut by the window's
    edges left out), the shortest interval between onsets and the gaze's shift across each blink."""
    count = len(closed)
    starts, ends = runs(closed)
    whole = (starts > 0) & (ends < count)
    durations = (ends - starts)[whole] / RATE_HZ
    onsets = starts[starts > 0]
    intervals = np.diff(onsets) / RATE_HZ
    shifts = [np.hypot(x[e] - x[s - 1], y[e] - y[s - 1]) for s, e in zip(starts, ends) if s > 0 and e < count]
    return [
        float(len(starts)),
        float(closed.mean()),
        float(durations.mean()) if len(durations) else 0.0,
        float(durations.max()) if len(durations) else 0.0,
        float(intervals.min()) if len(intervals) else count / RATE_HZ,
        float(np.mean(shifts)) if shifts else 0.0,
    ]


def _span_clear(away: np.ndarray, lag: int) -> np.ndarray:
    """(T - lag,) True where frames k .. k + lag are all away from blinks."""
    before = np.concatenate([[0], np.cumsum(~away)])
    return before[lag + 1 :] == before[: len(away) - lag]


def _lagged(values: np.ndarray, lag: int, away: np.ndarray) -> np.ndarray:
    """|values[k + lag] - values[k]| over the spans clear of blinks."""
    return np.abs(values[lag:] - values[:-lag])[_span_clear(away, lag)]


def _near(flags: np.ndarray, margin: int) -> np.ndarray:
    """(T,) True on flagged frames and the ``margin`` frames either side of them."""
    return np.convolve(flags.astype(float), np.ones(2 * margin + 1), "same") > 0
