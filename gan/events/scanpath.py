"""Scanpaths: the recordings as sequences of fixations, and the in-event motion the renderer needs.

Everything is measured on the animation view (gan.data.animation_view) of the cleaned recordings (gan.data.windows),
cut into segments at every tracker loss (the span rule ``SPAN_RULE_S``, gan.data.windows.WELL_TRACKED: a loss
ends a segment and is never bridged, since a bridged loss is a straight line the eye never drew and
losses cluster where the eyes move fast or far; only the data's 50-500 ms blinks are bridged), each
segment at least ``MIN_SEGMENT_S``:

- Detector (the one gan.data.saccades uses, at 60 Hz): a step faster than ``SACCADE_DEG_S`` (angle
  between consecutive gaze rays) belongs to a saccade; a saccade runs from the frame before its
  first fast step to its landing frame; a fixation from a landing frame to the next saccade's
  first frame. Blinks are the data's own ``Blink`` runs (gan.data.windows keeps 50-500 ms ones).
- Fixation events, in order: duration (s, landing frame to next saccade start) and landing
  point (x, y device space, the view's gaze at the landing frame). ``sequences`` cuts them into
  training sequences. The pupil is not an event property: its slow level (``slow_pupil``, the
  view's pupil through a centred ``PUPIL_LEVEL_S`` mean) drifts over seconds regardless of
  where the eyes land (gan.events.training_data fits it per personality).
- In-fixation motion (``fit_motion``): the gaze's frame-to-frame velocity (deg/frame, yaw and
  pitch) inside fixations away from blinks, as an AR(1) process per axis with the residuals'
  empirical quantiles (heavy tails: micro-saccades), and how much its scale varies between
  5 s stretches (``activity_spread``: the log of a chunk's median in-fixation step, standard
  deviation over the segments' 5 s chunks: the recordings alternate calm and busy stretches);
  how far a fixation drifts towards the next landing point before the saccade leaves
  (``fit_toward_next``: real eyes cover about a fifth of the way between landing points by
  drift, so a saccade is shorter than the jump between them);
  the pupil's fluctuation around its slow level (hippus) as its amplitude spectrum and robust
  spread (``hippus_fit``: gan.events.render draws Gaussian noise with that spectrum, so its smoothness
  and strength are the recordings'), up to ``PUPIL_SIGNAL_HZ`` only: above it the recordings'
  pupil is the tracker's measurement noise (raw well-tracked windows, mean periodogram: 1.2 at
  4-6 Hz, 0.47 at 8-12 Hz, then flat at 0.2-0.3 from 12 to 30 Hz, against 146 at 0.2-0.5 Hz), which
  a rendered pupil copying it showed as a shimmer (frame-to-frame steps at the renderer's 0.1 mm
  bound on 1 % of frames); how often a blink carries a gaze shift over
  ``COUPLED_SHIFT_DEG`` beyond chance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gazeexport.core.gaze import device_to_angles
from gazeexport.core.runs import runs

from ..data import stats
from ..data.animation_view import MEDIAN_FRAMES, PUPIL_MEAN_FRAMES, animation_view, running_mean, running_median
from ..data.saccades import RATE_HZ, SACCADE_DEG_S, gaze_directions, row_runs, step_speed
from ..data.windows import WELL_TRACKED
from . import noise

SPAN_RULE_S = WELL_TRACKED
MIN_SEGMENT_S = 5.0
PUPIL_LEVEL_S = 1.0
ACTIVITY_CHUNK = 300  # frames of one stretch whose drift scale is measured
COUPLED_SHIFT_DEG = 5.0
QUANTILES = 201
PUPIL_SIGNAL_HZ = (4.0, 8.0)  # the hippus spectrum fades out (raised cosine) between these frequencies
SPECTRUM_FRAMES = 128  # frames per chunk of the hippus spectrum (2.1 s, 0.47 Hz resolution)
BLINK_MARGIN = 15  # frames around a blink whose pupil the hippus fit leaves out
HIPPUS_PROBE = 200_000  # samples of the scale mixture the hippus fit calibrates on
CALIBRATION_ROUNDS = 4
PULSE_SD_STEP = 0.05
CALIBRATION_FRAMES = 36_000  # 10 min of simulated hippus per round
TOWARD_TIME_CONSTANTS_S = np.round(np.arange(0.1, 4.0001, 0.05), 2)  # fit_toward_next's grid
MIN_JUMP_DEG = 0.5  # fit_toward_next leaves out jumps shorter than this (no direction to drift in)


@dataclass(frozen=True)
class Segment:
    """One continuous stretch of a recording in the animation view, and its fixations."""

    participant: int
    bins: tuple[int, ...]  # O, C, E, A, N bins 0..2
    frames: np.ndarray  # (T, 4) x, y, pupil_mm, blink (animation view)
    landing: np.ndarray  # (n,) frame index where each fixation starts
    leaving: np.ndarray  # (n,) frame index of the next saccade's first frame

    def events(self) -> np.ndarray:
        """(n, 3) fixation events: duration (s), landing x, landing y (device space)."""
        x, y = self.frames[self.landing, 0], self.frames[self.landing, 1]
        return np.stack([(self.leaving - self.landing) / RATE_HZ, x, y], axis=1)

    def slow_pupil(self) -> np.ndarray:
        """(T,) the pupil's slow level (mm): the view's pupil through a centred ``PUPIL_LEVEL_S`` mean."""
        return running_mean(self.frames[:, 2], int(PUPIL_LEVEL_S * RATE_HZ) | 1)


def fixation_spans(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Landing and leaving frames of every fixation between two saccades of (T, 4) view frames."""
    fast = row_runs(step_speed(gaze_directions(frames[None])) > SACCADE_DEG_S)
    return fast.end[:-1], fast.first[1:]


def segments(recordings, max_bridged_s: float = SPAN_RULE_S) -> list[Segment]:
    """The recordings (gan.data.windows.Recording) cut at every loss longer than ``max_bridged_s``, in the animation
    view, with their fixations."""
    result = []
    for recording in recordings:
        starts, stops = runs(~recording.excluded_by(max_bridged_s))
        for first, stop in zip(starts, stops):
            if stop - first < MIN_SEGMENT_S * RATE_HZ:
                continue
            frames = animation_view(recording.features[first:stop])
            landing, leaving = fixation_spans(frames)
            result.append(Segment(recording.participant, tuple(recording.bins), frames, landing, leaving))
    return result


def sequences(parts: list[Segment], length: int, stride: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, length, 3) runs of consecutive fixation events, (N, 5) bins and (N,) participants."""
    found, bins, owners = [], [], []
    for segment in parts:
        events = segment.events()
        for start in range(0, len(events) - length + 1, stride):
            found.append(events[start : start + length])
            bins.append(segment.bins)
            owners.append(segment.participant)
    return np.stack(found), np.array(bins, np.int64), np.array(owners)


def near_blink(blink: np.ndarray, margin: int) -> np.ndarray:
    """(T,) True on blink frames and on the ``margin`` frames either side of them."""
    return np.convolve(blink, np.ones(2 * margin + 1), "same") > 0


def _quantiles(values: np.ndarray) -> list[float]:
    return np.quantile(values, np.linspace(0.0, 1.0, QUANTILES)).round(6).tolist()


def _fit_ar1(series: list[np.ndarray]) -> tuple[float, np.ndarray]:
    """Least-squares AR(1) coefficient over separate series, and the residuals."""
    previous = np.concatenate([s[:-1] for s in series])
    current = np.concatenate([s[1:] for s in series])
    phi = float(np.clip(np.dot(previous, current) / max(np.dot(previous, previous), 1e-12), -0.99, 0.99))
    return phi, current - phi * previous


def fit_toward_next(jumps_deg: np.ndarray, durations_s: np.ndarray, along_deg: np.ndarray) -> dict:
    """Least-squares fit of along = gain * jump * (1 - exp(-duration / time_constant)): how far (deg) each
    fixation drifted towards the next landing point (its drift projected on the jump between the two
    landing points) against that jump (deg) and the fixation's duration (s). The time constant is the
    grid value of ``TOWARD_TIME_CONSTANTS_S`` with the least squared error, the gain its least-squares
    value for it, held to [0, 1]; no fixations give gain 0."""
    if not len(jumps_deg):
        return {"gain": 0.0, "time_constant_s": float(TOWARD_TIME_CONSTANTS_S[0])}
    best = (np.inf, 0.0, float(TOWARD_TIME_CONSTANTS_S[0]))
    for tau in TOWARD_TIME_CONSTANTS_S:
        x = jumps_deg * (1.0 - np.exp(-durations_s / tau))
        gain = float(np.clip(x @ along_deg / max(x @ x, 1e-12), 0.0, 1.0))
        error = float(np.mean((along_deg - gain * x) ** 2))
        if error < best[0]:
            best = (error, gain, float(tau))
    return {"gain": round(best[1], 6), "time_constant_s": best[2]}


def toward_next_share(gain: float, time_constant_s: float, durations_s: np.ndarray) -> np.ndarray:
    """The share of the jump to the next landing point that fixations of ``durations_s`` cover by drift."""
    return gain * (1.0 - np.exp(-np.asarray(durations_s) / time_constant_s))


def hippus_fit(residuals: list[np.ndarray], near_blinks: list[np.ndarray], pulses_per_min: float = np.inf) -> dict:
    """The pupil's fluctuation around its slow level, from the chunks of ``SPECTRUM_FRAMES`` with no
    frame within ``BLINK_MARGIN`` of a blink (lids disturb the measured diameter): the amplitude
    spectrum (square root of the mean Hann-windowed periodogram, peak 1), and a Gaussian scale
    mixture for its heavy tails (calm stretches and rare fast light responses: the plain standard
    deviation is several times the robust one, 1.4826 x the median absolute deviation): Gaussian noise
    of ``std_mm`` times exp(a), a a slow process of spread ``log_scale_sd``, both chosen so the
    mixture has the recordings' plain and robust spreads. (One Gaussian with the plain spread moved
    the pupil 2.3 times more from frame to frame than the recordings do; with the robust one, its
    large steps were missing.) Spectrum and spread are then calibrated through the view
    (``_through_the_view``), and the scale mixture's spread is lowered until the rendered hippus pulses
    (gan.data.stats.pulses: a swell or dip of 0.5 mm and back within half a second) no more often
    than ``pulses_per_min``, the recordings' rate: the plain spread's tails come mostly from the
    recordings' slow light responses, which a symmetric scale mixture turns into pulses."""
    chunks = [
        r[k : k + SPECTRUM_FRAMES]
        for r, near in zip(residuals, near_blinks)
        for k in range(0, len(r) - SPECTRUM_FRAMES + 1, SPECTRUM_FRAMES)
        if not near[k : k + SPECTRUM_FRAMES].any()
    ]
    if not chunks:
        return {"amplitude": np.ones(SPECTRUM_FRAMES // 2 + 1).tolist(), "std_mm": 0.0, "log_scale_sd": 0.0}
    power = _periodogram(np.array(chunks)) * pupil_signal_share(np.fft.rfftfreq(SPECTRUM_FRAMES, 1 / RATE_HZ))
    values = np.concatenate(chunks)
    robust = _robust_spread(values)
    ratio = float(values.std()) / max(robust, 1e-12)
    probe = np.random.default_rng(0).standard_normal((2, HIPPUS_PROBE))
    grid = np.linspace(0.0, 2.0, 101)  # candidate log_scale_sd: the mixture's plain / robust spread grows with it
    mixtures = [probe[0] * np.exp(sd * probe[1]) for sd in grid]
    sd = float(grid[np.argmin([abs(m.std() / _robust_spread(m) - ratio) for m in mixtures])])
    start = np.sqrt(power / max(power.max(), 1e-300))
    for candidate in np.arange(sd, -PULSE_SD_STEP / 2, -PULSE_SD_STEP):
        candidate = max(float(candidate), 0.0)
        base = robust / _robust_spread(probe[0] * np.exp(candidate * probe[1]))
        amplitude, base, pulse_rate = _through_the_view(start, base, candidate, power, robust)
        if pulse_rate <= pulses_per_min:
            break
    return {"amplitude": amplitude.round(8).tolist(), "std_mm": round(base, 6), "log_scale_sd": round(candidate, 4)}


def pupil_signal_share(frequencies_hz: np.ndarray) -> np.ndarray:
    """The share of the recordings' pupil power the hippus keeps at each frequency (Hz): 1 up to
    ``PUPIL_SIGNAL_HZ[0]``, 0 from ``PUPIL_SIGNAL_HZ[1]``, a raised cosine between."""
    low, high = PUPIL_SIGNAL_HZ
    position = np.clip((np.asarray(frequencies_hz, np.float64) - low) / (high - low), 0.0, 1.0)
    return 0.5 * (1 + np.cos(np.pi * position))


def _periodogram(chunks: np.ndarray) -> np.ndarray:
    """Mean Hann-windowed power spectrum of (n, SPECTRUM_FRAMES) chunks, each mean-removed."""
    window = np.hanning(chunks.shape[1])
    return np.mean(np.abs(np.fft.rfft((chunks - chunks.mean(axis=1, keepdims=True)) * window, axis=1)) ** 2, axis=0)


def _through_the_view(amplitude, std: float, log_scale_sd: float, power: np.ndarray, robust: float):
    """Amplitude spectrum and spread for the renderer such that its hippus, seen through the animation view
    and measured as the fit measures the recordings (around a ``PUPIL_LEVEL_S`` mean, in chunks), has the
    recordings' spectrum ``power`` and robust spread ``robust``: the recordings were fitted in the view, so
    rendering the fit as it stands would pass it through the view's smoothing twice (measured: the rendered
    pupil had a third of the recordings' power above 3 Hz). Fixed-point rounds on a 10 min simulation;
    returns the amplitude, the spread and the simulated pulses per minute."""
    rng = np.random.default_rng(0)
    target = power / max(power.sum(), 1e-300)
    start = amplitude.copy()
    level = int(PUPIL_LEVEL_S * RATE_HZ) | 1
    for _ in range(CALIBRATION_ROUNDS):
        made = noise.hippus(amplitude, std, log_scale_sd, CALIBRATION_FRAMES, rng)
        viewed = running_mean(running_median(made, MEDIAN_FRAMES), PUPIL_MEAN_FRAMES)
        residual = viewed - running_mean(viewed, level)
        chunks = residual[: len(residual) // SPECTRUM_FRAMES * SPECTRUM_FRAMES].reshape(-1, SPECTRUM_FRAMES)
        simulated = _periodogram(chunks)
        if not (simulated.sum() > 0 and _robust_spread(chunks.ravel()) > 0):
            break  # nothing left to shape (a pupil that never moves)
        gain = np.sqrt(target / np.maximum(simulated / simulated.sum(), 1e-300))
        amplitude = np.clip(amplitude * gain, start * 0.1, start * 10.0)
        amplitude /= max(amplitude.max(), 1e-300)
        std *= robust / max(_robust_spread(chunks.ravel()), 1e-12)
    minutes = CALIBRATION_FRAMES / RATE_HZ / 60
    return amplitude, std, stats.pulses(viewed) / minutes


def _robust_spread(values: np.ndarray) -> float:
    """1.4826 x the median absolute deviation: the standard deviation of a Gaussian, untouched by its tails."""
    return 1.4826 * float(np.median(np.abs(values - np.median(values))))


def _toward_next_samples(parts: list[Segment]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """fit_toward_next's samples: per fixation clear of blinks up to the next landing, with a jump of at least
    ``MIN_JUMP_DEG``, the jump (deg), the duration (s) and the drift along the jump (deg, up to the last
    frame before the saccade)."""
    jumps, durations, along = [], [], []
    for segment in parts:
        yaw, pitch = device_to_angles(segment.frames[:, 0], segment.frames[:, 1])
        gaze = np.stack([yaw, pitch], axis=1)
        near = near_blink(segment.frames[:, 3] > 0.5, 1)
        for first, stop, landing in zip(segment.landing[:-1], segment.leaving[:-1], segment.landing[1:]):
            jump = gaze[landing] - gaze[first]
            length = float(np.hypot(*jump))
            if stop - first >= 3 and length >= MIN_JUMP_DEG and not near[first : landing + 1].any():
                jumps.append(length)
                durations.append((stop - first) / RATE_HZ)
                along.append(float((gaze[stop - 1] - gaze[first]) @ jump) / length)
    return np.array(jumps), np.array(durations), np.array(along)


def activity_spread(parts: list[Segment]) -> float:
    """How much the gaze's in-fixation motion varies between stretches of the segments: the standard deviation
    over their ``ACTIVITY_CHUNK``-frame chunks (those with a quarter of their frames in fixations clear of
    blinks) of the log of the chunk's median in-fixation step (deg); 0 with under two."""
    typical = []
    for segment in parts:
        frames = segment.frames
        yaw, pitch = device_to_angles(frames[:, 0], frames[:, 1])
        near = near_blink(frames[:, 3] > 0.5, 1)
        speed = np.zeros(len(frames))
        counted = np.zeros(len(frames), bool)
        for first, stop in zip(segment.landing, segment.leaving):
            if stop - first >= 3 and not near[first : stop + 1].any():
                speed[first:stop] = np.hypot(np.diff(yaw[first : stop + 1]), np.diff(pitch[first : stop + 1]))
                counted[first:stop] = True
        for start in range(0, len(frames) - ACTIVITY_CHUNK + 1, ACTIVITY_CHUNK):
            chunk = slice(start, start + ACTIVITY_CHUNK)
            if counted[chunk].sum() > ACTIVITY_CHUNK // 4:
                typical.append(np.median(speed[chunk][counted[chunk]]))
    logs = np.log(np.array(typical)[np.array(typical) > 0]) if typical else np.zeros(0)
    return float(np.std(logs)) if len(logs) > 1 else 0.0


def fit_motion(parts: list[Segment]) -> dict:
    """The renderer's in-event motion fitted to the segments (module docstring); JSON-ready."""
    toward = fit_toward_next(*_toward_next_samples(parts))
    drift = {"yaw": [], "pitch": []}
    residuals, near_blinks, shifts, chance = [], [], [], []
    pulses, pulse_frames = 0, 0
    for segment in parts:
        frames = segment.frames
        yaw, pitch = device_to_angles(frames[:, 0], frames[:, 1])
        gaze = np.stack([yaw, pitch], axis=1)
        blink = frames[:, 3] > 0.5
        near = near_blink(blink, 1)
        following = np.append(segment.landing[1:], -1)
        for first, stop, landing in zip(segment.landing, segment.leaving, following):
            if stop - first >= 3 and not near[first : stop + 1].any():
                steps = np.diff(gaze[first : stop + 1], axis=0)
                if landing >= 0:  # the steady pace towards the next landing point is the renderer's, not drift
                    share = toward_next_share(toward["gain"], toward["time_constant_s"], (stop - first) / RATE_HZ)
                    steps = steps - (gaze[landing] - gaze[first]) * share / (stop - first)
                drift["yaw"].append(steps[:, 0])
                drift["pitch"].append(steps[:, 1])
        residuals.append(frames[:, 2] - segment.slow_pupil())
        away = ~near_blink(blink, int(stats.PULSE_S * RATE_HZ))
        pulses += stats.pulses(frames[:, 2], away)
        pulse_frames += int(away.sum())
        near_blinks.append(near_blink(blink, BLINK_MARGIN))
        starts, stops = runs(blink)
        inside = (starts > 0) & (stops < len(frames))
        before, after = starts[inside] - 1, stops[inside]
        shifts += np.hypot(yaw[after] - yaw[before], pitch[after] - pitch[before]).tolist()
        span = int(np.median(after - before)) if inside.any() else 9
        probe = np.arange(0, len(frames) - span, 7)
        probe = probe[~blink[probe] & ~blink[probe + span]]
        chance += np.hypot(yaw[probe + span] - yaw[probe], pitch[probe + span] - pitch[probe]).tolist()
    motion = {}
    for axis, series in drift.items():
        phi, residual = _fit_ar1(series)
        motion[f"drift_{axis}"] = {"phi": round(phi, 6), "residual_quantiles": _quantiles(residual)}
    motion["drift_activity_log_sd"] = round(activity_spread(parts), 6)
    motion["toward_next"] = toward
    pulse_rate = pulses / max(pulse_frames / RATE_HZ / 60, 1e-9)
    motion["hippus"] = hippus_fit(residuals, near_blinks, pulse_rate)
    coupled = float(np.mean(np.array(shifts) > COUPLED_SHIFT_DEG)) if shifts else 0.0
    by_chance = float(np.mean(np.array(chance) > COUPLED_SHIFT_DEG)) if chance else 0.0
    motion["blink_coupling"] = {
        "shift_fraction": round(coupled, 4),
        "chance_fraction": round(by_chance, 4),
        "probability": round(max(0.0, (coupled - by_chance) / max(1.0 - by_chance, 1e-6)), 4),
    }
    return motion
