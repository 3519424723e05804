"""A procedural eye-movement generator with no personality: what a user could do without the GAN.

In the spirit of Lee, Badler & Badler, "Eyes Alive" (SIGGRAPH 2002): gaze rests in fixations
and jumps by saccades whose amplitude, direction and duration follow measured distributions.
Everything is fitted to the pooled real windows (all participants, every bin alike):

- saccades: (dx, dy, frames) triples of the saccades gan.data.saccades finds in the real windows
  (device space), drawn with replacement, so amplitude, direction and the main-sequence
  duration keep their joint distribution; the gaze moves linearly over the saccade's frames.
  A landing outside [0, 1] takes the opposite direction, and is clipped if still outside;
- fixations: durations drawn from the detected ones (frames); from the landing point the gaze
  drifts by frame-to-frame steps drawn from those inside the real fixations (a random walk,
  as head-mounted gaze drifts while the head moves); a window starts at a detected fixation's
  mean position and is simulated from ``BURN_IN`` frames before its first frame;
- pupil (mm): a level per window drawn from the real windows' means, plus an AR(1) deviation
  with the real windows' lag-1 autocorrelation and deviation spread;
- blinks: gan.common.blinks' renewal process with one pooled rate (every window put in one bin).

Output: (W, T, 4) raw windows (x, y, pupil mm, blink 0/1), the units of gan.data.windows' windows.
"""

from __future__ import annotations

from dataclasses import dataclass

import msgspec
import numpy as np

from ..common import blinks
from ..data.labels import Conditioning
from ..data.saccades import detect

BURN_IN = 120


@dataclass
class Baseline:
    saccades: np.ndarray  # (n, 3) dx, dy (device units), frames
    fixation_frames: np.ndarray  # (m,) fixation durations, frames
    fixation_centres: np.ndarray  # (m, 2) mean x, y of each fixation
    fixation_steps: np.ndarray  # (k, 2) frame-to-frame gaze steps inside the real fixations (device units)
    pupil_levels: np.ndarray  # (W,) real windows' mean pupil, mm
    pupil_phi: float  # lag-1 autocorrelation of the pupil's deviation from its window mean
    pupil_spread: float  # standard deviation of that deviation, mm
    blink_model: blinks.BlinkFit  # one bin
    length: int

    def summary(self) -> dict:
        """The fitted parameters in a few numbers (for metrics.json)."""
        amplitude = np.hypot(self.saccades[:, 0], self.saccades[:, 1])
        return {
            "saccades": len(self.saccades),
            "median_saccade_device": round(float(np.median(amplitude)), 4),
            "fixations": len(self.fixation_frames),
            "median_fixation_s": round(float(np.median(self.fixation_frames)) / 60, 4),
            "median_fixation_step_device": round(float(np.median(np.hypot(*self.fixation_steps.T))), 5),
            "pupil_phi": round(self.pupil_phi, 5),
            "pupil_spread_mm": round(self.pupil_spread, 4),
            "blinks_per_min": round(blinks.rate(self.blink_model, 0), 3),
        }


def fit(recordings, windows: np.ndarray) -> Baseline:
    """Fit to raw (W, T, 4) windows (and the recordings they came from, for blink intervals)."""
    events = detect(windows)
    s = events.saccades
    moves = np.stack(
        [
            windows[s.window, s.end, 0] - windows[s.window, s.first, 0],
            windows[s.window, s.end, 1] - windows[s.window, s.first, 1],
            s.end - s.first,
        ],
        axis=1,
    )
    f = events.fixations
    centres, steps = [], []
    for window, first, end in zip(f.window, f.first, f.end):
        gaze = windows[window, first : end + 1, :2].astype(np.float64)
        centres.append(gaze.mean(axis=0))
        steps.append(np.diff(gaze, axis=0))
    pupil = windows[..., 2].astype(np.float64)
    levels = pupil.mean(axis=1)
    residual = pupil - levels[:, None]
    spread = float(np.sum(residual[:, :-1] ** 2))
    phi = (
        float(np.sum(residual[:, 1:] * residual[:, :-1])) / spread if spread > 0 else 0.0
    )  # a constant pupil: no deviation at all
    pooled = np.zeros((len(windows), 5), np.int64)  # every window in one bin of one trait: one pooled rate
    blink_model = msgspec.convert(blinks.fit(recordings, windows, pooled, Conditioning("O")), blinks.BlinkFit)
    return Baseline(
        moves,
        (f.end - f.first).astype(np.int64),
        np.array(centres),
        np.concatenate(steps),
        levels,
        float(np.clip(phi, 0.0, 0.9999)),
        float(residual.std()),
        blink_model,
        windows.shape[1],
    )


def sample(model: Baseline, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, T, 4) raw windows from the fitted generator."""
    frames = model.length + BURN_IN
    room = frames + int(model.fixation_frames.max()) + int(model.saccades[:, 2].max())
    out = np.empty((count, model.length, 4))
    for index in range(count):
        gaze = np.empty((room, 2))
        position = model.fixation_centres[rng.integers(len(model.fixation_centres))]
        t = 0
        while t < frames:
            rest = int(model.fixation_frames[rng.integers(len(model.fixation_frames))])
            drift = np.cumsum(model.fixation_steps[rng.integers(len(model.fixation_steps), size=rest)], axis=0)
            gaze[t : t + rest] = np.clip(position + drift, 0, 1)
            t += rest
            position = gaze[t - 1] if rest else position
            dx, dy, steps = model.saccades[rng.integers(len(model.saccades))]
            target = position + (dx, dy)
            if np.any((target < 0) | (target > 1)):
                target = np.clip(position - (dx, dy), 0, 1)
            steps = int(steps)
            gaze[t : t + steps] = position + np.arange(1, steps + 1)[:, None] / steps * (target - position)
            t += steps
            position = target
        out[index, :, :2] = gaze[BURN_IN:frames]
        out[index, :, 3] = blinks.sample(model.blink_model, 0, model.length, rng)
    out[..., 2] = model.pupil_levels[rng.integers(len(model.pupil_levels), size=count)][:, None] + _simulate_ar1(
        model, count, rng
    )
    return out.astype(np.float32)


def _simulate_ar1(model: Baseline, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, T) stationary AR(1) series with the fitted autocorrelation and spread (mm)."""
    noise = rng.standard_normal((count, model.length)) * (model.pupil_spread * np.sqrt(1 - model.pupil_phi**2))
    series = np.empty((count, model.length))
    series[:, 0] = rng.standard_normal(count) * model.pupil_spread
    for k in range(1, model.length):
        series[:, k] = model.pupil_phi * series[:, k - 1] + noise[:, k]
    return series
