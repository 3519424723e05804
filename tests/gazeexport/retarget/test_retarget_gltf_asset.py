"""gazeexport.retarget.gltf_asset (through avatar.py's load_avatar and avatar_files): a glTF character
gets one animation added, every original byte and object kept, and hostile files one line.

The characters are our own reference head's files, some of them doctored in the test.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from gazeexport.animation.animate import animate, bake
from gazeexport.cli import main
from gazeexport.formats import glb
from gazeexport.formats.accessors import read_accessor
from gazeexport.retarget import gltf_asset
from gazeexport.retarget.avatar import avatar_files, load_avatar
from gazeexport.validate import khronos, validate_file
from helpers.fuzz import set_value
from helpers.glb_files import glb_of
from helpers.tools import require
from helpers.tracks import synthetic_track, write_synthetic, write_track_csv


def test_reference_head_as_a_character_matches_the_built_in_path(tmp_path):
    rig, native = write_synthetic(tmp_path, "ref", formats=("glb",))
    avatar = load_avatar(tmp_path / "ref.glb")
    track = synthetic_track()
    files = avatar_files(avatar, bake(track), tmp_path / "out.glb")
    out = gltf_asset.read_asset_bytes(tmp_path / "out.glb", files[tmp_path / "out.glb"])
    document, original = out.document, avatar.asset.document
    animation = document["animations"][-1]
    for channel in animation["channels"]:
        if channel["target"]["path"] == "rotation":
            name = document["nodes"][channel["target"]["node"]]["name"]
            ours = read_accessor(document, [out.bin_chunk], animation["samplers"][channel["sampler"]]["output"])
            np.testing.assert_allclose(ours, animate(track, rig).rotations[name], atol=1e-6)
    assert out.bin_chunk[: len(avatar.asset.bin_chunk)] == avatar.asset.bin_chunk  # every original byte in place
    for key in ("nodes", "meshes", "skins", "materials", "scenes"):
        assert document[key] == original[key]
    for key in ("bufferViews", "accessors", "animations"):
        assert document[key][: len(original[key])] == original[key]
    assert {k for k in document} == {k for k in original}
    assert [a["name"] for a in document["animations"]] == ["ref", "out"]


def test_meshopt_compressed_views_are_kept_byte_for_byte(reference_glb, tmp_path):
    folder, document, blob = reference_glb
    # Mark the first view as an EXT_meshopt_compression view into the same buffer, as gltfpack writes them.
    document["bufferViews"][0]["extensions"] = {
        "EXT_meshopt_compression": {
            "buffer": 0,
            "byteOffset": 0,
            "byteLength": 64,
            "byteStride": 4,
            "count": 16,
            "mode": "ATTRIBUTES",
        }
    }
    document["extensionsUsed"] = ["EXT_meshopt_compression"]
    (folder / "packed.glb").write_bytes(glb_of(document, blob))
    avatar = load_avatar(folder / "packed.glb")
    files = avatar_files(avatar, bake(synthetic_track()), folder / "packed_out.glb")
    out = gltf_asset.read_asset_bytes(folder / "packed_out.glb", files[folder / "packed_out.glb"])
    assert out.document["bufferViews"][0] == document["bufferViews"][0]
    for view in document["bufferViews"]:
        start, end = view["byteOffset"], view["byteOffset"] + view["byteLength"]
        assert out.bin_chunk[start:end] == blob[start:end]
    assert out.document["extensionsUsed"] == ["EXT_meshopt_compression"]


def test_gltf_with_external_files_written_elsewhere_keeps_its_references(tmp_path):
    source = tmp_path / "char"
    source.mkdir()
    write_synthetic(source, "char", formats=("gltf",))
    (tmp_path / "out").mkdir()
    code = main(
        [
            "export",
            str(write_track_csv(tmp_path)),
            "--rig",
            str(source / "char.gltf"),
            "-o",
            str(tmp_path / "out" / "eyes.gltf"),
        ]
    )
    assert code == 0
    written = json.loads((tmp_path / "out" / "eyes.gltf").read_text())
    assert [b["uri"] for b in written["buffers"]] == ["char.bin", "eyes.bin"]  # URIs as they were; the files copied
    assert (tmp_path / "out" / "char.bin").read_bytes() == (source / "char.bin").read_bytes()
    assert gltf_asset.read_asset(tmp_path / "out" / "eyes.gltf").document == written  # every file it names is found
    require(khronos.unavailable_reason() is None, "the Khronos glTF-Validator")
    report = validate_file(tmp_path / "out" / "eyes.gltf")
    assert report.ok, report.text()


def _hostile(reference_glb, change) -> bytes:
    folder, document, blob = reference_glb
    document = json.loads(json.dumps(document))
    change(document)
    return glb_of(document, blob)


HOSTILE = {
    "truncated GLB": (lambda data: data[: len(data) // 2], "truncated"),
    "not glTF": (lambda data: b"PK\x03\x04 this is a zip file" * 4, "not a GLB file"),
    "JSON garbage": (lambda data: glb.join(b"{{{{{{{{", b""), "does not parse"),
}
HOSTILE_JSON = {
    "buffer on the network": (
        set_value(("buffers", 0, "uri"), "https://example.com/x.bin"),
        "only files beside the asset",
    ),
    "buffer outside the folder": (set_value(("buffers", 0, "uri"), "../../etc/passwd"), "outside the asset's folder"),
    "image by absolute path": (set_value(("images",), [{"uri": "/etc/passwd"}]), "only files beside the asset"),
    "absurd accessor count": (set_value(("accessors", 0, "count"), 2**40), "absurd count"),
    "accessor past its view": (set_value(("accessors", 0, "byteOffset"), 10**6), "reads"),
    "view past its buffer": (set_value(("bufferViews", 0, "byteLength"), 10**9), "past its buffer"),
    "negative offset": (set_value(("bufferViews", 0, "byteOffset"), -4), r"byteOffset: Expected int >= 0"),
    "node cycle": (set_value(("nodes", 1, "children"), [0]), "cycle|shared child"),
}


@pytest.mark.parametrize("case", [*HOSTILE, *HOSTILE_JSON])
def test_hostile_and_broken_characters_get_one_line_and_nothing_written(case, reference_glb, capsys):
    folder, document, blob = reference_glb
    if case in HOSTILE:
        mangle, message = HOSTILE[case]
        data = mangle((folder / "ref.glb").read_bytes())
    else:
        change, message = HOSTILE_JSON[case]
        data = _hostile(reference_glb, change)
    (folder / "bad.glb").write_bytes(data)
    before = sorted(p.name for p in folder.iterdir())
    code = main(
        ["export", str(write_track_csv(folder)), "--rig", str(folder / "bad.glb"), "-o", str(folder / "out.glb")]
    )
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("gazeexport: error:")
    assert __import__("re").search(message, err), err
    assert sorted(p.name for p in folder.iterdir()) == sorted({*before, "track.csv"})


def test_a_mesh_node_given_as_a_matrix_is_written_as_trs_when_its_weights_are_keyed(reference_glb):
    folder, document, blob = reference_glb
    eyelids = next(i for i, node in enumerate(document["nodes"]) if node.get("name") == "Eyelids")
    document["nodes"][eyelids]["matrix"] = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]  # identity, as a matrix
    (folder / "matrix.glb").write_bytes(glb_of(document, blob))
    files = avatar_files(load_avatar(folder / "matrix.glb"), bake(synthetic_track()), folder / "matrix_out.glb")
    out = gltf_asset.read_asset_bytes(folder / "matrix_out.glb", files[folder / "matrix_out.glb"])
    keyed = {
        c["target"]["node"] for c in out.document["animations"][-1]["channels"] if c["target"]["path"] == "weights"
    }
    assert eyelids in keyed  # glTF forbids animating a node that has a matrix
    node = out.document["nodes"][eyelids]
    assert "matrix" not in node and node["translation"] == [0, 0, 0] and node["scale"] == [1, 1, 1]


def test_a_character_that_is_no_vrm_is_not_written_as_vrm(reference_glb, capsys):
    folder, _, _ = reference_glb
    track = write_track_csv(folder)
    before = sorted(p.name for p in folder.iterdir())
    code = main(["export", str(track), "--rig", str(folder / "ref.glb"), "-o", str(folder / "out.vrm")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "ref.glb is no VRM model" in err and "write it as .glb" in err
    assert sorted(p.name for p in folder.iterdir()) == before
    assert main(["export", str(track), "--rig", str(folder / "ref.glb"), "-o", str(folder / "out.glb")]) == 0
