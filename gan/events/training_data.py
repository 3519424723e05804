"""Training data and checkpoint metadata shared by the event models (gan.events.cgan, gan.events.mdn).

``prepare`` reads the data set once: the cleaned recordings (gan.data.windows), their segments and
fixation events (gan.events.scanpath), runs of consecutive events for training, and the blink-aware
windows the blink model and per-bin statistics are fitted on; ``training_set`` fits the event scale
(gan.events.fits.EventScale: log duration standardised, x and y as 2v - 1) and encodes the events.
``fit_pupil`` fits the slow pupil level (gan.events.scanpath.Segment.slow_pupil, every
``PUPIL_STEP`` frames) as the label's mean (a least-squares intercept plus one term per trait and
bin, gan.events.sampling.additive_fit: the same additive form as the label embedding, so every code has a level)
plus a deviation in two parts. Within a segment, the deviation wanders as a stationary AR(1)
process whose spread and time constant are least-squares fitted to the segments' typical changes
over ``WANDER_LAGS_S`` (2-8 s: the level is a 1 s mean, so shorter lags see its smoothing), robustly:
the median absolute change, as a Gaussian's rms (fitted to the plain mean squares, which the
recordings' rare large light responses dominate, the typical rendered change over 8 s was 45 %
more than the recordings'). The rest of the deviations' variance is a constant offset per segment
(the difference between people, and between one person's recordings, of the same code), which a
rendered clip draws once. (One AR(1) for all of it, 0.73 mm with a 23 s time constant, made a clip's
pupil wander like a change of person: a median change of 0.38 mm over 8 s against the recordings'
0.25.) Also the levels' range, which rendered pupils stay within; and the range of the mean levels
of the codes the data holds, to which a code the data never saw is held (its additive level could
otherwise leave what any person showed).
A per-event pupil drawn by an autoregressive event model drifted away from its code's level (by
0.6-0.9 mm in most codes: near-unit autocorrelation amplifies a tiny bias), so the pupil is its own process.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gazeexport.core.errors import InputError

from ..common import blinks
from ..common.checkpoint import git_revision
from ..data.labels import LABEL_SCHEME, Conditioning
from ..data.stats import per_bin_stats
from ..data.windows import DataSummary, Recording, class_windows, labels_for, load_recordings, make_windows
from . import scanpath
from .fits import EventScale
from .sampling import additive_fit, bin_design

PUPIL_STEP = 30
WANDER_LAGS_S = (2.0, 4.0, 8.0)
WANDER_TAU_GRID_S = np.geomspace(0.5, 300.0, 400)
GAUSSIAN_MAD = 0.6745  # median |x| of a standard Gaussian


def fit_pupil(parts: list[scanpath.Segment], conditioning: Conditioning) -> dict:
    """The slow pupil level per personality (module docstring), JSON-ready (gan.events.fits.PupilFit's fields)."""
    traits = conditioning.traits
    levels = [segment.slow_pupil()[::PUPIL_STEP] for segment in parts]
    label = np.concatenate(
        [
            np.full(len(slow), labels_for(np.array([segment.bins]), conditioning)[0])
            for slow, segment in zip(levels, parts)
        ]
    )
    level = np.concatenate(levels)
    offset = additive_fit(label, level, traits)
    deviation = level - bin_design(label, traits) @ offset
    per_segment = np.split(deviation, np.cumsum([len(slow) for slow in levels])[:-1])
    wander_sd, wander_tau = fit_wander(per_segment, PUPIL_STEP / scanpath.RATE_HZ)
    return {
        "offset_mm": [round(float(v), 6) for v in offset],
        "traits": traits,
        "range_mm": [round(float(level.min()), 4), round(float(level.max()), 4)],
        "clip_offset_sd_mm": round(float(np.sqrt(max(deviation.var() - wander_sd**2, 0.0))), 6),
        "wander_sd_mm": round(wander_sd, 6),
        "wander_tau_s": round(wander_tau, 4),
        "code_level_range_mm": [round(float(v), 4) for v in _range(bin_design(np.unique(label), traits) @ offset)],
    }


def fit_wander(series: list[np.ndarray], step_s: float) -> tuple[float, float]:
    """(spread, time constant s) of the stationary AR(1) process whose mean squared change over a lag L,
    2 spread^2 (1 - exp(-L / time constant)), best fits (least squares, weighted by pair counts) the robust
    mean square of the changes of ``series`` (values every ``step_s``), (median |change| / 0.6745)^2, at
    each lag of ``WANDER_LAGS_S``; (0, 1) where no series is long enough. The changes are taken within
    each series, so a series' own offset does not count."""
    lags, changes, counts = [], [], []
    for lag_s in WANDER_LAGS_S:
        k = int(round(lag_s / step_s))
        steps = [d[k:] - d[:-k] for d in series if len(d) > k]
        if steps:
            lags.append(lag_s)
            changes.append(float(np.median(np.abs(np.concatenate(steps))) / GAUSSIAN_MAD) ** 2)
            counts.append(sum(len(d) for d in steps))
    if not lags:
        return 0.0, 1.0
    lags, changes, weights = np.array(lags), np.array(changes), np.array(counts, np.float64)
    best = (np.inf, 0.0, 1.0)
    for tau in WANDER_TAU_GRID_S:
        shape = 2 * (1 - np.exp(-lags / tau))
        variance = float(np.sum(weights * shape * changes) / np.sum(weights * shape * shape))
        error = float(np.sum(weights * (variance * shape - changes) ** 2))
        if error < best[0]:
            best = (error, np.sqrt(variance), float(tau))
    return float(best[1]), best[2]


def _range(values: np.ndarray) -> tuple[float, float]:
    return float(values.min()), float(values.max())


@dataclass
class Prepared:
    recordings: list[Recording]
    summary: DataSummary
    segments: list[scanpath.Segment]
    sequences: np.ndarray  # (N, length, 3) raw events
    bins: np.ndarray  # (N, 5) bins of each sequence
    owners: np.ndarray  # (N,) participant of each sequence
    windows: np.ndarray  # (W, 300, 4) blink-aware windows
    window_bins: np.ndarray  # (W, 5)

    def labels(self, conditioning: Conditioning) -> np.ndarray:
        return labels_for(self.bins, conditioning)


def prepare(data: Path, length: int, stride: int, log=print) -> Prepared:
    """Everything an event model trains on: runs of ``length`` events every ``stride`` events."""
    recordings, summary = load_recordings(data)
    for line in summary.lines():
        log(line)
    parts = scanpath.segments(recordings)
    sequences, bins, owners = scanpath.sequences(parts, length, stride)
    windows, window_bins, _ = make_windows(recordings)
    summary.windows = len(windows)
    return Prepared(recordings, summary, parts, sequences, bins, owners, windows, window_bins)


def training_set(data: Path, conditioning: Conditioning, steps: int, length: int, stride: int, log=print):
    """Checks a training request and reads its data: (Prepared, EventScale, (N, length, 3) encoded
    events, (N,) class labels) for runs of ``length`` events every ``stride``."""
    if steps < 1:
        raise InputError(f"steps must be at least 1, not {steps}")
    prepared = prepare(data, length, stride, log)
    scale = EventScale.fit(prepared.sequences)
    return prepared, scale, scale.encode(prepared.sequences), prepared.labels(conditioning)


def checkpoint_meta(
    prepared: Prepared, architecture: dict, scale: EventScale, conditioning: Conditioning, config: dict
) -> dict:
    """The metadata an event checkpoint carries (JSON-ready): what sampling needs (gan.events.fits decodes it) and
    where it came from."""
    summary = prepared.summary
    return {
        "architecture": {**architecture, "classes": conditioning.classes},
        "scale": scale.to_json(),
        "motion": scanpath.fit_motion(prepared.segments),
        "pupil": fit_pupil(prepared.segments, conditioning),
        "labels": LABEL_SCHEME,
        "data": {
            "used": summary.used,
            "skipped": {str(k): v for k, v in summary.skipped.items()},
            "windows": summary.windows,
            "sequences": len(prepared.sequences),
            "per_bin": per_bin_stats(prepared.windows, prepared.window_bins),
            "class_windows": class_windows(prepared.window_bins),
        },
        "blinks": blinks.fit(prepared.recordings, prepared.windows, prepared.window_bins, conditioning),
        "config": config,
        "git_revision": git_revision(),
    }
