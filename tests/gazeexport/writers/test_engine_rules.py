"""Our .glb outputs against what Unity glTFast and Unreal Interchange document that they need: engines
we cannot run here, checked by their rules on the reference head (our writer) and on a Ready Player Me
avatar retargeted by ``gazeexport export --rig`` (only our animation, the last one).

glTFast (atteneder/glTFast, Documentation~/features.md; docs.unity3d.com/Packages/com.unity.cloud.gltfast
manual "Features"): animation plays "via legacy Animation System" (Mecanim clips "won't be assigned and
cannot be played back without further work"), so a clip must be plain node channels with no extension
required; joints and weights "up to 4 per vertex" (JOINTS_0 / WEIGHTS_0 only). Its importer names each
blend-shape curve ``blendShape.NAME`` from ``mesh.extras.targetNames`` and takes the curve count from that
list (Runtime/Scripts/GltfImport.cs, AnimationUtils.AddMorphTargetWeightCurves): one unique name per target.

Unreal Interchange (dev.epicgames.com, Python API: InterchangeGenericCommonSkeletalMeshesAndAnimationsProperties,
InterchangeGenericAnimationPipeline, InterchangeAnimationPayLoadType): a static mesh with morph targets stays
static unless ``convert_statics_with_morph_targets_to_skeletals`` ("UE5 does not have support" for morph
weights on static meshes), so every mesh we drive is skinned; animations import onto a skeleton ("you must
also set a valid skeleton"), so every joint we rotate is a skin joint; ``custom_bone_animation_sample_rate``
0 finds the sample rate itself, so keys lie on one 60 fps grid, LINEAR (STEP curves are another payload type).
"""

from __future__ import annotations

import numpy as np
import pytest

from gazeexport.cli import main
from gazeexport.formats.accessors import read_accessor
from gazeexport.formats.gltf_files import load_gltf
from helpers.tracks import write_synthetic, write_track_csv

FPS = 60.0


@pytest.fixture(scope="module")
def outputs(avatar_files, tmp_path_factory) -> dict[str, tuple[dict, list[bytes]]]:
    """name -> (document, buffers) of the reference head and the retargeted Ready Player Me avatar."""
    folder = tmp_path_factory.mktemp("engine_rules")
    write_synthetic(folder, "ref", formats=("glb",))
    avatar = folder / "rpm_gaze.glb"
    command = ["export", str(write_track_csv(folder)), "--rig", str(avatar_files["readyplayerme"]), "-o", str(avatar)]
    assert main([*command, "--no-filter"]) == 0
    return {name: load_gltf(folder / f"{name}.glb") for name in ("ref", "rpm_gaze")}


NAMES = ["ref", "rpm_gaze"]


def _ours(document: dict) -> dict:
    """Our animation: the file's last one (the avatar's own clips come first)."""
    return document["animations"][-1]


def _skinned_primitives(document: dict):
    """(node, primitive) for every primitive of every skinned mesh node."""
    for node in document["nodes"]:
        if "skin" in node and "mesh" in node:
            yield from ((node, p) for p in document["meshes"][node["mesh"]]["primitives"])


@pytest.mark.parametrize("name", NAMES)
def test_gltfast_plays_plain_channels_with_no_extension_required(name, outputs):
    document, _ = outputs[name]
    assert "extensionsRequired" not in document
    paths = {channel["target"]["path"] for channel in _ours(document)["channels"]}
    assert paths <= {"rotation", "weights"} and "weights" in paths and "rotation" in paths
    assert all("node" in channel["target"] for channel in _ours(document)["channels"])


@pytest.mark.parametrize("name", NAMES)
def test_gltfast_skins_with_at_most_four_joints_per_vertex(name, outputs):
    document, _ = outputs[name]
    for _, primitive in _skinned_primitives(document):
        sets = {key for key in primitive["attributes"] if key.startswith(("JOINTS_", "WEIGHTS_"))}
        assert sets == {"JOINTS_0", "WEIGHTS_0"}, sets


@pytest.mark.parametrize("name", NAMES)
def test_gltfast_names_each_driven_blend_shape_from_target_names(name, outputs):
    document, buffers = outputs[name]
    animation = _ours(document)
    for channel in animation["channels"]:
        if channel["target"]["path"] != "weights":
            continue
        mesh = document["meshes"][document["nodes"][channel["target"]["node"]]["mesh"]]
        names = mesh.get("extras", {}).get("targetNames", [])
        assert len(names) == len(set(names)) and all(isinstance(n, str) and n for n in names), names
        assert all(len(p.get("targets", [])) == len(names) for p in mesh["primitives"])
        sampler = animation["samplers"][channel["sampler"]]
        keys = read_accessor(document, buffers, sampler["input"])
        assert read_accessor(document, buffers, sampler["output"]).size == keys.size * len(names)


@pytest.mark.parametrize("name", NAMES)
def test_unreal_gets_skinned_morph_meshes_and_skin_joints(name, outputs):
    document, _ = outputs[name]
    joints = {j for skin in document.get("skins", []) for j in skin["joints"]}
    for channel in _ours(document)["channels"]:
        node = document["nodes"][channel["target"]["node"]]
        if channel["target"]["path"] == "rotation":
            assert channel["target"]["node"] in joints, node.get("name")
        else:
            assert "skin" in node, node.get("name")
            for primitive in document["meshes"][node["mesh"]]["primitives"]:
                assert {"JOINTS_0", "WEIGHTS_0"} <= set(primitive["attributes"]), node.get("name")


@pytest.mark.parametrize("name", NAMES)
def test_unreal_finds_linear_keys_on_one_60_fps_grid(name, outputs):
    document, buffers = outputs[name]
    animation = _ours(document)
    for sampler in animation["samplers"]:
        assert sampler.get("interpolation", "LINEAR") == "LINEAR"
        times = read_accessor(document, buffers, sampler["input"]).astype(float).ravel()
        np.testing.assert_allclose(times, np.arange(times.size) / FPS, atol=1e-5)
