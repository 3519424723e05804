"""The event MDN's landing temperature: its free-running scanpaths spread as the training segments' do.

A mixture density network stopped early on held-out participants is broader than the data: fed its
own draws, its chain wanders further within a few seconds than a person's gaze does (on the shipped
joint model, a median per-5 s spread of the landing points' y of 0.129 against the well-tracked
segments' 0.107, x 0.130 against 0.128). Sampling divides that out: the standard deviations of every
mixture component's x and y are multiplied by a landing temperature per axis, calibrated here after
training and stored in the checkpoint's architecture (``landing_temperature``, gan.event_sampling
applies it).

The measure, on real and sampled events alike (``landing_spread``): a row of fixation events cut into
consecutive ``SPREAD_WINDOW_S`` of fixation time, the standard deviation of the landing x and of the
landing y in each piece of at least ``MIN_EVENTS`` events, and their medians. The sampled side: one
``CHAIN_S`` scanpath per training segment, for that segment's label, from a fixed seed.
The temperature of each axis is found by bisection in [``LOW``, ``HIGH``] (``ROUNDS`` rounds, both axes
at once; each axis's spread rises with its own temperature).
"""

from __future__ import annotations

import numpy as np

SPREAD_WINDOW_S = 5.0
MIN_EVENTS = 3
CHAIN_S = 60.0
LOW, HIGH = 0.3, 1.5
ROUNDS = 10
SEED = 7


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


def calibrate(generator, scale: dict, labels: np.ndarray, target: np.ndarray) -> list[float]:
    """[x, y] landing temperatures with which ``generator`` (gan.event_sampling.NumpyEventMDN) gives
    scanpaths for ``labels`` the ``target`` landing_spread, each rounded to 0.001."""
    low, high = np.full(2, LOW), np.full(2, HIGH)
    for _ in range(ROUNDS):
        middle = (low + high) / 2
        rows = generator.scanpaths(scale, labels, CHAIN_S, np.random.default_rng(SEED), temperature=middle)
        wide = landing_spread(list(rows)) > target
        high, low = np.where(wide, middle, high), np.where(wide, low, middle)
    return np.round((low + high) / 2, 3).tolist()
