"""GazeTrack and its CSV: exact round trip, and one clear error for each kind of bad input."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gazeexport.core.errors import InputError
from gazeexport.core.track import CSV_COLUMNS, read_track_csv, track_csv_bytes
from helpers.tracks import focus_track, head_track, synthetic_track


def test_csv_round_trip_is_exact(tmp_path: Path):
    track = synthetic_track()
    path = tmp_path / "t.csv"
    path.write_bytes(track_csv_bytes(track))
    back = read_track_csv(path)
    assert path.read_text().splitlines()[0] == "time,x,y,pupil_mm,blink"
    for name in CSV_COLUMNS:
        np.testing.assert_array_equal(getattr(back, name), getattr(track, name))


@pytest.mark.parametrize(
    "make", [head_track, focus_track, lambda: replace(head_track(), focus_m=focus_track().focus_m)]
)
def test_the_optional_columns_round_trip_exactly(tmp_path: Path, make):
    track = make()
    path = tmp_path / "t.csv"
    path.write_bytes(track_csv_bytes(track))
    back = read_track_csv(path)
    assert path.read_text().splitlines()[0] == ",".join(track.columns)
    for name in track.columns:
        np.testing.assert_array_equal(getattr(back, name), getattr(track, name))


def test_columns_may_come_in_any_order(tmp_path: Path):
    path = tmp_path / "t.csv"
    path.write_text("blink,pupil_mm,y,x,time\n0,3,0.25,0.75,0\n1,4,0.5,0.5,0.1\n")
    track = read_track_csv(path)
    assert track.x.tolist() == [0.75, 0.5] and track.blink.tolist() == [0, 1]


@pytest.mark.parametrize(
    "text, expected",
    [
        ("time,x,y,blink\n0,0.5,0.5,0\n1,0.5,0.5,0\n", "lacks column(s) pupil_mm"),
        ("time,x,y,pupil_mm,blink\n0,0.5,nan,3,0\n1,0.5,0.5,3,0\n", "non-finite value at row 1"),
        ("time,x,y,pupil_mm,blink\n0,0.5,0.5,3,0\n0,0.5,0.5,3,0\n", "time must increase strictly; row 2"),
        ("time,x,y,pupil_mm,blink\n0,1.5,0.5,3,0\n1,0.5,0.5,3,0\n", "'x' is 1.5 at row 1; allowed is 0 to 1"),
        ("time,x,y,pupil_mm,blink\n0,0.5,0.5,30,0\n1,0.5,0.5,3,0\n", "'pupil_mm' is 30 at row 1"),
        ("time,x,y,pupil_mm,blink\n0,0.5,0.5,3,0.5\n1,0.5,0.5,3,0\n", "'blink' is 0.5 at row 1; allowed is 0 or 1"),
        ("time,x,y,pupil_mm,blink\n0,0.5,0.5,3\n", "line 2 is not 5 numbers"),
        ("time,x,y,pupil_mm,blink,focus_m\n0,0.5,0.5,3,0,0.01\n1,0.5,0.5,3,0,1\n", "'focus_m' is 0.01 at row 1"),
        ("time,x,y,pupil_mm,blink\n", "track is empty"),
        ("", "is empty"),
    ],
)
def test_bad_csv_names_the_problem(tmp_path: Path, text: str, expected: str):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(InputError, match=None) as error:
        read_track_csv(path)
    assert expected in str(error.value)
    assert "\n" not in str(error.value)
