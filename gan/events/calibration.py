"""Calibrating the event MDN through its own samples: landings that spread as the training segments' do,
and blinks that carry gaze shifts as often as theirs.

A mixture density network stopped early on held-out participants is broader than the data: fed its
own draws, its chain wanders further within a few seconds than a person's gaze does (on the shipped
joint model, a median per-5 s spread of the landing points' y of 0.129 against the well-tracked
segments' 0.107, x 0.130 against 0.128). Sampling divides that out: the standard deviations of every
mixture component's x and y are multiplied by a landing temperature per axis, calibrated here after
training and stored in the checkpoint's architecture (``landing_temperature``, gan.events.sampling
applies it).

The measure, on real and sampled events alike (``landing_spread``): a row of fixation events cut into
consecutive ``SPREAD_WINDOW_S`` of fixation time, the standard deviation of the landing x and of the
landing y in each piece of at least ``MIN_EVENTS`` events, and their medians. The sampled side: one
``CHAIN_S`` scanpath per training segment, for that segment's label, from a fixed seed.
The temperature of each axis is found by bisection in [``LOW``, ``HIGH``] (``ROUNDS`` rounds, both axes
at once; each axis's spread rises with its own temperature; ``HIGH`` where even that is too narrow).

The landing level: early stopping on held-out participants leaves the label's effect on where the eyes
land weaker than the data's (the shipped joint model's O-high fixations landed 0.05 lower than the
data's, and per-participant mean heights spread 0.072 against the recordings' 0.106-0.118).
``calibrate_levels`` measures each training segment's duration-weighted mean landing (``landing_levels``,
what a frame average sees) and, from one ``CHAIN_S`` scanpath per segment for its label, the model's;
the difference of their additive fits (gan.events.sampling.additive_fit: an intercept plus one term per
trait and bin) is the checkpoint's ``landing_level_offset``, which sampling adds to every landing of a
label's scanpath after the chain has drawn it (the chain's own context is left as it learned it).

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

import numpy as np
from msgspec.structs import replace

from gazeexport.core.gaze import device_to_angles
from gazeexport.core.runs import runs

from .fits import EventModelFit, EventScale
from .sampling import NumpyEventMDN, additive_fit, track
from .scanpath import COUPLED_SHIFT_DEG, RATE_HZ

SPREAD_WINDOW_S = 5.0
MIN_EVENTS = 3
CHAIN_S = 60.0
LOW, HIGH = 0.3, 1.5
ROUNDS = 10
SEED = 7
COUPLING_TRACKS = 120


def landing_spread(rows: list[np.ndarray]) -> np.ndarray:
    """(2,) median per-piece standard deviation of landing x and y over rows of (n, 3) events (duration s,
    x, y); NaN when no piece has ``MIN_EVENTS`` events."""
    spreads = []
    for events in rows:
        if not len(events):
            continue
        piece = np.floor(np.cumsum(events[:, 0]) / SPREAD_WINDOW_S).astype(int)
        for k in np.unique(piece):
            landed = events[piece == k, 1:3]
            if len(landed) >= MIN_EVENTS:
                spreads.append(landed.std(axis=0))
    return np.median(spreads, axis=0) if spreads else np.full(2, np.nan)


def calibrate(generator: NumpyEventMDN, scale: EventScale, labels: np.ndarray, target: np.ndarray) -> list[float]:
    """[x, y] landing temperatures with which ``generator`` (gan.events.sampling.NumpyEventMDN) gives
    scanpaths for ``labels`` the ``target`` landing_spread, each rounded to 0.001."""

    def spread(temperature: np.ndarray) -> np.ndarray:
        rows = generator.scanpaths(scale, labels, CHAIN_S, np.random.default_rng(SEED), temperature=temperature)
        return landing_spread(list(rows))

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
    """One ``CHAIN_S`` track per label from ``generator`` and ``fit`` with its blink-coupling probability set to
    ``probability`` (fixed seeds)."""
    motion = replace(fit.motion, blink_coupling=replace(fit.motion.blink_coupling, probability=probability))
    trial = replace(fit, motion=motion)
    frames = int(CHAIN_S * RATE_HZ)
    return [track(generator, trial, int(label), frames, SEED + k) for k, label in enumerate(labels)]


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
