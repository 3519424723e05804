"""Read a recording of the Hoppe et al. 2018 data set (original layout) as a GazeTrack.

Layout: ``DIR/data/ParticipantNN/{gaze_positions,pupil_diameter,events}.csv``, one row per
sample in each, the n-th rows the same instant (see the data set's README).

Blink-aware cleaning: the SMI software labels every pupil loss ``Blink``; runs of ``Blink``
lasting ``BLINK_S`` (50-500 ms) are blinks (blink = 1). Every other sample without valid
gaze (x or y outside [0, 1]) or pupil (both diameters 0, or the mean outside
track.PUPIL_RANGE_MM) is a loss: it and the blinks'
samples get x, y and pupil interpolated linearly from the valid samples around them.
Losses longer than ``REPORT_LOSS_S`` are listed in the report.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import InputError
from .runs import runs
from .track import PUPIL_RANGE_MM, GazeTrack

BLINK_S = (0.05, 0.5)
REPORT_LOSS_S = 0.5
FILES = ("gaze_positions.csv", "pupil_diameter.csv", "events.csv")


@dataclass
class CleaningReport:
    """What cleaning did: counts of samples, blinks and losses, and the long losses (s).

    ``lost``: per sample, True where a loss (not a blink) was bridged by interpolation.
    ``strict_invalid``: per sample, True where the seed paper's strict filter rejects the raw
    sample (gaze outside [0, 1] or a zero pupil in either eye).
    """

    samples: int = 0
    blinks: int = 0
    lost_samples: int = 0
    long_losses: list[tuple[float, float]] = field(default_factory=list)
    lost: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    strict_invalid: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))

    def lines(self) -> list[str]:
        result = [
            f"{self.samples} samples, {self.blinks} blinks, {self.lost_samples} lost samples bridged by interpolation"
        ]
        result += [
            f"bridged a {end - start:.2f} s loss of tracking at {start:.2f}-{end:.2f} s"
            for start, end in self.long_losses
        ]
        return result


def participant_folder(root: Path, participant: int) -> Path:
    """The folder of one participant; InputError if the data set or its files are missing."""
    root = Path(root)
    if not (root / "data").is_dir():
        raise InputError(f"{root} is not a Hoppe data set folder (it has no data/ folder)")
    folder = root / "data" / f"Participant{participant:02d}"
    if not folder.is_dir():
        raise InputError(f"participant {participant} is not in {root / 'data'}")
    missing = [name for name in FILES if not (folder / name).is_file()]
    if missing:
        raise InputError(f"participant {participant} is incomplete in this copy: {', '.join(missing)} missing")
    return folder


def participant_files(root: Path, participant: int) -> tuple[Path, ...]:
    """The files read_participant reads for one participant; InputError as participant_folder."""
    folder = participant_folder(root, participant)
    return tuple(folder / name for name in FILES)


def _load_numbers(path: Path, columns: int) -> np.ndarray:
    try:
        values = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as error:
        raise InputError(f"{path} is not a numeric CSV: {error}") from None
    if values.shape[1] != columns:
        raise InputError(f"{path} has {values.shape[1]} columns, expected {columns}")
    return values


def read_participant(
    root: Path, participant: int, start_s: float = 0.0, duration_s: float | None = None
) -> tuple[GazeTrack, CleaningReport]:
    """The cleaned track of one participant between start_s and start_s + duration_s (recording time)."""
    folder = participant_folder(root, participant)
    gaze = _load_numbers(folder / "gaze_positions.csv", 3)
    pupil = _load_numbers(folder / "pupil_diameter.csv", 3)
    events = np.array((folder / "events.csv").read_text(encoding="utf-8").split()[2:])  # header "event strings"
    if not len(gaze) == len(pupil) == len(events):
        raise InputError(
            f"participant {participant} is incomplete: its files have {len(gaze)}, {len(pupil)} and {len(events)} rows"
        )
    time = gaze[:, 0]
    end_s = np.inf if duration_s is None else start_s + duration_s
    if start_s < 0 or start_s >= time[-1]:
        raise InputError(
            f"start {start_s:g} s is outside participant {participant}'s recording (0 to {time[-1]:.1f} s)"
        )
    keep = (time >= start_s) & (time <= end_s)
    return clean(time[keep], gaze[keep, 1], gaze[keep, 2], pupil[keep, 1:], events[keep])


def clean(time, x, y, pupils_mm, events) -> tuple[GazeTrack, CleaningReport]:
    """Blink-aware cleaning (module docstring) of raw samples; pupils_mm is (N, 2), 0 = not found."""
    found = pupils_mm > 0
    pupil = np.where(found.any(axis=1), np.sum(pupils_mm * found, axis=1) / np.maximum(found.sum(axis=1), 1), 0.0)
    low, high = PUPIL_RANGE_MM
    in_range = (x >= 0) & (x <= 1) & (y >= 0) & (y <= 1)
    valid = in_range & (pupil >= low) & (pupil <= high)
    blink = np.zeros(len(time), np.uint8)
    report = CleaningReport(samples=len(time), strict_invalid=~in_range | (pupils_mm == 0).any(axis=1))
    for first, stop in zip(*runs(events == "Blink")):
        length = time[min(stop, len(time) - 1)] - time[first]
        if BLINK_S[0] <= length <= BLINK_S[1]:
            blink[first:stop] = 1
            valid[first:stop] = False
            report.blinks += 1
    if valid.sum() < 2:
        raise InputError("the recording has fewer than two valid samples in the requested time range")
    report.lost = ~valid & (blink == 0)
    for first, stop in zip(*runs(report.lost)):
        report.lost_samples += stop - first
        start_t, end_t = time[first], time[min(stop, len(time) - 1)]
        if end_t - start_t > REPORT_LOSS_S:
            report.long_losses.append((float(start_t), float(end_t)))
    fill = lambda values: np.interp(time, time[valid], values[valid])  # noqa: E731
    return GazeTrack(time, fill(x), fill(y), fill(pupil), blink), report
