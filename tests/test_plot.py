"""Trace plots: `gazeexport plot` of a track CSV or of a clip we wrote, and `sample --plot`."""

import json

import numpy as np
from matplotlib.image import imread

from gazeexport.animation.clip import read_clip
from gazeexport.cli import main
from gazeexport.core.blink import blink_runs
from gazeexport.formats import glb
from helpers.tracks import synthetic_track, write_track_csv


def run(capsys, *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_a_clip_reads_back_as_the_track_it_plays(tmp_path, capsys):
    track_csv = write_track_csv(tmp_path)
    assert run(capsys, "export", str(track_csv), "--no-filter", "-o", str(tmp_path / "clip.glb"))[0] == 0
    track, clip = synthetic_track(), read_clip(tmp_path / "clip.glb")
    np.testing.assert_allclose(clip.time, track.time - track.time[0], atol=1e-6)
    np.testing.assert_allclose(clip.x, track.x, atol=1e-3)  # the eyes converge: their mean is near the gaze
    np.testing.assert_allclose(clip.y, track.y, atol=1e-3)
    np.testing.assert_allclose(clip.pupil_mm, track.pupil_mm, atol=1e-4)  # within the head's 1.5-8 mm
    for first, stop in blink_runs(track.time, track.blink):  # the lids close just before a flag
        inside = (track.time >= first + 0.04) & (track.time <= stop - 0.04)
        assert clip.blink[inside].all()
    assert abs(int(clip.blink.sum()) - int(track.blink.sum())) <= 6 * 2


def test_plot_and_sample_plot_write_a_png(tmp_path, capsys):
    status, out, _ = run(capsys, "plot", str(write_track_csv(tmp_path)), "-o", str(tmp_path / "trace.png"))
    assert status == 0 and "wrote" in out
    image = imread(tmp_path / "trace.png")
    assert image.ndim == 3 and image.shape[0] >= 600 and image.shape[1] >= 1600  # readable as it opens
    status, _, _ = run(
        capsys, "sample", "--ocean", "HMLHL", "--duration", "5s", "--plot", "-o", str(tmp_path / "s.glb")
    )
    assert status == 0 and sorted(p.name for p in tmp_path.glob("s.*")) == ["s.glb", "s.png"]
    assert run(capsys, "plot", str(tmp_path / "s.glb"), "-o", str(tmp_path / "from_clip.png"))[0] == 0
    assert imread(tmp_path / "from_clip.png").shape == image.shape


def test_bad_plot_requests_get_one_line(tmp_path, capsys):
    track_csv = write_track_csv(tmp_path)
    no_eyes = tmp_path / "no_eyes.glb"
    no_eyes.write_bytes(glb.join(json.dumps({"asset": {"version": "2.0"}, "nodes": [{"name": "Head"}]}).encode(), b""))
    cases = [
        (["plot", str(track_csv), "-o", str(tmp_path / "trace.jpg")], "is a .png"),
        (["plot", str(no_eyes), "-o", str(tmp_path / "a.png")], "not a gaze clip"),
        (["plot", str(tmp_path / "missing.csv"), "-o", str(tmp_path / "b.png")], "does not exist"),
    ]
    for arguments, expected in cases:
        status, _, err = run(capsys, *arguments)
        assert status == 2 and expected in err and err.count("\n") == 1, err
    assert not list(tmp_path.glob("*.png")) and not list(tmp_path.glob("*.jpg"))


def test_without_matplotlib_the_error_says_how_to_install_it_from_the_checkout(tmp_path, capsys, monkeypatch):
    import sys
    import tomllib
    from pathlib import Path

    import gan

    monkeypatch.setitem(sys.modules, "gan.figures", None)  # as if matplotlib were not installed
    monkeypatch.delattr(gan, "figures", raising=False)
    status, _, err = run(capsys, "plot", str(write_track_csv(tmp_path)), "-o", str(tmp_path / "trace.png"))
    assert status == 2 and err.count("\n") == 1
    assert "in the gazeexport checkout: .venv/bin/pip install -e '.[plot]'" in err
    pyproject = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert "matplotlib" in " ".join(pyproject["project"]["optional-dependencies"]["plot"])  # the extra it names
    assert not list(tmp_path.glob("*.png"))
