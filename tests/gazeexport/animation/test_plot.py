"""Trace plots: `gazeexport plot` of a track CSV or of a clip we wrote (every reference-head format and the
.vrma read back, a character's copy refused in one line), and `sample --plot`."""

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from matplotlib.image import imread

from gazeexport.animation.clip import read_clip
from gazeexport.animation.usd_clip import read_usd_clip
from gazeexport.animation.vrma_clip import read_vrma
from gazeexport.cli import main
from gazeexport.core.blink import blink_runs
from gazeexport.core.errors import InputError
from gazeexport.formats import glb
from helpers.fuzz import CHANGES, mutate
from helpers.glb_files import glb_of, read_glb
from helpers.tools import REPO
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

    import gan.evaluation

    monkeypatch.setitem(sys.modules, "gan.evaluation.figures", None)  # as if matplotlib were not installed
    monkeypatch.delattr(gan.evaluation, "figures", raising=False)
    status, _, err = run(capsys, "plot", str(write_track_csv(tmp_path)), "-o", str(tmp_path / "trace.png"))
    assert status == 2 and err.count("\n") == 1
    assert "in the gazeexport checkout: .venv/bin/pip install -e '.[plot]'" in err
    pyproject = tomllib.loads((REPO / "pyproject.toml").read_text())
    assert "matplotlib" in " ".join(pyproject["project"]["optional-dependencies"]["plot"])  # the extra it names
    assert not list(tmp_path.glob("*.png"))


@pytest.fixture(scope="module")
def reference_clips(tmp_path_factory):
    """A folder with synthetic_track() exported unfiltered to every reference-head format (ref.*), the
    --anim-only layer (anim.usda) and a layer over the reference head's own USD file (over.usda)."""
    folder = tmp_path_factory.mktemp("clips")
    track_csv = write_track_csv(folder)
    formats = "glb,gltf,usda,usdc,usdz,vrma"
    assert main(["export", str(track_csv), "--no-filter", "-o", str(folder / "ref.glb"), "--format", formats]) == 0
    assert main(["export", str(track_csv), "--no-filter", "-o", str(folder / "anim.usda"), "--anim-only"]) == 0
    over = ["--rig", str(folder / "ref.usda"), "-o", str(folder / "over.usda")]
    assert main(["export", str(track_csv), "--no-filter", *over]) == 0
    return folder


@pytest.mark.parametrize("name", ["ref.usda", "ref.usdc", "ref.usdz", "anim.usda", "over.usda"])
def test_a_usd_clip_reads_back_as_its_glb_does(reference_clips, name):
    from gazeexport.retarget.usd_asset import open_stage

    path = reference_clips / name
    usd, glb_clip = read_usd_clip(open_stage(path), path), read_clip(reference_clips / "ref.glb")
    for column in ("time", "x", "y", "pupil_mm"):
        np.testing.assert_allclose(getattr(usd, column), getattr(glb_clip, column), atol=1e-6, err_msg=column)
    np.testing.assert_array_equal(usd.blink, glb_clip.blink)


def test_a_vrma_reads_back_its_gaze_and_blinks(reference_clips, capsys):
    track, vrma, glb_clip = (
        synthetic_track(),
        read_vrma(reference_clips / "ref.vrma"),
        read_clip(reference_clips / "ref.glb"),
    )
    np.testing.assert_allclose(vrma.time, glb_clip.time, atol=1e-6)
    np.testing.assert_allclose(vrma.x, track.x, atol=1e-6)  # the cyclopean gaze, before the eyes converge
    np.testing.assert_allclose(vrma.y, track.y, atol=1e-6)
    np.testing.assert_array_equal(vrma.blink, glb_clip.blink)  # the blink expression is the lids' closure
    status, out, _ = run(capsys, "plot", str(reference_clips / "ref.vrma"), "-o", str(reference_clips / "vrma.png"))
    assert status == 0 and "ref.vrma: a .vrma holds no pupil, so its pupil panel is empty" in out
    assert imread(reference_clips / "vrma.png").shape[:2] == (600, 1600)


@pytest.mark.parametrize("name", ["ref.gltf", "ref.usda", "ref.usdc", "ref.usdz", "anim.usda"])
def test_plot_takes_every_reference_head_file(reference_clips, capsys, name):
    out = reference_clips / f"{name}.png"
    assert run(capsys, "plot", str(reference_clips / name), "-o", str(out))[0] == 0
    assert imread(out).shape[:2] == (600, 1600)


def test_a_characters_copy_is_refused_in_one_line(avatar_files, tmp_path, capsys):
    """A --rig copy turns the character's own joints from their rest pose: plot says so and points at what it
    reads (the .vrma beside a .vrm, the track CSV)."""
    sample = ["sample", "--ocean", "HMLHL", "--duration", "3s"]
    for family, name in (("vrm1", "v1.vrm"), ("vrm0", "v0.vrm"), ("readyplayerme", "rpm.glb"), ("arkit", "ar.glb")):
        assert run(capsys, *sample, "--rig", str(avatar_files[family]), "-o", str(tmp_path / name))[0] == 0
    expected = {
        "v1.vrm": "a VRM character, whose eye bones turn from their rest pose through its lookAt range maps, so plot "
        "cannot read the gaze back from them; plot the .vrma that --rig writes beside its copy, or the track CSV",
        "v0.vrm": "plot the .vrma that --rig writes beside its copy",
        "rpm.glb": "holds 4 animations, and a clip on the reference head one",
        "ar.glb": "holds 4 animations",
    }
    for name, words in expected.items():
        status, _, err = run(capsys, "plot", str(tmp_path / name), "-o", str(tmp_path / f"{name}.png"))
        assert status == 2 and words in err and err.count("\n") == 1 and "Error(" not in err, err
        assert "for a character's copy (--rig), plot the track CSV it was made from" in err or name.endswith(".vrm")
    for vrma in ("v1.vrma", "v0.vrma"):  # what the refusal points at plays
        assert run(capsys, "plot", str(tmp_path / vrma), "-o", str(tmp_path / f"{vrma}.png"))[0] == 0
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["v0.vrma.png", "v1.vrma.png"]


def test_turned_eyes_and_another_characters_usd_layer_are_refused(reference_clips, tmp_path, capsys):
    document, blob = read_glb(reference_clips / "ref.glb")
    left = next(node for node in document["nodes"] if node["name"] == "LeftEye")
    left["rotation"] = [0.0, 0.7071068, 0.0, 0.7071068]  # an eye bone resting turned, as a character's does
    (tmp_path / "turned.glb").write_bytes(glb_of(document, blob))
    text = (reference_clips / "ref.usda").read_text()
    (tmp_path / "skull.usda").write_text(text.replace('"Head', '"Skull'))  # a character whose eyes are Skull/LeftEye
    track_csv = write_track_csv(tmp_path)
    over = ["--rig", str(tmp_path / "skull.usda"), "-o", str(tmp_path / "over.usda")]
    assert run(capsys, "export", str(track_csv), *over)[0] == 0
    extension = {"VRMC_vrm_animation": {"specVersion": "1.0"}}  # no lookAt
    empty = {"asset": {"version": "2.0"}, "extensionsUsed": list(extension), "extensions": extension}
    (tmp_path / "empty.vrma").write_bytes(glb.join(json.dumps(empty).encode(), b""))
    cases = {
        "turned.glb": "not a gaze clip plot can read back: LeftEye rest turned or under a turned node",
        "over.usda": "not a gaze clip plot can read back: /Character/Gaze2 animates no joint Head/LeftEye, "
        "Head/RightEye (a character's joints: Skull/LeftEye, Skull/RightEye)",
        "empty.vrma": "not a .vrma plot can read back: it has no lookAt, so it animates no gaze",
    }
    for name, words in cases.items():
        status, _, err = run(capsys, "plot", str(tmp_path / name), "-o", str(tmp_path / "a.png"))
        assert status == 2 and words in err and err.count("\n") == 1, err
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("name", ["ref.glb", "ref.vrma"])
@given(changes=CHANGES)
def test_a_mutated_clip_is_read_or_refused_in_one_line(reference_clips, tmp_path, name, changes):
    document, blob = read_glb(reference_clips / name)
    mutate([document], changes)
    path = tmp_path / f"case{Path(name).suffix}"
    path.write_bytes(glb_of(document, blob))
    try:
        (read_vrma if name.endswith(".vrma") else read_clip)(path)
    except InputError as error:
        assert str(error) and "\n" not in str(error)
