"""The glTF writer: what engines need is in the file, and the keys are the Curves' values."""

import json

import numpy as np
import pytest

from gazeexport.formats.accessors import read_accessor
from gazeexport.formats.gltf_files import load_gltf
from helpers.tracks import write_synthetic


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    folder = tmp_path_factory.mktemp("gltf")
    rig, curves = write_synthetic(folder)
    return rig, curves, folder


@pytest.mark.parametrize("name", ["gaze.glb", "gaze.gltf"])
def test_animation_channels_hold_the_curves(written, name):
    rig, curves, folder = written
    gltf, buffers = load_gltf(folder / name)
    assert "extensionsRequired" not in gltf and "extensionsUsed" not in gltf
    assert len(gltf["animations"]) == 1
    animation = gltf["animations"][0]
    nodes = gltf["nodes"]
    by_target = {
        (nodes[c["target"]["node"]]["name"], c["target"]["path"]): animation["samplers"][c["sampler"]]
        for c in animation["channels"]
    }
    assert set(by_target) == {
        ("LeftEye", "rotation"),
        ("RightEye", "rotation"),
        ("Eyelids", "weights"),
        ("Eyes", "weights"),
    }
    for (node, path), sampler in by_target.items():
        assert sampler["interpolation"] == "LINEAR"
        np.testing.assert_allclose(read_accessor(gltf, buffers, sampler["input"])[:, 0], curves.times, atol=1e-6)
        output = read_accessor(gltf, buffers, sampler["output"])
        if path == "rotation":
            np.testing.assert_allclose(output, curves.rotations[node], atol=1e-6)
        else:
            mesh = next(m for m in gltf["meshes"] if m["name"] == node)
            names = mesh["extras"]["targetNames"]
            assert names == list(next(m for m in rig.meshes if m.name == node).target_names)
            np.testing.assert_allclose(
                output.reshape(len(curves), len(names)), np.stack([curves.weights[n] for n in names], 1), atol=1e-6
            )


def test_skin_and_hierarchy(written):
    _, _, folder = written
    gltf, _ = load_gltf(folder / "gaze.glb")
    nodes = gltf["nodes"]
    names = [n["name"] for n in nodes]
    head = nodes[names.index("Head")]
    assert sorted(names[i] for i in head["children"]) == ["LeftEye", "RightEye"]
    skin = gltf["skins"][0]
    assert sorted(names[j] for j in skin["joints"]) == ["Head", "LeftEye", "RightEye"]
    for index, mesh_node in enumerate(nodes):
        if "mesh" in mesh_node:
            assert mesh_node["skin"] == 0 and "translation" not in mesh_node  # skinned meshes sit at the root
            assert index in gltf["scenes"][0]["nodes"]
    materials = {m["name"]: m["pbrMetallicRoughness"]["baseColorFactor"] for m in gltf["materials"]}
    assert materials["Pupil"][:3] == pytest.approx([0.01] * 3) and min(materials["Sclera"][:3]) > 0.8


def test_gltf_and_glb_hold_the_same_document(written):
    _, _, folder = written
    glb, _ = load_gltf(folder / "gaze.glb")
    document = json.loads((folder / "gaze.gltf").read_text())
    assert document["buffers"] == [{"uri": "gaze.bin", "byteLength": (folder / "gaze.bin").stat().st_size}]
    assert (
        len(document["accessors"]) == len(glb["accessors"])
        and document["animations"][0]["name"] == glb["animations"][0]["name"]
    )
