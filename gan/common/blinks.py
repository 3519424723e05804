"""The blink path: a personality-conditioned renewal process fitted to the data.

Why not the generator's blink channel: under our CPU training budget the adversarial blink
channel either blinked alike for every bin or collapsed to never closing (measured: no
closed frame in 500 windows after 10 epochs), the paper's own failure. Blinks are instead
drawn from a model whose per-bin rates follow the data by construction:

- rate (blinks/min): a trait model's bin uses the training windows' rate for that bin; the
  joint model uses a Poisson log-linear model, log rate = b + sum over traits of w[trait, bin],
  fitted to the training windows (ridge 1e-2), so all 243 codes get a rate, held to the range of
  the rates of the codes the windows hold (``rate_range_per_min``): a code the data never saw
  composes its rate from the bins it has but never blinks faster or slower than a trained code;
- onset-to-onset intervals: the blink's duration plus 100 ms plus a gamma-distributed wait,
  its shape fitted to the recordings' inter-blink intervals (1 / CV^2), its mean set so the
  intervals average 60 / rate seconds; the process starts a minute before frame 0 (stationary);
  intervals are measured between blinks with no tracker loss between them;
- durations: drawn from the recordings' well-tracked blinks (frames at 60 Hz): those with no tracker
  loss within ``CLEAR_OF_LOSS_S``, since the tracker's "Blink" next to a loss is partly loss, up to
  their 99th percentile (no drawn blink is longer than the longest 1 % of real ones).
``fit`` gives the parameters as the checkpoint metadata stores them ("blinks"); ``rate`` and ``sample`` read
them typed, as ``BlinkFit``.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from msgspec import Meta, Struct

from gazeexport.core.rates import RATE_HZ
from gazeexport.core.runs import runs

from ..data.labels import TRAITS, Conditioning, class_bins
from ..data.stats import blinks_per_minute
from .schema import Count, real, reals

RIDGE = 1e-2
BURN_IN_S = 60.0
REFRACTORY_S = 0.1
SHAPE_RANGE = (0.2, 50.0)  # the interval shape (1 / CV^2) as fitted; a checkpoint's must lie within
MAX_RATE_PER_MIN = 200.0  # blinks per minute a checkpoint may give (people blink 5 to 60 times; a draw sizes by it)
CLEAR_OF_LOSS_S = 1.0
LONGEST_QUANTILE = 0.99
MAX_BLINK_FRAMES = 600  # the longest blink of a checkpoint's duration histogram: 10 s at 60 Hz
DESIGN_COLUMNS = 1 + 3 * len(TRAITS)  # an intercept and one term per trait and bin
_BinRates = Annotated[list[real(ge=0.0, le=MAX_RATE_PER_MIN) | None], Meta(min_length=3, max_length=3)]


class BlinkFit(Struct, frozen=True):
    """The renewal model's parameters: joint models give ``log_rate`` (with ``rate_range_per_min``, absent
    from checkpoints fitted before the bound: no bound), trait models ``rate_per_bin`` (None: a bin the
    windows lack, which takes the other bins' mean)."""

    interval_shape: real(ge=SHAPE_RANGE[0], le=SHAPE_RANGE[1])  # gamma shape; 1 / shape sizes the draw
    durations_frames: Annotated[list[Count], Meta(min_length=1, max_length=MAX_BLINK_FRAMES + 1)]  # histogram
    log_rate: reals(-50.0, 50.0, DESIGN_COLUMNS, DESIGN_COLUMNS) | None = None  # log blinks per minute
    rate_per_bin: _BinRates | None = None  # blinks per minute in each bin of the trait
    rate_range_per_min: reals(0.0, MAX_RATE_PER_MIN, 2, 2) | None = None  # the trained codes' rates

    def __post_init__(self) -> None:
        if not any(self.durations_frames):
            raise ValueError("durations_frames counts no blink")
        if self.rate_range_per_min is not None and not self.rate_range_per_min[0] <= self.rate_range_per_min[1]:
            raise ValueError(f"rate_range_per_min {self.rate_range_per_min} is not a low and a higher high")
        if self.rate_per_bin is not None and all(rate is None for rate in self.rate_per_bin):
            raise ValueError("rate_per_bin has no rate")
        if self.log_rate is not None:  # the fastest class: the intercept plus each trait's largest weight
            steps = self.log_rate[1:]
            peak = self.log_rate[0] + sum(max(steps[3 * t : 3 * t + 3]) for t in range(len(TRAITS)))
            if peak > math.log(MAX_RATE_PER_MIN):
                raise ValueError(f"log_rate gives {math.exp(peak):.3g} blinks per minute; at most {MAX_RATE_PER_MIN:g}")


def _design(bins: np.ndarray) -> np.ndarray:
    """(n, 1 + 15): an intercept and one column per trait and bin."""
    columns = [np.ones(len(bins))]
    for index in range(len(TRAITS)):
        columns += [(bins[:, index] == b).astype(float) for b in range(3)]
    return np.stack(columns, axis=1)


def fit(recordings, windows: np.ndarray, bins: np.ndarray, conditioning: Conditioning) -> dict:
    """Blink model parameters from the recordings (intervals, durations) and training windows (rates), as the
    checkpoint metadata stores them (JSON-ready; ``BlinkFit``'s fields)."""
    intervals, durations = [], []
    margin = int(CLEAR_OF_LOSS_S * RATE_HZ)
    for recording in recordings:
        starts, stops = runs(recording.features[:, 3] > 0.5)
        lost_before = np.concatenate([[0], np.cumsum(recording.lost)])
        after, before = np.minimum(stops + margin, len(recording.lost)), np.maximum(starts - margin, 0)
        near_loss = lost_before[after] > lost_before[before]
        durations += (stops - starts)[~near_loss].tolist()
        broken = lost_before[starts[1:]] > lost_before[starts[:-1]]
        intervals += (np.diff(starts)[~broken] / RATE_HZ).tolist()
    intervals = np.array(intervals)
    shape = float(np.clip(intervals.mean() ** 2 / max(intervals.var(), 1e-9), *SHAPE_RANGE))  # 1 / CV^2, bounded
    durations = np.array(durations)
    durations = durations[durations <= np.quantile(durations, LONGEST_QUANTILE)]
    onsets = (windows[:, 0, 3] > 0.5) + np.sum((windows[:, 1:, 3] > 0.5) & (windows[:, :-1, 3] <= 0.5), axis=1)
    minutes = windows.shape[1] / RATE_HZ / 60.0
    model = {"interval_shape": round(shape, 4), "durations_frames": np.bincount(durations).tolist()}
    if conditioning.is_joint:
        weights = _poisson_fit(_design(bins), onsets, minutes)
        trained = np.exp(_design(np.unique(bins, axis=0)) @ weights)  # the rate of every code the windows hold
        model["log_rate"] = weights.round(6).tolist()
        model["rate_range_per_min"] = [round(float(trained.min()), 4), round(float(trained.max()), 4)]
    else:
        column = bins[:, conditioning.trait]
        model["rate_per_bin"] = [
            round(blinks_per_minute(windows[column == b, :, 3]), 4) if np.any(column == b) else None for b in range(3)
        ]
    return model


def _poisson_fit(design: np.ndarray, counts: np.ndarray, exposure: float) -> np.ndarray:
    """Newton's method for log(rate per minute) = design @ w with a small ridge."""
    weights = np.zeros(design.shape[1])
    weights[0] = np.log(max(counts.mean() / exposure, 1e-3))
    for _ in range(50):
        expected = exposure * np.exp(design @ weights)
        gradient = design.T @ (counts - expected) - RIDGE * weights
        hessian = design.T @ (design * expected[:, None]) + RIDGE * np.eye(len(weights))
        step = np.linalg.solve(hessian, gradient)
        weights += step
        if np.abs(step).max() < 1e-10:
            break
    return weights


def rate(model: BlinkFit, label: int) -> float:
    """Blinks per minute for a class label (joint class or a trait bin)."""
    if model.log_rate is not None:
        bins = np.array([class_bins(label)])
        value = float(np.exp(_design(bins) @ np.array(model.log_rate))[0])
        bounds = model.rate_range_per_min
        return float(np.clip(value, *bounds)) if bounds else value
    value = model.rate_per_bin[label]
    return float(value) if value is not None else float(np.nanmean([v for v in model.rate_per_bin if v is not None]))


def sample(
    model: BlinkFit, label: int, frames: int, rng: np.random.Generator, per_minute: float | None = None
) -> np.ndarray:
    """(frames,) 0/1 blink flags at 60 Hz, stationary from the first frame; ``per_minute``: blink at that
    rate instead of the label's (durations and interval shape stay the model's)."""
    mean_interval = 60.0 / max(rate(model, label) if per_minute is None else per_minute, 1e-3)
    shape = model.interval_shape
    histogram = np.array(model.durations_frames, float)
    span = frames / RATE_HZ + BURN_IN_S
    count = int(span / mean_interval * 2 + 10 * (1 + 1 / shape))
    lengths = rng.choice(len(histogram), size=count, p=histogram / histogram.sum())
    refractory = lengths / RATE_HZ + REFRACTORY_S  # a blink ends (and the lid rests) before the next starts
    mean_refractory = np.dot(np.arange(len(histogram)), histogram) / histogram.sum() / RATE_HZ + REFRACTORY_S
    free = max(mean_interval - mean_refractory, 0.05)  # so the mean interval stays 60 / rate
    intervals = refractory + rng.gamma(shape, free / shape, count)
    onsets = np.cumsum(intervals) - BURN_IN_S  # begun a minute earlier: stationary at frame 0
    flags = np.zeros(frames, np.uint8)
    for onset, length in zip(np.round(onsets * RATE_HZ).astype(int), lengths):
        if onset >= frames:
            break
        flags[max(onset, 0) : max(onset + length, 0)] = 1
    return flags
