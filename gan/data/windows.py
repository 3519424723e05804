"""Training windows from the Hoppe et al. 2018 data set.

Each participant's recording is cleaned by gazeexport.core.hoppe (blink-aware: 50-500 ms Blink
runs are blinks, x/y/pupil interpolated across them and across losses). Windows of
``length`` samples (rows, 60 Hz) every ``stride`` rows are kept when they hold no loss
longer than a span rule's ``max_bridged_s`` (default ``MAX_BRIDGED_S``: short tracker dropouts stay
bridged, longer ones exclude the window; ``WELL_TRACKED`` = 0: no loss at all, only the 50-500 ms
blinks bridged), or, with ``strict=True``, the seed paper's filter: no raw sample with gaze outside
[0, 1] or a zero pupil.

Features per frame: x, y (device space), pupil (mm), blink (0/1); the paper model sees them
through gan.paper.normaliser.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.core.hoppe import participant_folder, read_participant
from gazeexport.core.rates import RATE_HZ
from gazeexport.core.runs import runs

from .labels import JOINT, Conditioning, file_bins_to_ocean, joint_class

MAX_BRIDGED_S = 0.2
WELL_TRACKED = 0.0  # the span rule of well-tracked data: a loss of any length ends a span


@dataclass
class Recording:
    participant: int
    bins: tuple[int, ...]  # O, C, E, A, N bins 0..2
    features: np.ndarray  # (N, 4) x, y, pupil_mm, blink
    excluded: np.ndarray  # (N,) bool: a sample of a loss longer than MAX_BRIDGED_S (a window holding one is dropped)
    strict_excluded: np.ndarray  # (N,) bool: the paper's filter
    lost: np.ndarray  # (N,) bool: a sample of a tracker loss bridged by interpolation (not a blink)

    def excluded_by(self, max_bridged_s: float) -> np.ndarray:
        """(N,) bool: the samples of losses longer than ``max_bridged_s`` (0: every lost sample)."""
        return long_losses(self.lost, max_bridged_s)


def long_losses(lost: np.ndarray, max_bridged_s: float) -> np.ndarray:
    """(N,) bool: the samples of the runs of ``lost`` longer than ``max_bridged_s`` seconds at 60 Hz."""
    result = np.zeros(len(lost), bool)
    for first, stop in zip(*runs(lost)):
        if stop - first > max_bridged_s * RATE_HZ:
            result[first:stop] = True
    return result


@dataclass
class DataSummary:
    used: list[int] = field(default_factory=list)
    skipped: dict[int, str] = field(default_factory=dict)
    windows: int = 0

    def lines(self) -> list[str]:
        result = [f"used {len(self.used)} participants: {', '.join(map(str, self.used))}"]
        result += [f"skipped participant {p}: {reason}" for p, reason in self.skipped.items()]
        return result


def read_bins(root: Path) -> dict[int, tuple[int, ...]]:
    """participant -> O, C, E, A, N bins from info/binned_personality.csv."""
    path = Path(root) / "info" / "binned_personality.csv"
    if not path.is_file():
        raise InputError(f"{path} is missing")
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {int(row[0]): file_bins_to_ocean(row[1:6]) for row in rows}


def load_recordings(root: Path) -> tuple[list[Recording], DataSummary]:
    """Every usable participant's cleaned recording; the summary says who was skipped and why."""
    root = Path(root)
    if not (root / "data").is_dir():
        raise InputError(f"{root} is not a Hoppe data set folder (it has no data/ folder)")
    bins = read_bins(root)
    summary, recordings = DataSummary(), []
    for folder in sorted((root / "data").glob("Participant[0-9][0-9]")):
        participant = int(folder.name[-2:])
        if participant not in bins:
            summary.skipped[participant] = "no personality bins in info/binned_personality.csv"
            continue
        try:
            participant_folder(root, participant)
        except InputError as error:  # files missing from this copy: skip and say so
            summary.skipped[participant] = str(error)
            continue
        track, report = read_participant(root, participant)  # broken files (e.g. unequal rows) are an error
        features = track.frames()
        long_loss = long_losses(report.lost, MAX_BRIDGED_S)
        recordings.append(
            Recording(participant, bins[participant], features, long_loss, report.strict_invalid, report.lost)
        )
        summary.used.append(participant)
    if not recordings:
        raise InputError(f"no usable participant in {root}")
    return recordings, summary


def make_windows(
    recordings: list[Recording],
    length: int = 300,
    stride: int = 60,
    strict: bool = False,
    max_bridged_s: float = MAX_BRIDGED_S,
):
    """(W, length, 4) raw feature windows, (W, 5) bins and (W,) participant of each window; a window
    holds no loss longer than ``max_bridged_s`` (or, ``strict``, passes the paper's filter)."""
    windows, bins, owners = [], [], []
    for recording in recordings:
        excluded = recording.strict_excluded if strict else recording.excluded_by(max_bridged_s)
        bad = np.concatenate([[0], np.cumsum(excluded)])
        for start in range(0, len(recording.features) - length + 1, stride):
            if bad[start + length] == bad[start]:
                windows.append(recording.features[start : start + length])
                bins.append(recording.bins)
                owners.append(recording.participant)
    if not windows:
        raise InputError("no window passes the filter")
    return np.stack(windows).astype(np.float32), np.array(bins, np.int64), np.array(owners)


def labels_for(bins: np.ndarray, conditioning: Conditioning) -> np.ndarray:
    """Class labels of (N, 5) bins for a conditioning: joint -> the joint class 0..242; a trait -> its bin 0..2."""
    if conditioning.is_joint:
        return np.array([joint_class(tuple(b)) for b in bins])
    return bins[:, conditioning.trait]


def class_windows(bins: np.ndarray) -> dict[str, int]:
    """Training windows per joint class (what a partial OCEAN code draws from)."""
    classes_, counts = np.unique(labels_for(bins, JOINT), return_counts=True)
    return {str(int(c)): int(n) for c, n in zip(classes_, counts)}
