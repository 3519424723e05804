"""gazeexport.retarget.mapping (and Scene.character): which nodes and targets of a character the gaze drives.

Each profile finds its family's eyes and blink targets and leaves the rest alone, VRM files'
own expressions and range maps are used, --map names what no profile knows, and several
characters in one file are told apart (--character). Characters here are small Scenes made in
the test or the reference head's GLB; the Blender-exported avatars of every family are in
tests/gazeexport/retarget/test_retarget_clients.py.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gazeexport.cli import main
from gazeexport.core.errors import InputError
from gazeexport.retarget.mapping import character_for
from gazeexport.retarget.mapping.scene import Scene, SceneNode
from gazeexport.retarget.motion import retarget
from helpers.glb_files import glb_of
from helpers.scenes import behaviour, gaze_after, scene_with
from helpers.tracks import write_track_csv


def test_ready_player_me_blinks_and_leaves_its_eye_moving_morphs_alone():
    looks = ["eyeLookUpLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft"]
    scene = scene_with(
        [
            ("Head", None, 0, []),
            ("LeftEye", 0, 0.03, []),
            ("RightEye", 0, -0.03, []),
            ("Wolf3D_Head", None, 0, ["eyeBlinkLeft", "eyeBlinkRight", *looks, "mouthSmile"]),
            ("EyeLeft", None, 0, looks),
        ]
    )
    character = character_for(scene, "auto")
    assert character.family == "Ready Player Me"
    assert {(d.channel, scene.nodes[d.node].targets[d.target]) for d in character.morphs} == {
        ("eyeBlinkLeft", "eyeBlinkLeft"),
        ("eyeBlinkRight", "eyeBlinkRight"),
    }
    curves = retarget(behaviour(10, 20, closure=0.5), character, scene)
    assert set(curves.weights) == {3}
    np.testing.assert_allclose(curves.weights[3][0], [0.5, 0.5, 0, 0, 0, 0, 0])


def test_old_ready_player_me_closes_both_eyes_with_eyes_closed():
    scene = scene_with(
        [
            ("LeftEye", None, 0.03, []),
            ("RightEye", None, -0.03, []),
            ("Wolf3D_Head", None, 0, ["eyesClosed", "eyeBlinkRight"]),
        ]
    )
    character = character_for(scene, "auto")
    # never eyesClosed + eyeBlinkRight
    assert {scene.nodes[d.node].targets[d.target] for d in character.morphs} == {"eyesClosed"}


def _vrm1_scene(look_type="bone", blink_right=True):
    scene = scene_with(
        [
            ("J_Bip_C_Head", None, 0, []),
            ("J_Adj_L_FaceEye", 0, 0.03, []),
            ("J_Adj_R_FaceEye", 0, -0.03, []),
            ("Face", None, 0, ["Fcl_EYE_Close", "Fcl_EYE_Close_L", "Fcl_EYE_Close_R", "Fcl_EYE_Look"]),
        ]
    )
    expressions = {
        "blink": {"morphTargetBinds": [{"node": 3, "index": 0, "weight": 1.0}]},
        "blinkLeft": {"morphTargetBinds": [{"node": 3, "index": 1, "weight": 0.8}]},
        "blinkRight": {"morphTargetBinds": [{"node": 3, "index": 2, "weight": 1.0}] if blink_right else []},
        **{
            name: {"morphTargetBinds": [{"node": 3, "index": 3, "weight": 1.0}]}
            for name in ("lookLeft", "lookRight", "lookUp", "lookDown")
        },
    }
    vrm = {
        "specVersion": "1.0",
        "humanoid": {"humanBones": {"head": {"node": 0}, "leftEye": {"node": 1}, "rightEye": {"node": 2}}},
        "expressions": {"preset": expressions},
        "lookAt": {
            "type": look_type,
            "rangeMapHorizontalOuter": {"inputMaxValue": 60, "outputScale": 15},
            "rangeMapHorizontalInner": {"inputMaxValue": 60, "outputScale": 12},
            "rangeMapVerticalUp": {"inputMaxValue": 45, "outputScale": 9},
            "rangeMapVerticalDown": {"inputMaxValue": 45, "outputScale": 9},
        },
    }
    return Scene(scene.nodes, {"VRMC_vrm": vrm})


def test_vrm1_bone_lookat_uses_range_maps_and_leaves_look_expressions_alone():
    scene = _vrm1_scene()
    character = character_for(scene, "auto")
    assert character.family == "VRM 1.0" and character.gaze_by == "bones"
    assert {(d.channel, d.target, d.weight) for d in character.morphs} == {
        ("eyeBlinkLeft", 1, 0.8),
        ("eyeBlinkRight", 2, 1.0),
    }
    curves = retarget(behaviour(30.0, 0.0), character, scene, 1e6)
    yaw = {
        side: np.degrees(np.arctan2(*gaze_after(scene, character, curves, side)[[0, 2]])) for side in ("Left", "Right")
    }
    assert yaw["Left"] == pytest.approx(30 / 60 * 15, abs=1e-6)  # outward for the left eye
    assert yaw["Right"] == pytest.approx(30 / 60 * 12, abs=1e-6)  # inward for the right eye
    assert any("left alone" in line and "lookUp" in line for line in character.report)


def test_vrm1_expression_lookat_and_an_empty_blink_expression():
    scene = _vrm1_scene("expression", blink_right=False)
    del scene.extensions["VRMC_vrm"]["lookAt"]["rangeMapHorizontalOuter"]  # the default map: 90 deg -> weight 1
    character = character_for(scene, "auto")
    assert character.gaze_by == "expressions"
    # blinkRight binds nothing: both eyes use "blink" (never blinkLeft as well, which would close the left eye twice)
    assert {(d.channel, d.target) for d in character.morphs if d.channel.startswith("eyeBlink")} == {
        ("eyeBlinkLeft", 0),
        ("eyeBlinkRight", 0),
    }
    curves = retarget(behaviour(-30.0, 0.0), character, scene)
    # lookRight through the outward map (inner is unused)
    assert curves.weights[3][0, 3] == pytest.approx(30 / 90, abs=1e-6)


def test_vrm0_blend_shape_weights_are_0_to_100():
    scene = scene_with([("LeftEye", None, -0.03, []), ("RightEye", None, 0.03, []), ("Face", None, 0, ["Blink"])])
    vrm = {
        "humanoid": {"humanBones": [{"bone": "leftEye", "node": 0}, {"bone": "rightEye", "node": 1}]},
        "blendShapeMaster": {
            "blendShapeGroups": [
                {"presetName": "blink", "binds": [{"mesh": 2, "index": 0, "weight": 100}]},
                {"presetName": "blink_l", "binds": []},
                {"presetName": "blink_r", "binds": []},
            ]
        },
        "firstPerson": {"lookAtTypeName": "Bone"},
    }
    character = character_for(Scene(scene.nodes, {"VRM": vrm}), "auto")
    assert character.family == "VRM 0.x"
    assert [(d.target, d.weight) for d in character.morphs] == [(0, 1.0), (0, 1.0)]
    np.testing.assert_allclose(character.frame[:, 2], [0, 0, -1], atol=1e-9)


def test_map_names_what_no_profile_knows():
    scene = scene_with([("Bone_017", None, 0.03, []), ("Bone_018", None, -0.03, []), ("Body", None, 0, ["Close_Both"])])
    with pytest.raises(InputError, match="--map LeftEye=NODE"):
        character_for(scene)
    character = character_for(
        scene,
        maps={
            "LeftEye": "Bone_017",
            "RightEye": "Bone_018",
            "eyeBlinkLeft": "Close_Both",
            "eyeBlinkRight": "Close_Both",
        },
    )
    assert character.eyes == {"Left": 0, "Right": 1} and len(character.morphs) == 2
    with pytest.raises(InputError, match="no node called 'Bone_99'"):
        character_for(scene, maps={"LeftEye": "Bone_99"})
    with pytest.raises(InputError, match="not a channel"):
        character_for(scene, maps={"Nose": "Bone_017"})


def test_skinned_eyeballs_without_eye_joints_are_reported():
    scene = Scene(
        (
            SceneNode("LeftEye", None, (0.03, 0, 0), targets=(), skinned=True, mesh=0),
            SceneNode("RightEye", None, (-0.03, 0, 0), skinned=True, mesh=1),
        )
    )
    with pytest.raises(InputError, match="holds a skinned mesh"):
        character_for(scene)


def _two_characters() -> Scene:
    """Alice and Bob, the same rig (same names) one metre apart, each a head with eyes and a blinking face."""
    nodes = []
    for name, x in (("Alice", 0.0), ("Bob", 1.0)):
        root = len(nodes)
        nodes += [
            SceneNode(name, None, (x, 0.0, 0.0)),
            SceneNode("Head", root, joint=True),
            SceneNode("LeftEye", root + 1, (0.03, 0.0, 0.0), joint=True),
            SceneNode("RightEye", root + 1, (-0.03, 0.0, 0.0), joint=True),
        ]
        # the face sits at the top level, as many exporters put skinned meshes: it belongs to whom its skin's joints do
        nodes.append(
            SceneNode(
                "Wolf3D_Head",
                None,
                targets=("eyeBlinkLeft", "eyeBlinkRight"),
                weights=(0.0, 0.0),
                skinned=True,
                mesh=len(nodes),
                skin_joints=(root + 1, root + 2, root + 3),
            )
        )
    return Scene(tuple(nodes))


def test_two_characters_in_one_file_ask_which():
    with pytest.raises(
        InputError, match="several nodes could be the LeftEye .*choose the character with --character Alice or Bob"
    ):
        character_for(_two_characters())
    scene = scene_with(
        [
            ("LeftEye", None, 0.03, []),
            ("RightEye", None, -0.03, []),
            ("LeftEye", None, 1.03, []),
            ("RightEye", None, 0.97, []),
        ]
    )
    with pytest.raises(
        InputError,
        match=r"\('LeftEye', 'LeftEye'; the file may hold several characters\): "
        r"name the node with --map LeftEye=NAME$",
    ):
        character_for(scene)


def test_character_option_picks_one_of_several():
    two = _two_characters()
    for name, eyes, face in (("Alice", (2, 3), 4), ("Bob", (7, 8), 9)):
        character = character_for(two.character(name))
        assert (character.eyes["Left"], character.eyes["Right"]) == eyes
        assert {d.node for d in character.morphs} == {face}  # the other's face does not blink
    for wrong, why in (("Carol", "no node of that name"), ("Head", "2 nodes of that name")):
        with pytest.raises(
            InputError, match=f"--character {wrong}: {why} \\(top-level nodes: 'Alice', 'Bob', 'Wolf3D_Head'\\)"
        ):
            two.character(wrong)


def test_character_option_keeps_vrm1_expressions_to_the_chosen_character():
    """A VRM 1.0 expression may bind several characters' meshes; --character drives only the chosen one's."""
    two = _two_characters()
    binds = [{"node": 4, "index": 0, "weight": 1.0}, {"node": 9, "index": 0, "weight": 1.0}]  # Alice's, Bob's face
    vrm = {
        "specVersion": "1.0",
        "humanoid": {"humanBones": {"leftEye": {"node": 2}, "rightEye": {"node": 3}}},
        "expressions": {"preset": {"blink": {"morphTargetBinds": binds}}},
        "lookAt": {"type": "bone"},
    }
    alice = Scene(two.nodes, extensions={"VRMC_vrm": vrm}).character("Alice")
    character = character_for(alice, "vrm1")
    assert {d.node for d in character.morphs} == {4}  # Bob's face does not blink with her


def test_character_without_eyes_lists_what_was_searched(reference_glb, capsys):
    folder, document, blob = reference_glb
    for node in document["nodes"]:
        node["name"] = node["name"].replace("Eye", "Ball")
    for mesh in document["meshes"]:
        mesh.get("extras", {}).pop("targetNames", None)
    (folder / "blind.glb").write_bytes(glb_of(document, blob))
    assert main(["export", str(write_track_csv(folder)), "--rig", str(folder / "blind.glb")]) == 2
    err = capsys.readouterr().err
    assert "LeftEye" in err and "eye.L" in err and "--map" in err and "eyeLook" in err


@pytest.mark.parametrize(
    "field, value, expected",
    [
        ("inputMaxValue", 3e38, "above 0 and at most 180"),
        ("inputMaxValue", 0, "above 0 and at most 180"),
        ("outputScale", -1e6, "from 0 to 90"),
        ("outputScale", float("nan"), "from 0 to 90"),
        ("outputScale", "15", "from 0 to 90"),
    ],
)
def test_vrm_lookat_range_values_must_mean_an_angle(field, value, expected):
    """A range map of 3e38 or -1e6 turned the eyes 180 degrees; such values are refused in one line."""
    scene = _vrm1_scene()
    scene.extensions["VRMC_vrm"]["lookAt"]["rangeMapVerticalUp"][field] = value
    with pytest.raises(InputError, match=f"rangeMapVerticalUp.{field} .*{expected}"):
        character_for(scene, "auto")


def test_a_profile_whose_source_and_gaze_no_strategy_reads_is_refused_in_one_line(monkeypatch):
    """A profile file pairing names with a VRM lookAt (which only a VRM file has) is refused, not a crash."""
    import gazeexport.retarget.mapping as mapping
    from rigs.profile import Profile

    odd = Profile("odd", "Odd", 1, "names", gaze={"by": "lookAt"})
    monkeypatch.setattr(mapping, "load_profiles", lambda: {"odd": odd})
    scene = scene_with([("LeftEye", None, 0.03, []), ("RightEye", None, -0.03, [])])
    with pytest.raises(InputError, match="^rig profile odd: source 'names' with gaze.by 'lookAt' is not supported"):
        character_for(scene)


@pytest.mark.parametrize("version, bone, node", [("1", "leftEye", 99), ("1", "head", 50), ("0", "rightEye", 7)])
def test_a_humanoid_bone_naming_a_missing_node_is_refused_not_guessed(version, bone, node):
    """The generic profile would find VRoid's eye joints by name; a broken humanoid is refused instead."""
    scene = _vrm1_scene()
    if version == "0":
        humanoid = {"humanBones": [{"bone": b, "node": n} for b, n in (("head", 0), ("leftEye", 1), ("rightEye", 2))]}
        scene = Scene(scene.nodes, {"VRM": {"humanoid": humanoid}})
        humanoid["humanBones"][2]["node"] = node
        name = "VRM"
    else:
        scene.extensions["VRMC_vrm"]["humanoid"]["humanBones"][bone]["node"] = node
        name = "VRMC_vrm"
    with pytest.raises(InputError, match=f"the {name} humanoid's {bone} bone names node {node}, which the file"):
        character_for(scene, "auto")


def test_the_head_joint_is_the_humanoid_head_and_must_carry_the_eyes():
    character = character_for(_vrm1_scene(), "auto")
    assert character.head == 0 and "Head: node 'J_Bip_C_Head' (turned by --head)" in character.report
    # a head beside the eyes, not above them, turns nothing the gaze needs: no head, and why
    beside = scene_with(
        [
            ("Head", None, 0, []),
            ("LeftEye", None, 0.03, []),
            ("RightEye", None, -0.03, []),
            ("Wolf3D_Head", None, 0, ["eyeBlinkLeft", "eyeBlinkRight"]),
        ]
    )
    character = character_for(beside, "auto")
    assert character.head is None and "is no joint above the eyes" in character.head_problem
    assert "--map Head=NODE" in character.head_problem
    with pytest.raises(InputError, match="needs a head joint: 'Head' .* is no joint above the eyes"):
        retarget(replace(behaviour(10.0, 0.0), head_yaw=np.full(3, 5.0), head_pitch=np.zeros(3)), character, beside)
