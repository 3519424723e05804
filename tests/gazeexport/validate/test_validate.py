"""`gazeexport validate`: the Khronos glTF-Validator and our checks pass our files, fail broken ones."""

import numpy as np
import pytest

from gazeexport.cli import main
from gazeexport.validate import validate_file
from gazeexport.validate.khronos import unavailable_reason
from gazeexport.writers.gltf import build_gltf
from helpers.tools import require
from helpers.tracks import write_synthetic

KHRONOS = "Khronos glTF-Validator"


def require_khronos():
    reason = unavailable_reason()
    require(reason is None, f"the Khronos glTF-Validator ({reason})")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("validate")
    rig, curves = write_synthetic(folder)
    gltf, blob = build_gltf(curves, rig)  # the same file with one bad quaternion key
    quaternion_view = gltf.bufferViews[gltf.accessors[gltf.animations[0].samplers[0].output].bufferView]
    broken = bytearray(blob)
    broken[quaternion_view.byteOffset : quaternion_view.byteOffset + 16] = np.array(
        [0.5, 0.5, 0.5, 0.9], np.float32
    ).tobytes()
    gltf.set_binary_blob(bytes(broken))
    (folder / "broken.glb").write_bytes(b"".join(gltf.save_to_bytes()))
    return folder


@pytest.mark.parametrize("name", ["gaze.glb", "gaze.gltf"])
def test_our_files_have_no_errors_or_warnings(files, name):
    require_khronos()
    report = validate_file(files / name)
    assert [f for f in report.findings if f.severity in ("error", "warning")] == []
    assert any(c.startswith(KHRONOS) and "0 errors, 0 warnings" in c for c in report.checkers)


def test_recorded_participant_export_validates(tmp_path, hoppe_root):
    require_khronos()
    out = tmp_path / "p12.glb"
    assert (
        main(
            [
                "export",
                "--hoppe",
                str(hoppe_root),
                "--participant",
                "12",
                "--start",
                "60",
                "--duration",
                "30",
                "-o",
                str(out),
                "--format",
                "glb,gltf",
            ]
        )
        == 0
    )
    for path in (out, out.with_suffix(".gltf")):
        report = validate_file(path)
        assert report.count("error") == 0 and report.count("warning") == 0, report.text()


def test_broken_file_fails_both_checkers(files, capsys):
    require_khronos()
    report = validate_file(files / "broken.glb")
    sources = {f.source.split(" 2.")[0] for f in report.findings if f.severity == "error"}
    assert sources == {KHRONOS, "gazeexport glTF checks"}
    assert main(["validate", str(files / "gaze.glb"), str(files / "broken.glb")]) == 1
    out = capsys.readouterr().out
    assert f"{files / 'gaze.glb'}: OK" in out and f"{files / 'broken.glb'}: FAILED" in out
    assert "not of unit length at key 0" in out


def test_validate_bad_arguments(tmp_path, capsys):
    assert main(["validate", str(tmp_path / "missing.glb")]) == 2
    (tmp_path / "scene.fbx").write_bytes(b"")
    assert main(["validate", str(tmp_path / "scene.fbx")]) == 2
    err = capsys.readouterr().err
    assert "missing.glb does not exist" in err and "cannot validate" in err


def test_garbage_is_an_error_not_a_crash(tmp_path):
    (tmp_path / "junk.glb").write_bytes(b"glTF not really")
    report = validate_file(tmp_path / "junk.glb")
    assert not report.ok and any("cannot read the file as glTF" in f.message for f in report.findings)
