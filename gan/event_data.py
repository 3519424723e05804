"""Training data and checkpoint metadata shared by the event models (gan.event_gan, gan.event_mdn).

``prepare`` reads the data set once: the cleaned recordings (gan.data), their segments and
fixation events (gan.scanpath), runs of consecutive events for training, and the blink-aware
windows the blink model and per-bin statistics are fitted on. ``EventScale`` maps raw events
(duration s, x, y device space, pupil mm) to model channels: log duration standardised, x and
y as 2v - 1, pupil standardised, over the training events.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from . import blinks, scanpath
from .data import DataSummary, Recording, labels_for, load_recordings, make_windows
from .labels import JOINT_CLASSES, TRAITS
from .stats import per_bin_stats
from .train import class_windows, git_revision


@dataclass(frozen=True)
class EventScale:
    """Raw events <-> model channels (module docstring)."""

    log_duration_mean: float
    log_duration_std: float
    pupil_mean_mm: float
    pupil_std_mm: float

    @classmethod
    def fit(cls, events: np.ndarray) -> "EventScale":
        log_duration = np.log(events[..., 0])
        return cls(float(log_duration.mean()), float(max(log_duration.std(), 1e-3)),
                   float(events[..., 3].mean()), float(max(events[..., 3].std(), 1e-3)))

    def encode(self, events: np.ndarray) -> np.ndarray:
        out = np.empty(events.shape, np.float32)
        out[..., 0] = (np.log(events[..., 0]) - self.log_duration_mean) / self.log_duration_std
        out[..., 1:3] = 2 * events[..., 1:3] - 1
        out[..., 3] = (events[..., 3] - self.pupil_mean_mm) / self.pupil_std_mm
        return out

    def to_json(self) -> dict:
        return {k: round(v, 6) for k, v in asdict(self).items()}


@dataclass
class Prepared:
    recordings: list[Recording]
    summary: DataSummary
    segments: list[scanpath.Segment]
    sequences: np.ndarray  # (N, length, 4) raw events
    bins: np.ndarray  # (N, 5) bins of each sequence
    windows: np.ndarray  # (W, 300, 4) blink-aware windows
    window_bins: np.ndarray  # (W, 5)

    def labels(self, condition: str) -> np.ndarray:
        return labels_for(self.bins, condition)


def prepare(data: Path, length: int, stride: int, log=print) -> Prepared:
    """Everything an event model trains on: runs of ``length`` events every ``stride`` events."""
    recordings, summary = load_recordings(data)
    for line in summary.lines():
        log(line)
    parts = scanpath.segments(recordings)
    sequences, bins, _ = scanpath.sequences(parts, length, stride)
    windows, window_bins, _ = make_windows(recordings)
    summary.windows = len(windows)
    return Prepared(recordings, summary, parts, sequences, bins, windows, window_bins)


def checkpoint_meta(prepared: Prepared, architecture: dict, scale: EventScale, condition: str, config: dict) -> dict:
    """The metadata an event checkpoint carries: what sampling needs and where it came from."""
    summary = prepared.summary
    return {
        "architecture": {**architecture, "classes": JOINT_CLASSES if condition == "joint" else 3},
        "scale": scale.to_json(),
        "motion": scanpath.fit_motion(prepared.segments),
        "labels": {"traits": TRAITS, "bins": "0 low, 1 medium, 2 high",
                   "joint": "class = sum(bin[i] * 3 ** (4 - i)) over O, C, E, A, N"},
        "data": {"used": summary.used, "skipped": {str(k): v for k, v in summary.skipped.items()},
                 "windows": summary.windows, "sequences": len(prepared.sequences),
                 "per_bin": per_bin_stats(prepared.windows, prepared.window_bins),
                 "class_windows": class_windows(prepared.window_bins)},
        "blinks": blinks.fit(prepared.recordings, prepared.windows, prepared.window_bins, condition),
        "config": config,
        "git_revision": git_revision(),
    }
