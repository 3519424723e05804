"""Hostile input to the track reader and the commands' options: one line and exit status 2, or a
correct result; never a traceback, a hang or a half-written file.

Properties (hypothesis, the budget set in conftest.py) throw arbitrary bytes and CSV-like text at
the reader; the corpus below holds every case the fuzz campaign of issue 12 found.
"""

import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given
from hypothesis import strategies as st

from gazeexport.cli import main
from gazeexport.core.errors import InputError
from gazeexport.core.limits import MAX_TRACK_S
from gazeexport.core.track import CSV_COLUMNS, GazeTrack, read_track_csv, track_csv_bytes
from helpers.tracks import write_track_csv


def read_or_refuse(tmp_path: Path, data: bytes):
    """The track of ``data`` as a CSV file, or the one-line message it is refused with."""
    path = tmp_path / "fuzzed.csv"
    path.write_bytes(data)
    try:
        track = read_track_csv(path)
    except InputError as error:
        assert "\n" not in str(error)
        event("refused in one line")  # counted by --hypothesis-show-statistics
        return str(error)
    event("read")
    return track


@given(data=st.binary(max_size=400))
def test_any_bytes_are_read_or_refused_in_one_line(tmp_path_factory, data):
    read_or_refuse(tmp_path_factory.mktemp("bytes"), data)


FIELDS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**30), 10**30).map(str),
    st.sampled_from(["", " ", '"0.5"', "nan", "-inf", "1e400", "0x10", "١", "\ufeff", '"', "1,2", "1" * 400]),
)
LINES = st.lists(FIELDS, min_size=0, max_size=7).map(",".join)


@given(
    header=st.permutations(list(CSV_COLUMNS) + ["extra"]).map(",".join),
    lines=st.lists(LINES, max_size=12),
    bom=st.booleans(),
    ending=st.sampled_from(["\n", "\r\n", "\n\n\n"]),
)
def test_csv_like_text_is_read_or_refused_in_one_line(tmp_path_factory, header, lines, bom, ending):
    text = ("\ufeff" if bom else "") + "\n".join([header, *lines]) + ending
    result = read_or_refuse(tmp_path_factory.mktemp("text"), text.encode("utf-8"))
    if isinstance(result, GazeTrack):
        assert all(np.all(np.isfinite(getattr(result, name))) for name in CSV_COLUMNS)


unit = st.floats(0.0, 1.0)


@given(
    steps=st.lists(st.floats(1e-4, 10.0), min_size=1, max_size=50),
    x=st.lists(unit, min_size=51, max_size=51),
    pupil=st.lists(st.floats(1.0, 10.0), min_size=51, max_size=51),
    blink=st.lists(st.integers(0, 1), min_size=51, max_size=51),
)
def test_written_tracks_read_back_exactly(tmp_path_factory, steps, x, pupil, blink):
    n = len(steps) + 1
    track = GazeTrack(np.concatenate([[0.0], np.cumsum(steps)]), x[:n], x[::-1][:n], pupil[:n], blink[:n])
    path = tmp_path_factory.mktemp("round") / "t.csv"
    path.write_bytes(track_csv_bytes(track))
    again = read_track_csv(path)
    for name in CSV_COLUMNS:
        np.testing.assert_array_equal(getattr(again, name), getattr(track, name))


def test_a_million_rows_are_read():
    """Bounded memory and time: the reader parses with numpy's C parser (a million rows in a few
    seconds here; the old csv-module reader took over a minute for ten million)."""
    rows = 1_000_000
    text = "time,x,y,pupil_mm,blink\n" + "".join(f"{k / 240!r},0.5,0.5,3.0,0\n" for k in range(rows))
    folder = Path(os.environ.get("TMPDIR", "/tmp"))
    path = folder / f"gazeexport-million-{os.getpid()}.csv"
    try:
        path.write_text(text)
        track = read_track_csv(path)
    finally:
        path.unlink(missing_ok=True)
    assert len(track) == rows and track.time[-1] == (rows - 1) / 240


def run(capsys, *args: str) -> tuple[int, str]:
    status = main(list(args))
    return status, capsys.readouterr().err


def csv_file(folder: Path, name: str, text: str) -> str:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return str(path)


GOOD = "time,x,y,pupil_mm,blink\n0,0.5,0.5,3,0\n0.1,0.5,0.5,3,1\n"
CORPUS = {  # name -> (arguments after the command, with {tmp} and {track}; the message's key words)
    "time span of 1e300 s": (["export", "{span}", "-o", "{tmp}/a.glb"], "at most 7200 s"),
    "fps 100000": (["export", "{track}", "--fps", "100000", "-o", "{tmp}/a.glb"], "fps must be 1 to 240"),
    "fps inf": (["export", "{track}", "--fps", "inf", "-o", "{tmp}/a.glb"], "fps must be 1 to 240"),
    "fps nan": (["export", "{track}", "--fps", "nan", "-o", "{tmp}/a.glb"], "fps must be 1 to 240"),
    "sample fps 1e6": (["sample", "--ocean", "HMLHL", "--fps", "1e6", "-o", "{tmp}/a.glb"], "fps must be 1 to 240"),
    "focus inf": (["export", "{track}", "--focus-distance", "inf", "-o", "{tmp}/a.glb"], "focus distance must be"),
    "focus nan": (["export", "{track}", "--focus-distance", "nan", "-o", "{tmp}/a.glb"], "focus distance must be"),
    "FIFO as the track": (["export", "{fifo}", "-o", "{tmp}/a.glb"], "not a regular file"),
    "/dev/urandom as the track": (["export", "/dev/urandom", "-o", "{tmp}/a.glb"], "not a regular file"),
    "/dev/zero as the track": (["export", "/dev/zero", "-o", "{tmp}/a.glb"], "not a regular file"),
    "folder as the track": (["export", "{tmp}", "-o", "{tmp}/a.glb"], "is a directory"),
    "field of 200000 characters": (["export", "{long_field}", "-o", "{tmp}/a.glb"], "non-finite value"),
    "5000-digit seed": (["sample", "--ocean", "HMLHL", "--seed", "9" * 5000, "-o", "{tmp}/a.glb"], "from 0 to"),
    "output name of 300 bytes": (["export", "{track}", "-o", "{tmp}/" + "a" * 300 + ".glb"], "longer than 255 bytes"),
    "path with a newline": (["export", "{tmp}/a\nb.csv", "-o", "{tmp}/a.glb"], "does not exist"),
    "dangling symlink at -o": (["export", "{track}", "-o", "{dangling}"], "exists; pass --force"),
    "trailing slash on -o": (["export", "{track}", "-o", "{tmp}/new.glb/"], "names a folder"),
    "NaN in the track": (["export", "{nan}", "-o", "{tmp}/a.glb"], "non-finite value"),
}


@pytest.mark.parametrize("case", list(CORPUS))
def test_corpus_case_is_one_line_and_status_2(tmp_path, capsys, case):
    arguments, expected = CORPUS[case]
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    os.mkfifo(inputs / "fifo.csv")
    (inputs / "dangling.glb").symlink_to(tmp_path / "nowhere")
    names = {
        "tmp": str(tmp_path),
        "track": str(write_track_csv(inputs)),
        "fifo": str(inputs / "fifo.csv"),
        "dangling": str(inputs / "dangling.glb"),
        "span": csv_file(inputs, "span.csv", "time,x,y,pupil_mm,blink\n0,0.5,0.5,3,0\n1e300,0.5,0.5,3,1\n"),
        "long_field": csv_file(inputs, "long.csv", GOOD + "0.2," + "1" * 200000 + ",0.5,3,0\n"),
        "nan": csv_file(inputs, "nan.csv", GOOD + "0.2,nan,0.5,3,0\n"),
    }
    before = sorted(p.name for p in tmp_path.iterdir())
    status, err = run(capsys, *[a.format(**names) for a in arguments])
    assert status == 2 and expected in err and err.count("\n") == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written


@pytest.mark.parametrize(
    "text",
    [
        "\ufeff" + GOOD,  # Excel writes a byte-order mark
        GOOD + "\n\n",  # trailing blank lines
        GOOD.replace("\n", "\r\n"),  # Windows line ends
        '"time","x","y","pupil_mm","blink"\n"0","0.5","0.5","3","0"\n"0.1","0.5","0.5","3","1"\n',  # quoted
        "blink,time,pupil_mm,y,x,note\n0,0,3,0.5,0.5,start\n1,0.1,3,0.5,0.5,end\n",  # any order, extra column
    ],
)
def test_csv_dialects_users_write_are_read(tmp_path, text):
    track = read_track_csv(Path(csv_file(tmp_path, "t.csv", text)))
    assert len(track) == 2 and list(track.blink) == [0, 1] and track.x[0] == 0.5


def test_limits_hold_at_the_edge(tmp_path):
    last = MAX_TRACK_S
    ok = read_track_csv(
        Path(csv_file(tmp_path, "edge.csv", f"time,x,y,pupil_mm,blink\n0,0.5,0.5,3,0\n{last!r},0.5,0.5,3,0\n"))
    )
    assert math.isclose(ok.duration, MAX_TRACK_S)
    with pytest.raises(InputError, match="at most 7200 s"):
        read_track_csv(
            Path(csv_file(tmp_path, "over.csv", f"time,x,y,pupil_mm,blink\n0,0.5,0.5,3,0\n{last + 1!r},0.5,0.5,3,0\n"))
        )
