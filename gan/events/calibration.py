"""Calibrating the event MDN through its own samples: landings that spread as the training segments' do,
and blinks that carry gaze shifts as often as theirs.

Every calibration measures the model as a viewer sees it: ``rendered_tracks``, one ``CHAIN_S`` track per
training segment's label (fixed seeds) rendered by gan.events.render, which renders through the animation
view, the view the segments were measured through.

The landing temperature: a mixture density network stopped early on held-out participants is broader than
the data, so fed its own draws its chain wanders further within a few seconds than a person's gaze does.
Sampling divides that out: the standard deviations of every mixture component's x and y are multiplied by a
landing temperature per axis, calibrated here after training and stored in the checkpoint's architecture
(``landing_temperature``, gan.events.sampling applies it). The measure (``frame_spread``): the median
standard deviation of x and of y over consecutive ``SPREAD_WINDOW_S`` pieces of frames, the segments' and
the rendered tracks', so the rendered drift's share of the spread counts as the recordings' own does (the
landing points alone matched, the rendered tracks spread 0.121 / 0.108 against the segments' 0.112 /
0.099). The temperature of each axis is found by bisection in [``LOW``, ``HIGH``] (``ROUNDS`` rounds, both
axes at once; each axis's spread rises with its own temperature; ``HIGH`` where even that is too narrow).

The landing level: early stopping on held-out participants leaves the label's effect on where the eyes
land weaker than the data's (the shipped joint model's O-high fixations landed 0.05 lower than the
data's, and per-participant mean heights spread 0.072 against the recordings' 0.106-0.118).
``calibrate_levels`` measures each training segment's duration-weighted mean landing (``landing_levels``,
what a frame average sees) and, from one ``CHAIN_S`` scanpath per segment for its label, the model's;
the difference of their additive fits (gan.events.sampling.additive_fit: an intercept plus one term per
trait and bin) is the checkpoint's ``landing_level_offset``, which sampling adds to every landing of a
label's scanpath after the chain has drawn it (the chain's own context is left as it learned it).

The duration level: fed its own draws, the chain's fixations are shorter than the data's (the shipped joint
model's drew a mean of 0.33 s where the well-tracked segments' fixations last 0.375 s, the long ones
missing most), and the rendered drift adds saccades of its own to what the detector finds: rendered and
detected like the recordings (gan.events.scanpath.fixation_spans on the animation view), its 60 s tracks
made 14.6 saccades every 5 s against the segments' 11.5, with fixations of 0.31 s. ``calibrate_durations``
measures each training segment's mean detected fixation duration and that of one ``CHAIN_S`` rendered track
for its label, fits the difference of their logs with the same additive form, and repeats that
``DURATION_ROUNDS`` times on tracks drawn with the offset found so far (detection is not linear in the
durations); the result is the checkpoint's ``duration_level_offset``, by whose exp sampling multiplies a
label's durations after the chain has drawn them. Calibrated before the landing temperature, whose pieces of
5 s of fixation time depend on the durations.

The blink coupling (gan.events.render.couple_blinks moves a blink, with some probability, onto a large saccade
starting within 0.5 s): gan.events.scanpath.fit_motion estimates that probability from the share of the
segments' blinks whose gaze shifts by more than gan.events.scanpath.COUPLED_SHIFT_DEG across the blink and the
share of random instants that do, as if every blink could be moved. Not every blink finds a saccade
near enough and clear of other blinks, so the rendered share fell short (47 % against the segments'
70 % on the shipped joint model). ``calibrate_coupling`` finds the probability by bisection in [0, 1]
(``ROUNDS`` rounds) at which rendered tracks (one ``CHAIN_S`` track for each of ``COUPLING_TRACKS``
training segments' labels, fixed seeds) reach the segments' share (``blink_shift_share``), or 1 where
even that falls short (the shipped models: 1, reaching 64 %).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from msgspec.structs import replace

from gazeexport.core.gaze import device_to_angles
from gazeexport.core.runs import runs

from .fits import EventModelFit, EventScale
from .sampling import NumpyEventMDN, additive_fit, track
from .scanpath import COUPLED_SHIFT_DEG, RATE_HZ, fixation_spans

SPREAD_WINDOW_S = 5.0
CHAIN_S = 60.0
LOW, HIGH = 0.3, 1.5
ROUNDS = 10
SEED = 7
COUPLING_TRACKS = 120
DURATION_ROUNDS = 3


def frame_spread(tracks: list[np.ndarray]) -> np.ndarray:
    """(2,) the median standard deviation of x and of y over the consecutive ``SPREAD_WINDOW_S`` pieces of (T, 4)
    animation-view frames (a shorter rest left out); NaN when no track is that long."""
    length = int(SPREAD_WINDOW_S * RATE_HZ)
    pieces = [frames[: len(frames) // length * length, :2].reshape(-1, length, 2) for frames in tracks]
    pieces = np.concatenate(pieces) if pieces else np.zeros((0, length, 2))
    return np.median(pieces.std(axis=1), axis=0) if len(pieces) else np.full(2, np.nan)


def rendered_tracks(generator: NumpyEventMDN, fit: EventModelFit, labels: np.ndarray) -> list[np.ndarray]:
    """One ``CHAIN_S`` track per label from ``generator`` and the rest of its checkpoint, ``fit`` (fixed seeds),
    as gan.events.render renders it: in the animation view, as the recordings are measured."""
    frames = int(CHAIN_S * RATE_HZ)
    return [track(generator, fit, int(label), frames, SEED + k) for k, label in enumerate(labels)]


def calibrate(
    network: Callable[[list[float]], NumpyEventMDN], fit: EventModelFit, labels: np.ndarray, target: np.ndarray
) -> list[float]:
    """[x, y] landing temperatures with which the network that ``network(temperature)`` builds renders tracks for
    ``labels`` with the ``target`` frame_spread (the training segments'), each rounded to 0.001."""

    def spread(temperature: np.ndarray) -> np.ndarray:
        return frame_spread(rendered_tracks(network(temperature.tolist()), fit, labels))

    return _bisect(spread, np.full(2, LOW), np.full(2, HIGH), target).tolist()


def landing_levels(rows: list[np.ndarray]) -> np.ndarray:
    """(N, 2) the duration-weighted mean landing x, y of each row of (n, 3) events (duration s, x, y)."""
    return np.array([(events[:, 1:3] * events[:, :1]).sum(axis=0) / events[:, 0].sum() for events in rows])


def calibrate_levels(
    generator: NumpyEventMDN, scale: EventScale, labels: np.ndarray, segments: list[np.ndarray]
) -> list:
    """The landing level offset ((1 + 3 traits) rows of x, y terms, rounded to 1e-4) that moves the landing
    levels of ``generator``'s scanpaths for ``labels`` to those of the ``segments`` (the training segments'
    (n, 3) events, one per label; those without a fixation left out); the generator is taken without an
    offset of its own."""
    if generator.landing_level_offset is not None:
        raise ValueError("calibrate_levels takes a generator without a landing level offset")
    kept = [k for k, events in enumerate(segments) if len(events)]
    labels = np.asarray(labels)[kept]
    made = generator.scanpaths(scale, labels, CHAIN_S, np.random.default_rng(SEED))
    data = landing_levels([segments[k] for k in kept])
    traits = generator.traits
    offset = additive_fit(labels, data, traits) - additive_fit(labels, landing_levels(list(made)), traits)
    return np.round(offset, 4).tolist()


def mean_fixation_s(frames: np.ndarray) -> float:
    """Mean duration (s) of the fixations the detector finds in (T, 4) animation-view frames; NaN without one."""
    landing, leaving = fixation_spans(frames)
    return float(np.mean(leaving - landing) / RATE_HZ) if len(landing) else float("nan")


def calibrate_durations(
    network: Callable[[list | None], NumpyEventMDN], fit: EventModelFit, labels: np.ndarray, targets_s: np.ndarray
) -> list[float]:
    """The duration level offset ((1 + 3 traits) log-duration terms, rounded to 1e-4) with which the network
    that ``network(offset)`` builds renders tracks for ``labels`` whose detected fixations last, in mean, as
    ``targets_s`` (s, one per label: the training segments' mean_fixation_s; NaN ones left out)."""
    kept = np.flatnonzero(np.isfinite(targets_s))
    labels = np.asarray(labels)[kept]
    offset = None
    for _ in range(DURATION_ROUNDS):
        generator = network(offset)
        made = [mean_fixation_s(frames) for frames in rendered_tracks(generator, fit, labels)]
        made = np.log(np.nan_to_num(np.array(made), nan=CHAIN_S))
        gap = additive_fit(labels, np.log(np.asarray(targets_s)[kept]), generator.traits) - additive_fit(
            labels, made, generator.traits
        )
        offset = (gap if offset is None else np.array(offset) + gap).round(4).tolist()
    return offset


def blink_shift_share(tracks: list[np.ndarray]) -> float:
    """Share of the whole blinks of (T, 4) tracks (x, y, pupil, blink) whose gaze moves by more than
    ``COUPLED_SHIFT_DEG`` from the frame before the blink to the frame after it; NaN without a blink."""
    shifts = []
    for frames in tracks:
        yaw, pitch = device_to_angles(frames[:, 0], frames[:, 1])
        starts, stops = runs(frames[:, 3] > 0.5)
        whole = (starts > 0) & (stops < len(frames))
        before, after = starts[whole] - 1, stops[whole]
        shifts += np.hypot(yaw[after] - yaw[before], pitch[after] - pitch[before]).tolist()
    return float(np.mean(np.array(shifts) > COUPLED_SHIFT_DEG)) if shifts else float("nan")


def _rendered(generator: NumpyEventMDN, fit: EventModelFit, labels: np.ndarray, probability: float) -> list[np.ndarray]:
    """rendered_tracks with the blink-coupling probability of ``fit`` set to ``probability``."""
    motion = replace(fit.motion, blink_coupling=replace(fit.motion.blink_coupling, probability=probability))
    return rendered_tracks(generator, replace(fit, motion=motion), labels)


def _bisect(measure, low, high, target):
    """Where the rising ``measure`` reaches ``target`` in [low, high] (scalars, or arrays bisected element by
    element, each element of the measure rising with its own), after ``ROUNDS`` halvings, rounded to 0.001;
    ``high`` where it falls short even there."""
    low, high = np.array(low, dtype=float), np.array(high, dtype=float)
    short = measure(high) <= target
    top = high.copy()
    for _ in range(ROUNDS):
        middle = (low + high) / 2
        wide = measure(middle) > target
        high, low = np.where(wide, middle, high), np.where(wide, low, middle)
    return np.where(short, top, np.round((low + high) / 2, 3))


def calibrate_coupling(generator: NumpyEventMDN, fit: EventModelFit, labels: np.ndarray, target: float) -> float:
    """The blink-coupling probability at which ``generator`` with the rest of its checkpoint, ``fit``, renders
    tracks for ``labels`` with the ``target`` blink_shift_share; 1 if even 1 gives less."""

    def share(probability: float) -> float:
        return blink_shift_share(_rendered(generator, fit, labels, probability))

    return float(_bisect(share, 0.0, 1.0, target))
