"""GazeTrack: recorded or sampled eye behaviour over time, and its CSV exchange format.

Conventions (the data set's; docs/formats.md, "The track CSV"):
- ``time``: seconds, strictly increasing.
- ``x``, ``y``: gaze in device space, [0, 1] each; x grows to the wearer's right, y grows
  downward (image rows); (0.5, 0.5) is straight ahead.
- ``pupil_mm``: pupil diameter in millimetres.
- ``blink``: 1 while the eyelids are closed (a blink), else 0.
- ``head_yaw_deg``, ``head_pitch_deg`` (optional, both or neither): the head's turn from its rest
  (degrees; yaw + toward the character's left, pitch + up, gazeexport.core.gaze's conventions); the eyes'
  x, y are then relative to the turned head. Without them the head stays at rest.
- ``focus_m`` (optional): how far (metres, from midway between the eyes) both eyes converge; without it
  they converge at the animation's one focus distance (``--focus-distance``).

CSV: a header ``time,x,y,pupil_mm,blink`` (then ``head_yaw_deg,head_pitch_deg`` when the head turns, then
``focus_m`` when the focus moves) and one row per sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .csv_table import read_table
from .errors import InputError
from .files import shown
from .limits import MAX_FOCUS_M, MAX_FPS, MAX_TRACK_FILE_BYTES, MAX_TRACK_ROWS, MAX_TRACK_S, MIN_FOCUS_M

CSV_COLUMNS = ("time", "x", "y", "pupil_mm", "blink")
HEAD_COLUMNS = ("head_yaw_deg", "head_pitch_deg")
FOCUS_COLUMN = "focus_m"
HEAD_RANGE_DEG = (90.0, 60.0)
"""How far (deg, yaw and pitch either way) a head can turn on the neck; a track beyond it is rejected."""
PUPIL_RANGE_MM = (1.0, 10.0)
"""Diameters a human pupil can take; a track outside it is rejected as bad input."""


@dataclass(frozen=True)
class GazeTrack:
    """One eye-behaviour track; arrays of equal length N (see the module docstring for units)."""

    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    pupil_mm: np.ndarray
    blink: np.ndarray
    head_yaw_deg: np.ndarray | None = None
    head_pitch_deg: np.ndarray | None = None
    focus_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        if (self.head_yaw_deg is None) != (self.head_pitch_deg is None):
            raise InputError("a track's head needs both head_yaw_deg and head_pitch_deg, or neither")
        names = self.columns
        arrays = {name: np.asarray(getattr(self, name), dtype=np.float64) for name in names}
        arrays["blink"] = arrays["blink"].astype(np.uint8) if _is_binary(arrays["blink"]) else arrays["blink"]
        for name, values in arrays.items():
            object.__setattr__(self, name, values)
        _check(arrays)

    @property
    def columns(self) -> tuple[str, ...]:
        """The track's columns, in the CSV's order."""
        return (
            CSV_COLUMNS
            + (HEAD_COLUMNS if self.has_head else ())
            + ((FOCUS_COLUMN,) if self.focus_m is not None else ())
        )

    @property
    def has_head(self) -> bool:
        """Whether the track turns the head (head_yaw_deg and head_pitch_deg are set)."""
        return self.head_yaw_deg is not None

    def __len__(self) -> int:
        return len(self.time)

    @property
    def duration(self) -> float:
        """Seconds from the first to the last sample."""
        return float(self.time[-1] - self.time[0])

    def frames(self) -> np.ndarray:
        """(N, 4) float64 x, y, pupil_mm, blink: the channels gan/ works on, one row per sample."""
        return np.stack([self.x, self.y, self.pupil_mm, self.blink], axis=1).astype(np.float64)


def _is_binary(values: np.ndarray) -> bool:
    return bool(np.all((values == 0) | (values == 1)))


def _check(arrays: dict[str, np.ndarray]) -> None:
    lengths = {len(values) for values in arrays.values()}
    if any(values.ndim != 1 for values in arrays.values()) or len(lengths) != 1:
        raise InputError("track columns must be 1-D arrays of one common length")
    if lengths == {0}:
        raise InputError("track is empty: it needs at least two samples")
    if lengths == {1}:
        raise InputError("track has one sample: it needs at least two")
    for name, values in arrays.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            raise InputError(f"track column {name!r} has a non-finite value at row {bad[0] + 1}")
    span = arrays["time"][-1] - arrays["time"][0]
    if not span <= MAX_TRACK_S:
        raise InputError(
            f"track lasts {span:g} s; at most {MAX_TRACK_S:g} s ({MAX_TRACK_S / 3600:g} h) are animated: split it"
        )
    steps = np.diff(arrays["time"])
    if np.any(steps <= 0):
        row = int(np.flatnonzero(steps <= 0)[0]) + 2
        raise InputError(f"track time must increase strictly; row {row} does not")
    bounds = [
        ("x", (0.0, 1.0)),
        ("y", (0.0, 1.0)),
        ("pupil_mm", PUPIL_RANGE_MM),
        (FOCUS_COLUMN, (MIN_FOCUS_M, MAX_FOCUS_M)),
    ]
    bounds += [(name, (-limit, limit)) for name, limit in zip(HEAD_COLUMNS, HEAD_RANGE_DEG) if name in arrays]
    for name, (low, high) in bounds:
        if name not in arrays:
            continue
        values = arrays[name]
        bad = np.flatnonzero((values < low) | (values > high))
        if len(bad):
            row = bad[0]
            raise InputError(
                f"track column {name!r} is {values[row]:g} at row {row + 1}; allowed is {low:g} to {high:g}"
            )
    if not _is_binary(arrays["blink"]):
        row = int(np.flatnonzero((arrays["blink"] != 0) & (arrays["blink"] != 1))[0])
        raise InputError(f"track column 'blink' is {arrays['blink'][row]:g} at row {row + 1}; allowed is 0 or 1")


def read_track_csv(path: Path) -> GazeTrack:
    """Read a track CSV (header ``time,x,y,pupil_mm,blink``, the head's columns when it has both, and
    ``focus_m`` when it has it; gazeexport.core.csv_table's rules);
    InputError names what is wrong. At most MAX_TRACK_FILE_BYTES and MAX_TRACK_ROWS are read."""
    note = f"({MAX_TRACK_S / 3600:g} h at {MAX_FPS:g} Hz)"
    limits = (MAX_TRACK_FILE_BYTES, MAX_TRACK_ROWS, note)
    values, present = read_table(path, "track file", CSV_COLUMNS, *limits, (HEAD_COLUMNS, (FOCUS_COLUMN,)))
    columns = iter(values.T[len(CSV_COLUMNS) :])
    head = (next(columns), next(columns)) if HEAD_COLUMNS in present else (None, None)
    focus = next(columns) if (FOCUS_COLUMN,) in present else None
    try:
        return GazeTrack(*values.T[: len(CSV_COLUMNS)], *head, focus)
    except InputError as error:
        raise InputError(f"track file {shown(path)}: {error}") from None


def track_csv_bytes(track: GazeTrack) -> bytes:
    """The track as CSV text; floats written with repr precision so a round trip is exact."""
    lines = [",".join(track.columns)]
    columns = (track.time, track.x, track.y, track.pupil_mm)
    for t, x, y, pupil, blink in zip(*(column.tolist() for column in columns), track.blink.tolist()):
        lines.append(f"{t!r},{x!r},{y!r},{pupil!r},{int(blink)}")
    if track.has_head:
        heads = zip(track.head_yaw_deg.tolist(), track.head_pitch_deg.tolist())
        lines[1:] = [f"{line},{yaw!r},{pitch!r}" for line, (yaw, pitch) in zip(lines[1:], heads)]
    if track.focus_m is not None:
        lines[1:] = [f"{line},{focus!r}" for line, focus in zip(lines[1:], track.focus_m.tolist())]
    return ("\n".join(lines) + "\n").encode("ascii")
