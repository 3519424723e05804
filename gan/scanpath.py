"""Scanpaths: the recordings as sequences of fixations, and the in-event motion the renderer needs.

Everything is measured on the animation view (gan.view) of the cleaned recordings (gan.data),
cut into segments at losses too long to bridge (each segment at least ``MIN_SEGMENT_S``):

- Detector (the one gan.events uses, at 60 Hz): a step faster than ``SACCADE_DEG_S`` (angle
  between consecutive gaze rays) belongs to a saccade; a saccade runs from the frame before its
  first fast step to its landing frame; a fixation from a landing frame to the next saccade's
  first frame. Blinks are the data's own ``Blink`` runs (gan.data keeps 50-500 ms ones).
- Fixation events, in order: duration (s, landing frame to next saccade start), landing point
  (x, y device space, the view's gaze at the landing frame) and pupil level (mm, the view's
  mean pupil over the fixation). ``sequences`` cuts them into training sequences.
- In-fixation motion (``fit_motion``): the gaze's frame-to-frame velocity (deg/frame, yaw and
  pitch) inside fixations away from blinks, as an AR(1) process per axis with the residuals'
  empirical quantiles (heavy tails: micro-saccades); the pupil's fluctuation around its slow
  level (the fixations' levels through a first-order lag of ``PUPIL_LAG_S``) as an AR(2)
  process, rendered through the view's 150 ms mean (the fitted residuals are that smooth) with
  the gain that gives it the residuals' spread; how often a blink carries a gaze shift over ``COUPLED_SHIFT_DEG`` beyond chance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gazeexport.gaze import device_to_angles
from gazeexport.runs import runs

from .events import SACCADE_DEG_S, gaze_directions, row_runs, step_speed
from .view import animation_view, running_mean

RATE_HZ = 60.0
MIN_SEGMENT_S = 10.0
PUPIL_LAG_S = 1.0
COUPLED_SHIFT_DEG = 5.0
QUANTILES = 201
HIPPUS_PROBE = 100_000  # frames simulated to find the hippus gain after the view's pupil mean


@dataclass(frozen=True)
class Segment:
    """One continuous stretch of a recording in the animation view, and its fixations."""

    participant: int
    bins: tuple[int, ...]  # O, C, E, A, N bins 0..2
    frames: np.ndarray  # (T, 4) x, y, pupil_mm, blink (animation view)
    landing: np.ndarray  # (n,) frame index where each fixation starts
    leaving: np.ndarray  # (n,) frame index of the next saccade's first frame

    def events(self) -> np.ndarray:
        """(n, 4) fixation events: duration (s), landing x, landing y, mean pupil (mm)."""
        pupil = np.cumsum(np.concatenate([[0.0], self.frames[:, 2]]))
        mean_pupil = (pupil[self.leaving + 1] - pupil[self.landing]) / (self.leaving + 1 - self.landing)
        x, y = self.frames[self.landing, 0], self.frames[self.landing, 1]
        return np.stack([(self.leaving - self.landing) / RATE_HZ, x, y, mean_pupil], axis=1)


def fixation_spans(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Landing and leaving frames of every fixation between two saccades of (T, 4) view frames."""
    fast = row_runs(step_speed(gaze_directions(frames[None])) > SACCADE_DEG_S)
    return fast.end[:-1], fast.first[1:]


def segments(recordings) -> list[Segment]:
    """The recordings (gan.data.Recording) cut at long losses, in the animation view, with their fixations."""
    result = []
    for recording in recordings:
        starts, stops = runs(~recording.excluded)
        for first, stop in zip(starts, stops):
            if stop - first < MIN_SEGMENT_S * RATE_HZ:
                continue
            frames = animation_view(recording.features[first:stop])
            landing, leaving = fixation_spans(frames)
            result.append(Segment(recording.participant, tuple(recording.bins), frames, landing, leaving))
    return result


def sequences(parts: list[Segment], length: int, stride: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(N, length, 4) runs of consecutive fixation events, (N, 5) bins and (N,) participants."""
    found, bins, owners = [], [], []
    for segment in parts:
        events = segment.events()
        for start in range(0, len(events) - length + 1, stride):
            found.append(events[start : start + length])
            bins.append(segment.bins)
            owners.append(segment.participant)
    return np.stack(found), np.array(bins, np.int64), np.array(owners)


def _quantiles(values: np.ndarray) -> list[float]:
    return np.quantile(values, np.linspace(0.0, 1.0, QUANTILES)).round(6).tolist()


def _ar1(series: list[np.ndarray]) -> tuple[float, np.ndarray]:
    """Least-squares AR(1) coefficient over separate series, and the residuals."""
    previous = np.concatenate([s[:-1] for s in series])
    current = np.concatenate([s[1:] for s in series])
    phi = float(np.clip(np.dot(previous, current) / max(np.dot(previous, previous), 1e-12), -0.99, 0.99))
    return phi, current - phi * previous


def pupil_level(levels: np.ndarray, landing: np.ndarray, frames: int) -> np.ndarray:
    """(frames,) slow pupil level: each fixation's level from its landing frame, through a first-order lag."""
    held = np.full(frames, levels[0])
    index = np.searchsorted(landing, np.arange(frames), side="right") - 1
    held[index >= 0] = levels[index[index >= 0]]
    alpha = 1.0 - np.exp(-1.0 / (PUPIL_LAG_S * RATE_HZ))
    out, value = np.empty(frames), float(held[0])
    for k, target in enumerate(held.tolist()):
        value += alpha * (target - value)
        out[k] = value
    return out


def ar2(a1: float, a2: float, innovations: np.ndarray) -> np.ndarray:
    """The AR(2) series x_k = a1 x_{k-1} + a2 x_{k-2} + e_k, from rest."""
    out, last, before = np.empty(len(innovations)), 0.0, 0.0
    for k, e in enumerate(innovations.tolist()):
        last, before = a1 * last + a2 * before + e, last
        out[k] = last
    return out


def fit_motion(parts: list[Segment]) -> dict:
    """The renderer's in-event motion fitted to the segments (module docstring); JSON-ready."""
    drift = {"yaw": [], "pitch": []}
    residuals, shifts, chance = [], [], []
    for segment in parts:
        frames = segment.frames
        yaw, pitch = device_to_angles(frames[:, 0], frames[:, 1])
        blink = frames[:, 3] > 0.5
        near = blink | np.roll(blink, 1) | np.roll(blink, -1)
        for first, stop in zip(segment.landing, segment.leaving):
            if stop - first >= 3 and not near[first : stop + 1].any():
                drift["yaw"].append(np.diff(yaw[first : stop + 1]))
                drift["pitch"].append(np.diff(pitch[first : stop + 1]))
        levels = segment.events()[:, 3]
        if len(levels):
            residuals.append(frames[:, 2] - pupil_level(levels, segment.landing, len(frames)))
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
        phi, residual = _ar1(series)
        motion[f"drift_{axis}"] = {"phi": round(phi, 6), "residual_quantiles": _quantiles(residual)}
    design = np.concatenate([np.stack([r[1:-1], r[:-2]], axis=1) for r in residuals])
    target = np.concatenate([r[2:] for r in residuals])
    coefficients = np.linalg.lstsq(design, target, rcond=None)[0]
    spread = float(np.std(target - design @ coefficients))
    coupled = float(np.mean(np.array(shifts) > COUPLED_SHIFT_DEG)) if shifts else 0.0
    by_chance = float(np.mean(np.array(chance) > COUPLED_SHIFT_DEG)) if chance else 0.0
    a1, a2 = float(coefficients[0]), float(coefficients[1])
    simulated = running_mean(ar2(a1, a2, np.random.default_rng(0).standard_normal(HIPPUS_PROBE) * spread))
    gain = float(np.concatenate(residuals).std() / max(simulated.std(), 1e-12))
    motion["pupil_ar2"] = {"a1": round(a1, 6), "a2": round(a2, 6), "sigma_mm": round(spread, 6), "view_gain": round(gain, 6)}
    motion["blink_coupling"] = {"shift_fraction": round(coupled, 4), "chance_fraction": round(by_chance, 4),
                                "probability": round(max(0.0, (coupled - by_chance) / max(1.0 - by_chance, 1e-6)), 4)}
    return motion
