"""Look-at targets: where a directed clip's eyes must look, and from when.

CSV: a header ``time,x,y`` (or ``time,yaw_deg,pitch_deg``, or ``time,x_m,y_m,z_m``) and one row per target.
``time`` (s from the clip's start, strictly increasing, from 0) is when the target appears; from then
until the next row's time the eyes hold it. ``x``, ``y`` are the target's direction in the track's device
space (gazeexport.core.gaze: x to the wearer's right, y downward, (0.5, 0.5) straight ahead; [0, 1] each is
the eyes' field of 60 x 46 degrees); ``yaw_deg``, ``pitch_deg`` the same direction as angles (yaw + to the
character's left, pitch + up); ``x_m``, ``y_m``, ``z_m`` a point in the head's rest frame (metres from
midway between the eyes; glTF's axes as the reference head has them: +X the character's left, +Y up, +Z
forward), which sets the direction and how far both eyes converge (``distance_m``). A target beyond the
eyes' field needs the head to turn (``REACH_DEG`` with it). Before the first row's time the eyes look about
freely.
``attention`` is the share of each hold the eyes spend on the target; the rest are glances away.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .csv_table import read_table
from .errors import InputError
from .files import shown
from .gaze import angles_to_device, device_to_angles, directions_to_angles
from .limits import MAX_FOCUS_M, MAX_LOOK_AT_FILE_BYTES, MAX_LOOK_AT_ROWS, MAX_TRACK_S, MIN_FOCUS_M

LOOK_AT_COLUMNS = ("time", "x", "y")
ANGLE_COLUMNS = ("yaw_deg", "pitch_deg")
POINT_COLUMNS = ("x_m", "y_m", "z_m")
REACH_DEG = (80.0, 50.0)
"""Yaw and pitch (deg, either way) a target may have: the eyes' 30 and 23 with a head that turns 50 and 27."""
DEFAULT_ATTENTION = 0.75
"""Share of a hold on target: how much listeners look at the speaker in two-person conversation
(75 %; speakers look at the listener 41 % of the time; Argyle & Ingham 1972)."""


@dataclass(frozen=True, eq=False)
class GazeTargets:
    """Targets in time order: arrays of equal length N >= 1 (module docstring for units); ``distance_m``: how
    far each target is (points only; None: the clip's own focus distance); equal only to itself."""

    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    distance_m: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name in LOOK_AT_COLUMNS:
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=np.float64))
        _check(self.time, self.x, self.y)
        if self.distance_m is not None:
            object.__setattr__(self, "distance_m", np.asarray(self.distance_m, dtype=np.float64))
            _check_distances(self.distance_m, len(self.time))

    def __len__(self) -> int:
        return len(self.time)

    def first_beyond_eyes(self) -> int | None:
        """The first row (0-based) whose target lies outside the eyes' field (device x or y outside [0, 1]),
        which only a turning head reaches; None when every target is within it."""
        beyond = np.flatnonzero((self.x < 0) | (self.x > 1) | (self.y < 0) | (self.y > 1))
        return int(beyond[0]) if len(beyond) else None


@dataclass(frozen=True, eq=False)
class LookAt:
    """A directed clip's targets and the share of each hold spent on its target, in (0, 1]."""

    targets: GazeTargets
    attention: float = DEFAULT_ATTENTION

    def __post_init__(self) -> None:
        if not 0.0 < self.attention <= 1.0:
            raise InputError(
                f"--attention is a share of the time on target, above 0 and at most 1, not {self.attention:g}"
            )


def _check(time: np.ndarray, x: np.ndarray, y: np.ndarray) -> None:
    if len({len(time), len(x), len(y)}) != 1 or time.ndim != 1:
        raise InputError("look-at columns must be 1-D arrays of one common length")
    if not len(time):
        raise InputError("look-at targets are empty: give at least one row")
    for name, values in (("time", time), ("x", x), ("y", y)):
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            raise InputError(f"look-at column {name!r} has a non-finite value at row {bad[0] + 1}")
    if time[0] < 0 or time[-1] > MAX_TRACK_S:
        row = 1 if time[0] < 0 else len(time)
        raise InputError(f"look-at time {time[row - 1]:g} s at row {row} is outside 0 to {MAX_TRACK_S:g} s")
    steps = np.flatnonzero(np.diff(time) <= 0)
    if len(steps):
        raise InputError(f"look-at time must increase strictly; row {steps[0] + 2} does not")
    _check_reach(*device_to_angles(x, y))


def _check_reach(yaw: np.ndarray, pitch: np.ndarray) -> None:
    """InputError for the first target (degrees) that head and eyes cannot reach."""
    for name, angles, reach in (("yaw", yaw, REACH_DEG[0]), ("pitch", pitch, REACH_DEG[1])):
        bad = np.flatnonzero(np.abs(angles) > reach)
        if len(bad):
            row, angle = bad[0] + 1, angles[bad[0]]
            raise InputError(
                f"look-at row {row}'s target has a {name} of {angle:.0f} deg; head and eyes reach {reach:g}"
            )


def _check_distances(distance_m: np.ndarray, count: int) -> None:
    if distance_m.shape != (count,):
        raise InputError("look-at distances must be one per target")
    bad = np.flatnonzero(~((distance_m >= MIN_FOCUS_M) & (distance_m <= MAX_FOCUS_M)))
    if len(bad):
        raise InputError(
            f"look-at row {bad[0] + 1}'s point is {distance_m[bad[0]]:g} m from the eyes; allowed is "
            f"{MIN_FOCUS_M:g} to {MAX_FOCUS_M:g} m"
        )


def point_directions(x_m: np.ndarray, y_m: np.ndarray, z_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(device x, device y, distance m) of points in the head's rest frame (module docstring); InputError for
    one that head and eyes cannot reach (device space holds no direction beyond 90 degrees)."""
    points = np.stack([x_m, y_m, z_m], axis=1)
    distance = np.linalg.norm(points, axis=1)
    yaw, pitch = directions_to_angles(points / np.maximum(distance, 1e-300)[:, None])
    _check_reach(yaw, pitch)
    return (*angles_to_device(yaw, pitch), distance)


def read_look_at_csv(path: Path) -> GazeTargets:
    """Targets from a look-at CSV (module docstring; gazeexport.core.csv_table's rules); InputError names
    what is wrong. At most MAX_LOOK_AT_FILE_BYTES and MAX_LOOK_AT_ROWS are read."""
    note = "(a target every 0.1 s for 2 h and more)"
    limits = (MAX_LOOK_AT_FILE_BYTES, MAX_LOOK_AT_ROWS, note)
    groups = (LOOK_AT_COLUMNS[1:], ANGLE_COLUMNS, POINT_COLUMNS)
    values, present = read_table(path, "look-at file", ("time",), *limits, optional=groups)
    if not present:
        raise InputError(
            f"look-at file {shown(path)} needs columns time,x,y or time,yaw_deg,pitch_deg or time,x_m,y_m,z_m"
        )
    first = values[:, 1 : 1 + len(present[0])].T  # the first of the header's forms, in groups' order
    try:
        if present[0] == ANGLE_COLUMNS:
            return GazeTargets(values[:, 0], *angles_to_device(*first))
        if present[0] == POINT_COLUMNS:
            return GazeTargets(values[:, 0], *point_directions(*first))
        return GazeTargets(values[:, 0], *first)
    except InputError as error:
        raise InputError(f"look-at file {shown(path)}: {error}") from None
