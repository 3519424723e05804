"""Sampling the event models with numpy only: their forward passes, scanpaths of any length, tracks.

The classes re-do the torch models from a checkpoint's tensors (tests hold them equal to
torch's), and each makes scanpaths of any length that start from the average event
``BURN_IN`` sequences (``BURN_IN`` x 16 events) early, so the first kept event is a typical one:
- ``NumpyEventGenerator`` (gan.event_gan): a chain of generated sequences, each with the
  previous one's last event as its context;
- ``NumpyEventMDN`` (gan.event_mdn): one event at a time from the mixture given the two before
  (a landing point outside the view is drawn again, up to ``REDRAWS`` times).
Events are decoded with the checkpoint's scale: durations kept within [1 frame,
``MAX_FIXATION_S``], landing points within the view, pupil within the track's range. gan.render
turns them into frames, with blinks from the checkpoint's blink model.
"""

from __future__ import annotations

import numpy as np

from gazeexport.track import PUPIL_RANGE_MM

from . import blinks, render
from .scanpath import RATE_HZ

MIN_LOG_STD = -4.0  # gan.event_mdn's clamp
REDRAWS = 4

BURN_IN = 2
MAX_FIXATION_S = 4.0
SEQUENCE = 16  # events per step of the chain (the GAN's length) and per burn-in unit


def _leaky(v: np.ndarray) -> np.ndarray:
    return np.where(v > 0, v, 0.2 * v)


def decode(channels: np.ndarray, scale: dict) -> np.ndarray:
    """(..., 4) model channels -> raw events: duration (s), x, y (device space), pupil (mm)."""
    out = np.empty(channels.shape, np.float64)
    duration = np.exp(channels[..., 0] * scale["log_duration_std"] + scale["log_duration_mean"])
    out[..., 0] = np.clip(duration, 1.0 / RATE_HZ, MAX_FIXATION_S)
    out[..., 1:3] = np.clip((channels[..., 1:3] + 1.0) / 2.0, 0.0, 1.0)
    out[..., 3] = np.clip(channels[..., 3] * scale["pupil_std_mm"] + scale["pupil_mean_mm"], *PUPIL_RANGE_MM)
    return out


def clamp(channels: np.ndarray, scale: dict) -> np.ndarray:
    """Channels held to what ``decode`` can express (durations and pupils in range, landings in the
    view), so an extreme draw fed back as context cannot push the chain out of the data's range."""
    low_duration = (np.log(1.0 / RATE_HZ) - scale["log_duration_mean"]) / scale["log_duration_std"]
    high_duration = (np.log(MAX_FIXATION_S) - scale["log_duration_mean"]) / scale["log_duration_std"]
    low_pupil, high_pupil = ((np.array(PUPIL_RANGE_MM) - scale["pupil_mean_mm"]) / scale["pupil_std_mm"]).tolist()
    low = np.array([low_duration, -1.0, -1.0, low_pupil])
    high = np.array([high_duration, 1.0, 1.0, high_pupil])
    return np.clip(channels, low, high)


def _chain(step, count: int, scale: dict, seconds: float) -> np.ndarray:
    """(count, n, 4) raw events from ``step()`` -> (count, k, 4) channels, after ``BURN_IN`` x 16 events,
    until every row lasts ``seconds`` plus the longest fixation."""
    chunks, covered, burnt = [], np.zeros(count), 0
    while burnt < BURN_IN * SEQUENCE or covered.min() < seconds + MAX_FIXATION_S:
        channels = step()
        if burnt < BURN_IN * SEQUENCE:
            burnt += channels.shape[1]
            continue
        covered += decode(channels, scale)[..., 0].sum(axis=1)
        chunks.append(channels)
    return decode(np.concatenate(chunks, axis=1), scale)


class NumpyEventGenerator:
    """The event GAN's generator: __call__(noise (B, latent), labels (B,), context (B, 4)) -> (B, length, 4)."""

    def __init__(self, tensors: dict[str, np.ndarray], architecture: dict):
        self.t = {k: v.astype(np.float64) for k, v in tensors.items()}
        self.latent, self.length = architecture["latent"], architecture["length"]
        self.traits = 5 if architecture["condition"] == "joint" else 1

    def __call__(self, noise: np.ndarray, labels: np.ndarray, context: np.ndarray) -> np.ndarray:
        h = np.concatenate([noise, _embed(self.t, self.traits, labels), context], axis=1)
        raw = _mlp(self.t, h).reshape(len(h), self.length, 4)
        return np.concatenate([raw[..., :1], np.tanh(raw[..., 1:3]), context[:, None, 3:] + raw[..., 3:]], axis=-1)

    def scanpaths(self, scale: dict, labels: np.ndarray, seconds: float, rng: np.random.Generator) -> np.ndarray:
        """(B, n, 4) raw fixation events per label, lasting at least ``seconds`` in each row."""
        context = np.zeros((len(labels), 4))

        def step():
            nonlocal context
            channels = clamp(self(rng.standard_normal((len(labels), self.latent)), labels, context), scale)
            context = channels[:, -1]
            return channels
        return _chain(step, len(labels), scale, seconds)


class NumpyEventMDN:
    """The event MDN: mixture(context (B, order, 4), labels (B,)) -> logits (B, K), means and log stds (B, K, 4)."""

    def __init__(self, tensors: dict[str, np.ndarray], architecture: dict):
        self.t = {k: v.astype(np.float64) for k, v in tensors.items()}
        self.order, self.components = architecture["order"], architecture["components"]
        self.traits = 5 if architecture["condition"] == "joint" else 1

    def mixture(self, context: np.ndarray, labels: np.ndarray):
        out = _mlp(self.t, np.concatenate([context.reshape(len(context), -1), _embed(self.t, self.traits, labels)], axis=1))
        k = self.components
        rest = out[:, k:].reshape(len(out), k, 8)
        return out[:, :k], rest[..., :4], np.maximum(rest[..., 4:], MIN_LOG_STD)

    def scanpaths(self, scale: dict, labels: np.ndarray, seconds: float, rng: np.random.Generator) -> np.ndarray:
        """(B, n, 4) raw fixation events per label, lasting at least ``seconds`` in each row."""
        labels = np.asarray(labels)
        context = np.zeros((len(labels), self.order, 4))
        rows = np.arange(len(labels))

        def step():
            nonlocal context
            made = np.empty((len(labels), SEQUENCE, 4))
            for k in range(SEQUENCE):
                logits, means, log_std = self.mixture(context, labels)
                weights = np.exp(logits - logits.max(axis=1, keepdims=True))
                cumulative = np.cumsum(weights / weights.sum(axis=1, keepdims=True), axis=1)
                chosen = np.minimum((cumulative < rng.random((len(labels), 1))).sum(axis=1), self.components - 1)
                event = means[rows, chosen] + np.exp(log_std[rows, chosen]) * rng.standard_normal((len(labels), 4))
                for _ in range(REDRAWS):  # landing points outside the view are drawn again
                    outside = np.abs(event[:, 1:3]).max(axis=1) > 1.0
                    if not outside.any():
                        break
                    again = means[rows, chosen] + np.exp(log_std[rows, chosen]) * rng.standard_normal((len(labels), 4))
                    event[outside] = again[outside]
                event = clamp(event, scale)
                made[:, k] = event
                context = np.concatenate([context[:, 1:], event[:, None]], axis=1)
            return made
        return _chain(step, len(labels), scale, seconds)


def _embed(t: dict, traits: int, labels: np.ndarray) -> np.ndarray:
    """gan.models.LabelEmbedding: the sum of one embedding row per trait's bin."""
    total = 0
    for index in range(traits):
        bins = (np.asarray(labels) // 3 ** (traits - 1 - index)) % 3
        total = total + t[f"embedding.tables.{index}.weight"][bins]
    return total


def _mlp(t: dict, h: np.ndarray) -> np.ndarray:
    """hidden1 -> LeakyReLU -> hidden2 -> LeakyReLU -> out, as both event models have."""
    dense = lambda name, v: v @ t[f"{name}.weight"].T + t[f"{name}.bias"]  # noqa: E731
    return dense("out", _leaky(dense("hidden2", _leaky(dense("hidden1", h)))))


def track(model, label: int, frames: int, seed: int, loop: bool = False) -> np.ndarray:
    """(frames, 4) x, y, pupil_mm, blink of one clip for one class label, deterministic per seed."""
    rng = np.random.default_rng([seed, 2])
    events = model.generator.scanpaths(model.meta["scale"], np.array([label]), frames / RATE_HZ, rng)[0]
    flags = blinks.sample(model.meta["blinks"], label, frames, np.random.default_rng([seed, 1]))
    return render.render(events, model.meta["motion"], flags, rng, loop)


def windows(model, labels: np.ndarray, frames: int, rng: np.random.Generator) -> np.ndarray:
    """(W, frames, 4) raw windows for class labels (what the evaluation compares)."""
    events = model.generator.scanpaths(model.meta["scale"], np.asarray(labels), frames / RATE_HZ, rng)
    out = np.empty((len(labels), frames, 4))
    for row, (label, scanpath) in enumerate(zip(labels, events)):
        flags = blinks.sample(model.meta["blinks"], int(label), frames, rng)
        out[row] = render.render(scanpath, model.meta["motion"], flags, rng)
    return out
