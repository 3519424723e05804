"""Sampling the event models with numpy only: their forward passes, scanpaths of any length, tracks.

The classes re-do the torch models from a checkpoint's tensors (tests hold them equal to
torch's), and each makes scanpaths of any length that start from the average event
``BURN_IN`` sequences (``BURN_IN`` x 16 events) early, so the first kept event is a typical one:
- ``NumpyEventGenerator`` (gan.events.cgan): a chain of generated sequences, each with the
  previous one's last event as its context;
- ``NumpyEventMDN`` (gan.events.mdn): one event at a time from the mixture given the ones before,
  each component's x and y standard deviations multiplied by the checkpoint's landing temperature
  (gan.events.calibration; 1 where the checkpoint has none); a landing point outside the view is
  drawn again from the whole mixture, up to ``REDRAWS`` times: the mixture truncated to the view.
Events are decoded with the checkpoint's scale: durations kept within [1 frame,
``MAX_FIXATION_S``], landing points within the view. gan.events.render turns them into frames, with the
checkpoint's pupil level for the label (``pupil_offset``) and blinks from its blink model. Everything of the
checkpoint's metadata is read typed (gan.events.fits): the architectures, the scale and ``track``'s and
``windows``' ``EventModelFit``.
"""

from __future__ import annotations

import msgspec
import numpy as np

from gazeexport.core.direction import Direction
from gazeexport.core.gaze import angles_to_device, device_to_angles
from gazeexport.core.track import PUPIL_RANGE_MM

from ..common import blinks
from ..common.embedding_numpy import embed_labels, label_digits
from . import directed, head, render, vergence
from .fits import EventGANArchitecture, EventMDNArchitecture, EventModelFit, EventScale, PupilFit
from .scanpath import RATE_HZ

MIN_LOG_STD = -4.0  # the smallest log standard deviation of a mixture component (gan.events.mdn uses it too)
REDRAWS = 4

BURN_IN = 2
MAX_FIXATION_S = 4.0
SEQUENCE = 16  # events per step of the chain (the GAN's length) and per burn-in unit
ADDITIVE_RIDGE = 1e-2
UNDIRECTED = Direction()
STREAM_CHUNK_S = 60.0  # seconds of scanpath an EventStream draws at a time


def _leaky(v: np.ndarray) -> np.ndarray:
    return np.where(v > 0, v, 0.2 * v)


def bin_design(labels: np.ndarray, traits: int) -> np.ndarray:
    """(N, 1 + 3 traits): an intercept and a 0/1 column per trait and bin of each class label
    (the joint class's base-3 digits O..N; a trait model's label is its bin)."""
    digits = label_digits(labels, traits)
    columns = [np.ones(len(digits))]
    columns += [(digits[:, index] == b).astype(float) for index in range(traits) for b in range(3)]
    return np.stack(columns, axis=1)


def additive_fit(labels: np.ndarray, values: np.ndarray, traits: int) -> np.ndarray:
    """(1 + 3 traits, ...) ridge least-squares coefficients (ridge ``ADDITIVE_RIDGE``) of ``values`` (N, ...)
    on bin_design(``labels``): an intercept plus one term per trait and bin, so every code has a value."""
    design = bin_design(np.asarray(labels), traits)
    gram = design.T @ design + ADDITIVE_RIDGE * np.eye(design.shape[1])
    return np.linalg.solve(gram, design.T @ np.asarray(values, np.float64))


def pupil_offset(pupil: PupilFit, label: int) -> float:
    """The label's mean slow pupil level (mm) under the checkpoint's additive fit (gan.events.training_data.fit_pupil),
    held to the trained codes' levels where the checkpoint records them."""
    level = float(bin_design(np.array([label]), pupil.traits)[0] @ np.array(pupil.offset_mm))
    bounds = pupil.code_level_range_mm
    return float(np.clip(level, *bounds)) if bounds else level


def decode(channels: np.ndarray, scale: EventScale) -> np.ndarray:
    """(..., 3) model channels -> raw events: duration (s), x, y (device space)."""
    out = np.empty(channels.shape, np.float64)
    duration = np.exp(channels[..., 0] * scale.log_duration_std + scale.log_duration_mean)
    out[..., 0] = np.clip(duration, 1.0 / RATE_HZ, MAX_FIXATION_S)
    out[..., 1:3] = np.clip((channels[..., 1:3] + 1.0) / 2.0, 0.0, 1.0)
    return out


def clamp(channels: np.ndarray, scale: EventScale) -> np.ndarray:
    """Channels held to what ``decode`` can express (durations in range, landings in the view), so
    an extreme draw fed back as context cannot push the chain out of the data's range."""
    low_duration = (np.log(1.0 / RATE_HZ) - scale.log_duration_mean) / scale.log_duration_std
    high_duration = (np.log(MAX_FIXATION_S) - scale.log_duration_mean) / scale.log_duration_std
    return np.clip(channels, [low_duration, -1.0, -1.0], [high_duration, 1.0, 1.0])


def _chain(step, rows: int, scale: EventScale, seconds: float) -> np.ndarray:
    """(rows, k, 3) raw events from ``step()``, which makes (rows, n, 3) channels at a time: after
    ``BURN_IN`` x 16 events, until every row lasts ``seconds`` plus the longest fixation."""
    burnt = 0
    while burnt < BURN_IN * SEQUENCE:
        burnt += step().shape[1]
    chunks, covered = [], np.zeros(rows)
    while covered.min() < seconds + MAX_FIXATION_S:
        chunks.append(decode(step(), scale))
        covered += chunks[-1][..., 0].sum(axis=1)
    return np.concatenate(chunks, axis=1)


class NumpyEventGenerator:
    """The event GAN's generator: __call__(noise (B, latent), labels (B,), context (B, 3)) -> (B, length, 3)."""

    def __init__(self, tensors: dict[str, np.ndarray], architecture: EventGANArchitecture):
        self.t = {k: v.astype(np.float64) for k, v in tensors.items()}
        self.latent, self.length = architecture.latent, architecture.length
        self.traits = architecture.conditioning.traits

    def __call__(self, noise: np.ndarray, labels: np.ndarray, context: np.ndarray) -> np.ndarray:
        h = np.concatenate([noise, embed_labels(self.t, self.traits, labels), context], axis=1)
        raw = _mlp(self.t, h).reshape(len(h), self.length, 3)
        return np.concatenate([raw[..., :1], np.tanh(raw[..., 1:3])], axis=-1)

    def check(self, labels: np.ndarray) -> np.ndarray:
        """One forward pass on zeros for ``labels`` (its output): raises when the tensors misfit the architecture."""
        return self(np.zeros((len(labels), self.latent)), labels, np.zeros((len(labels), 3)))

    def scanpaths(self, scale: EventScale, labels: np.ndarray, seconds: float, rng: np.random.Generator) -> np.ndarray:
        """(B, n, 3) raw fixation events per label, lasting at least ``seconds`` in each row."""
        context = np.zeros((len(labels), 3))

        def step():
            nonlocal context
            channels = clamp(self(rng.standard_normal((len(labels), self.latent)), labels, context), scale)
            context = channels[:, -1]
            return channels

        return _chain(step, len(labels), scale, seconds)


class NumpyEventMDN:
    """The event MDN: mixture(context (B, order, 3), labels (B,)) -> logits (B, K), means and log stds (B, K, 3)."""

    def __init__(self, tensors: dict[str, np.ndarray], architecture: EventMDNArchitecture):
        self.t = {k: v.astype(np.float64) for k, v in tensors.items()}
        self.order, self.components = architecture.order, architecture.components
        self.traits = architecture.conditioning.traits
        self.landing_temperature = np.array(architecture.landing_temperature or [1.0, 1.0])
        levels = architecture.landing_level_offset  # (1 + 3 traits) x, y terms; absent: no offset
        self.landing_level_offset = np.array(levels, np.float64) if levels else None
        durations = architecture.duration_level_offset  # (1 + 3 traits) log-duration terms; absent: none
        self.duration_level_offset = np.array(durations, np.float64) if durations else None

    def check(self, labels: np.ndarray) -> tuple:
        """One forward pass on zeros for ``labels`` (logits, means, log stds): raises when the tensors do not fit the
        architecture."""
        return self.mixture(np.zeros((len(labels), self.order, 3)), labels)

    def mixture(self, context: np.ndarray, labels: np.ndarray):
        return self._mixture(context, embed_labels(self.t, self.traits, labels))

    def _mixture(self, context: np.ndarray, embedded: np.ndarray):
        """mixture() with the labels' embedding (B, E) given, as a scanpath reuses it for every event."""
        inputs = np.concatenate([context.reshape(len(context), -1), embedded], axis=1)
        out = _mlp(self.t, inputs)
        k = self.components
        rest = out[:, k:].reshape(len(out), k, 6)
        return out[:, :k], rest[..., :3], np.maximum(rest[..., 3:], MIN_LOG_STD)

    def scanpaths(
        self,
        scale: EventScale,
        labels: np.ndarray,
        seconds: float,
        rng: np.random.Generator,
        temperature: np.ndarray | None = None,
    ) -> np.ndarray:
        """(B, n, 3) raw fixation events per label, lasting at least ``seconds`` in each row; ``temperature``:
        the [x, y] landing temperature (default the checkpoint's). The checkpoint's landing level offset
        (gan.events.calibration.calibrate_levels), where it has one, moves each row's landings by its label's
        additive term after the chain has drawn them, reflected into the view; its duration level offset
        (gan.events.calibration.calibrate_durations) scales each row's durations by exp of its label's additive
        term, held to [1 frame, ``MAX_FIXATION_S``]."""
        labels = np.asarray(labels)
        context = np.zeros((len(labels), self.order, 3))
        rows = np.arange(len(labels))
        embedded = embed_labels(self.t, self.traits, labels)
        widths = np.concatenate([[1.0], self.landing_temperature if temperature is None else temperature])

        def draw(cumulative, means, log_std):  # component, then the Gaussian: one draw from the mixture per row
            chosen = np.minimum((cumulative < rng.random((len(labels), 1))).sum(axis=1), self.components - 1)
            spread = np.exp(log_std[rows, chosen]) * widths
            return means[rows, chosen] + spread * rng.standard_normal((len(labels), 3))

        def step():
            nonlocal context
            made = np.empty((len(labels), SEQUENCE, 3))
            for k in range(SEQUENCE):
                logits, means, log_std = self._mixture(context, embedded)
                weights = np.exp(logits - logits.max(axis=1, keepdims=True))
                cumulative = np.cumsum(weights / weights.sum(axis=1, keepdims=True), axis=1)
                event = draw(cumulative, means, log_std)
                for _ in range(REDRAWS):  # the mixture truncated to the view: outside landings are drawn anew
                    outside = np.abs(event[:, 1:3]).max(axis=1) > 1.0
                    if not outside.any():
                        break
                    event[outside] = draw(cumulative, means, log_std)[outside]
                event = clamp(event, scale)
                made[:, k] = event
                context = np.concatenate([context[:, 1:], event[:, None]], axis=1)
            return made

        stretch = self.duration_stretch(labels)
        events = _chain(step, len(labels), scale, seconds / min(1.0, stretch.min()))
        events[..., 0] = np.clip(events[..., 0] * stretch[:, None], 1.0 / RATE_HZ, MAX_FIXATION_S)
        if self.landing_level_offset is not None:
            shift = bin_design(labels, self.traits) @ self.landing_level_offset  # (B, 2) device units
            events[..., 1:3] = render.reflect(events[..., 1:3] + shift[:, None, :])
        return events

    def duration_stretch(self, labels: np.ndarray) -> np.ndarray:
        """(B,) the factor each label's drawn fixation durations are multiplied by (1 without an offset)."""
        if self.duration_level_offset is None:
            return np.ones(len(labels))
        return np.exp(bin_design(np.asarray(labels), self.traits) @ self.duration_level_offset)


EventNetwork = NumpyEventGenerator | NumpyEventMDN
"""Either event network: what ``track`` and ``windows`` draw scanpaths from."""


def _mlp(t: dict, h: np.ndarray) -> np.ndarray:
    """hidden1 -> LeakyReLU -> hidden2 -> LeakyReLU -> out, as both event models have."""
    dense = lambda name, v: v @ t[f"{name}.weight"].T + t[f"{name}.bias"]  # noqa: E731
    return dense("out", _leaky(dense("hidden2", _leaky(dense("hidden1", h)))))


class EventStream:
    """The network's fixation events (duration s, x, y) for one label, one at a time: __call__ gives the
    next, drawing scanpaths of ``STREAM_CHUNK_S`` as they are used up, each spread by ``gaze_range``."""

    def __init__(self, generator: EventNetwork, scale: EventScale, label: int, rng: np.random.Generator, gaze_range):
        self.generator, self.scale, self.label, self.rng = generator, scale, label, rng
        self.gaze_range = gaze_range
        self.events, self.used = np.empty((0, 3)), 0

    def __call__(self) -> np.ndarray:
        if self.used == len(self.events):
            labels = np.array([self.label])
            drawn = self.generator.scanpaths(self.scale, labels, STREAM_CHUNK_S, self.rng)[0]
            self.events, self.used = spread_landings(drawn, self.gaze_range), 0
        self.used += 1
        return self.events[self.used - 1]


def spread_landings(events: np.ndarray, factor: float) -> np.ndarray:
    """(n, 3) events with their landing points' yaw and pitch spread ``factor`` times as far around their
    duration-weighted mean, reflected into the view; ``events`` themselves at factor 1."""
    if factor == 1.0:
        return events
    yaw, pitch = device_to_angles(events[:, 1], events[:, 2])
    weights = events[:, 0] / events[:, 0].sum()
    yaw = np.dot(weights, yaw) + factor * (yaw - np.dot(weights, yaw))
    pitch = np.dot(weights, pitch) + factor * (pitch - np.dot(weights, pitch))
    x, y = angles_to_device(yaw, pitch)
    return np.column_stack([events[:, 0], render.reflect(x), render.reflect(y)])


def track(
    generator: EventNetwork,
    fit: EventModelFit,
    label: int,
    frames: int,
    seed: int,
    loop: bool = False,
    direction: Direction = UNDIRECTED,
) -> np.ndarray:
    """(frames, 4) x, y, pupil_mm, blink (then head yaw, pitch deg with ``direction.head``, the eyes then in the
    turned head, gan.events.head; then the focus distance m when the look-at targets are points,
    gan.events.vergence) of one clip for one class label from ``generator`` and the rest of its
    checkpoint, ``fit``, directed by ``direction`` (gazeexport.core.direction: the eyes hold its look-at
    targets through gan.events.directed, its blink rate, gaze range and pupil offset); deterministic per seed."""
    rng = np.random.default_rng([seed, 2])
    plan = None
    if direction.look_at is None:
        drawn = generator.scanpaths(fit.scale, np.array([label]), frames / RATE_HZ, rng)[0]
        events = spread_landings(drawn, direction.gaze_range)
    else:
        stream = EventStream(generator, fit.scale, label, rng, direction.gaze_range)
        steps = head.head_steps(direction.look_at.targets) if direction.head else None
        headings = None if steps is None else np.cumsum(steps, axis=0)  # where the head points in each hold
        plan = directed.directed_events(stream, direction.look_at, frames / RATE_HZ, fit.motion, rng, headings)
        events = plan.events
    flags = blinks.sample(
        fit.blinks, label, frames, np.random.default_rng([seed, 1]), _blinks_per_minute(fit, label, direction)
    )
    pupil, level = _pupil(fit.pupil, pupil_offset(fit.pupil, label), direction.pupil_offset_mm)
    held = None if plan is None else plan.held
    rendered = render.render(events, fit.motion, pupil, level, flags, rng, loop, held, not direction.head)
    if direction.head:
        rendered = head.turn_head(rendered, plan.shifts_s, steps[plan.shift_targets])
    if plan is not None and direction.look_at.targets.distance_m is not None:
        focus = vergence.focus_distances(
            frames, plan.shifts_s, plan.shift_targets, direction.look_at.targets.distance_m
        )
        rendered = np.column_stack([rendered, focus])
    return rendered


def _blinks_per_minute(fit: EventModelFit, label: int, direction: Direction) -> float | None:
    """The directed blink rate (None: the label's own)."""
    return None if direction.blink_rate is None else direction.blink_rate.of(blinks.rate(fit.blinks, label))


def _pupil(pupil: PupilFit, level_mm: float, offset_mm: float) -> tuple[PupilFit, float]:
    """The pupil fit and level moved by ``offset_mm``, its range held within a human pupil's (as they are at 0)."""
    if offset_mm == 0.0:
        return pupil, level_mm
    low, high = (float(np.clip(v + offset_mm, *PUPIL_RANGE_MM)) for v in pupil.range_mm)
    return msgspec.structs.replace(pupil, range_mm=[low, high]), float(np.clip(level_mm + offset_mm, low, high))


def windows(
    generator: EventNetwork, fit: EventModelFit, labels: np.ndarray, frames: int, rng: np.random.Generator
) -> np.ndarray:
    """(W, frames, 4) raw windows for class labels (what the evaluation compares)."""
    events = generator.scanpaths(fit.scale, np.asarray(labels), frames / RATE_HZ, rng)
    out = np.empty((len(labels), frames, 4))
    for row, (label, scanpath) in enumerate(zip(labels, events)):
        flags = blinks.sample(fit.blinks, int(label), frames, rng)
        out[row] = render.render(scanpath, fit.motion, fit.pupil, pupil_offset(fit.pupil, int(label)), flags, rng)
    return out
