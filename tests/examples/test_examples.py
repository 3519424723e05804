"""The scripts in examples/ run as the README and docs/ say and make valid files."""

import subprocess
import sys

from gazeexport.cli import main
from gazeexport.core.track import read_track_csv
from gazeexport.validate import validate_file
from helpers.tools import REPO
from helpers.tracks import write_synthetic, write_track_csv


def test_procedural_track_and_api_export(tmp_path):
    for script, args in (("procedural_track.py", ["example.csv"]), ("export_api.py", ["example.csv", "example.glb"])):
        result = subprocess.run(
            [sys.executable, str(REPO / "examples" / script), *args], cwd=tmp_path, capture_output=True, text=True
        )
        assert result.returncode == 0, result.stderr
    track = read_track_csv(tmp_path / "example.csv")
    assert track.duration > 19 and 2 <= track.blink.sum() / 7 <= 10  # blinks of ~7 frames every 2-5 s
    assert validate_file(tmp_path / "example.glb").count("error") == 0


def test_usd_anim_layer_example(tmp_path):
    from pxr import Usd, UsdSkel

    from gazeexport.cli import main

    result = subprocess.run(
        [sys.executable, str(REPO / "examples" / "procedural_track.py"), "track.csv"], cwd=tmp_path, capture_output=True
    )
    assert result.returncode == 0
    track = str(tmp_path / "track.csv")
    assert main(["export", track, "-o", str(tmp_path / "character.usdc"), "--focus-distance", "0.4"]) == 0
    assert main(["export", track, "-o", str(tmp_path / "gaze.usda"), "--anim-only"]) == 0
    script = [sys.executable, str(REPO / "examples" / "usd_anim_layer.py"), "character.usdc", "gaze.usda", "shot.usda"]
    assert subprocess.run(script, cwd=tmp_path, capture_output=True).returncode == 0
    shot = Usd.Stage.Open(str(tmp_path / "shot.usda"))
    gaze = Usd.Stage.Open(str(tmp_path / "gaze.usda"))
    attribute = "/Character/Gaze.rotations"
    frame = 500  # the gaze layer (focus 1.5 m) wins over the character's own animation (focus 0.4 m)
    assert shot.GetAttributeAtPath(attribute).Get(frame) == gaze.GetAttributeAtPath(attribute).Get(frame)
    assert shot.GetAttributeAtPath(attribute).Get(frame) != Usd.Stage.Open(
        str(tmp_path / "character.usdc")
    ).GetAttributeAtPath(attribute).Get(frame)
    assert UsdSkel.Root(shot.GetPrimAtPath("/Character")) and validate_file(tmp_path / "shot.usda").ok


def test_sample_api_example(tmp_path):
    result = subprocess.run(
        [sys.executable, str(REPO / "examples" / "sample_api.py"), "clip.glb"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert validate_file(tmp_path / "clip.glb").count("error") == 0
    (tmp_path / "cli").mkdir()  # the same file name: the name is the animation's
    command = [
        "sample",
        "--ocean",
        "MMHMM",
        "--duration",
        "10s",
        "--seed",
        "0",
        "-o",
        str(tmp_path / "cli" / "clip.glb"),
    ]
    assert main(command) == 0
    assert (tmp_path / "clip.glb").read_bytes() == (tmp_path / "cli" / "clip.glb").read_bytes()  # sample's bytes


def test_retarget_api_example(tmp_path):
    from gazeexport.retarget import gltf_asset

    write_synthetic(tmp_path, "character", formats=("glb",))
    write_track_csv(tmp_path)
    script = [sys.executable, str(REPO / "examples" / "retarget_api.py"), "track.csv", "character.glb", "out.glb"]
    result = subprocess.run(script, cwd=tmp_path, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "LeftEye: node 'LeftEye'" in result.stdout
    animations = gltf_asset.read_asset(tmp_path / "out.glb").document["animations"]
    assert [a["name"] for a in animations] == ["character", "out"]
