"""A simple event detector for windows: saccades, fixations and blinks (velocity threshold, I-VT).

Input: (W, T, 4) raw windows at 60 Hz (x, y device space, pupil mm, blink 0/1). Gaze is
turned into head-space directions by gazeexport.core.gaze (the SMI glasses' 60 x 46 degree field
of view); ``filtered=True`` first applies the animation's default filter (gazeexport.core.filter),
so the events are those of what a character's eyes would do.

Rules, per window:
- speed of step k (frame k to k + 1): the angle between the two gaze directions x 60 Hz, deg/s;
- a saccade is a maximal run of steps faster than ``SACCADE_DEG_S``; it starts at the frame
  before its first fast step and ends at the frame after its last; amplitude = the angle
  between the gaze at those two frames (degrees);
- a fixation is the stretch between two saccades; duration = (next start - this end) / 60 s;
- a blink is a run of blink = 1 frames; duration = frames / 60 s; the inter-blink interval is
  onset to onset of consecutive blinks in the same window (s).
Events cut by the window's edges are not counted (their extent is unknown), nor saccades and
fixations that touch a blink frame or its neighbours (gaze there is interpolated by the
cleaning or meaningless). Windows are 5 s long, so intervals and fixations longer than a
window are never seen, for real and synthetic windows alike.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gazeexport.core.filter import filter_gaze
from gazeexport.core.gaze import angles_to_directions, device_to_angles
from gazeexport.core.rates import RATE_HZ
from gazeexport.core.runs import runs

SACCADE_DEG_S = 100.0
MEASURES = {  # name -> unit, in the order the report lists them
    "saccade_amplitude": "deg",
    "fixation_duration": "s",
    "blink_duration": "s",
    "blink_interval": "s",
}


@dataclass
class Spans:
    """Events as (window, first frame, end frame) index arrays; what the end means is per kind (module docstring)."""

    window: np.ndarray
    first: np.ndarray
    end: np.ndarray

    def __len__(self) -> int:
        return len(self.window)

    def select(self, keep: np.ndarray) -> Spans:
        return Spans(self.window[keep], self.first[keep], self.end[keep])


@dataclass
class Events:
    """Saccades (first = last frame before, end = landing frame), fixations (landing frame to
    next start frame) and blinks (first flagged frame, end = one past the last), with the
    gaze directions they were measured on."""

    saccades: Spans
    fixations: Spans
    blinks: Spans
    directions: np.ndarray  # (W, T, 3) unit gaze directions (head space)

    def measures(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Per MEASURES name: (samples, window index of each): saccade amplitudes (deg), durations and intervals (s)."""
        frames = self.directions.shape[1]
        s, f, b = self.saccades, self.fixations, self.blinks
        a, z = self.directions[s.window, s.first], self.directions[s.window, s.end]
        amplitude = np.degrees(np.arccos(np.clip(np.sum(a * z, axis=-1), -1, 1)))
        whole = (b.first > 0) & (b.end < frames)
        onset = b.select(b.first > 0)
        same = onset.window[1:] == onset.window[:-1]
        return {
            "saccade_amplitude": (amplitude, s.window),
            "fixation_duration": ((f.end - f.first) / RATE_HZ, f.window),
            "blink_duration": ((b.end - b.first)[whole] / RATE_HZ, b.window[whole]),
            "blink_interval": ((onset.first[1:] - onset.first[:-1])[same] / RATE_HZ, onset.window[1:][same]),
        }


def row_runs(mask: np.ndarray) -> Spans:
    """Runs of True along each row of a (W, N) mask: window, first index, one past the last."""
    padded = np.pad(np.asarray(mask, bool), ((0, 0), (1, 1)))
    starts, stops = runs(padded.ravel())
    width = padded.shape[1]
    return Spans(starts // width, starts % width - 1, stops % width - 1)


def gaze_directions(windows: np.ndarray, filtered: bool = False) -> np.ndarray:
    """(W, T, 3) head-space gaze directions of raw windows, optionally after the animation's filter."""
    yaw, pitch = device_to_angles(windows[..., 0].astype(np.float64), windows[..., 1].astype(np.float64))
    if filtered:
        pairs = [filter_gaze(y, p, RATE_HZ) for y, p in zip(yaw, pitch)]
        yaw, pitch = np.array([pair[0] for pair in pairs]), np.array([pair[1] for pair in pairs])
    return angles_to_directions(yaw, pitch)


def step_speed(directions: np.ndarray) -> np.ndarray:
    """(W, T - 1) angular speed (deg/s) between consecutive frames."""
    dots = np.sum(directions[:, 1:] * directions[:, :-1], axis=-1)
    return np.degrees(np.arccos(np.clip(dots, -1, 1))) * RATE_HZ


def detect(windows: np.ndarray, filtered: bool = False, threshold_deg_s: float = SACCADE_DEG_S) -> Events:
    """Saccades, fixations and blinks of (W, T, 4) raw windows (rules in the module docstring)."""
    directions = gaze_directions(windows, filtered)
    frames = windows.shape[1]
    blink = windows[..., 3] > 0.5
    near_blink = blink.copy()
    near_blink[:, 1:] |= blink[:, :-1]
    near_blink[:, :-1] |= blink[:, 1:]
    touched = np.concatenate([np.zeros((len(windows), 1), int), np.cumsum(near_blink, axis=1)], axis=1)

    def clear(spans: Spans) -> np.ndarray:  # no blink-affected frame in first..end, inclusive
        return touched[spans.window, spans.end + 1] == touched[spans.window, spans.first]

    fast = row_runs(step_speed(directions) > threshold_deg_s)  # step indices: first step, one past the last
    saccades = Spans(fast.window, fast.first, fast.end)  # frames: the one before the first step, the landing frame
    saccades = saccades.select((saccades.first > 0) & (saccades.end < frames - 1))
    saccades = saccades.select(clear(saccades))
    # fixations: from a saccade's landing frame to the next saccade's start frame in the same window
    follows = fast.window[1:] == fast.window[:-1]
    fixations = Spans(fast.window[1:][follows], fast.end[:-1][follows], fast.first[1:][follows])
    fixations = fixations.select(clear(fixations))
    blinks = row_runs(blink)
    return Events(saccades, fixations, blinks, directions)
