"""gazeexport.retarget.motion: the gaze on a character's own joints and morph targets.

Eyes turn about their rest pose whatever the file's axes, limits hold, and look-by-morph
heads get the weights that put the pupil on the gaze ray. Characters here are small Scenes
made in the test.
"""

from __future__ import annotations

import numpy as np
import pytest

from gazeexport.core.gaze import angles_to_directions
from gazeexport.core.rotation import quaternion_matrix
from gazeexport.retarget.mapping import character_for
from gazeexport.retarget.mapping.scene import Scene, SceneNode
from gazeexport.retarget.motion import retarget
from helpers.scenes import behaviour, gaze_after, scene_with


def rotation_about(axis, degrees) -> tuple:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    half = np.radians(degrees) / 2
    return (*(axis * np.sin(half)), np.cos(half))


def eye_scene(root_rotation=(0, 0, 0, 1), eye_rest=(0, 0, 0, 1), left_x: float = 0.031, targets=()) -> Scene:
    """Root > Head > LeftEye, RightEye (+ a mesh node with ``targets``), eyes ``left_x`` m to each side."""
    nodes = [
        SceneNode("Root", None, rotation=root_rotation),
        SceneNode("Head", 0, translation=(0, 1.6, 0), rotation=rotation_about((1, 0, 0), 12)),
        SceneNode("LeftEye", 1, translation=(left_x, 0.07, 0.08), rotation=eye_rest),
        SceneNode("RightEye", 1, translation=(-left_x, 0.07, 0.08), rotation=eye_rest),
    ]
    if targets:
        nodes.append(
            SceneNode("Face", None, targets=tuple(targets), weights=(0.0,) * len(targets), skinned=True, mesh=0)
        )
    return Scene(tuple(nodes))


@pytest.mark.parametrize(
    "root, eye_rest",
    [
        ((0, 0, 0, 1), (0, 0, 0, 1)),
        # character faces world +X; eye gazes along local +Y
        (rotation_about((0, 1, 0), 90), rotation_about((1, 0, 0), -90)),
        (
            rotation_about((0, 1, 0), 180),
            rotation_about((0.3, 1, 0.2), 70),
        ),  # faces -Z (VRM 0.x); any eye rest orientation
    ],
)
def test_eyes_turn_about_their_rest_pose_whatever_the_axes(root, eye_rest):
    scene = eye_scene(root, eye_rest)
    character = character_for(scene, "generic")
    focus = 1e6  # no convergence: each eye looks along the head-space direction itself
    curves = retarget(behaviour(20.0, -10.0), character, scene, focus)
    expected = character.frame @ angles_to_directions(np.array([20.0]), np.array([-10.0]))[0]
    for side in ("Left", "Right"):
        np.testing.assert_allclose(gaze_after(scene, character, curves, side), expected, atol=1e-6)
    # The frame follows the file: the root's rotation of glTF's left (+X); forward near the tilted head's.
    head = quaternion_matrix(root) @ quaternion_matrix(rotation_about((1, 0, 0), 12))
    np.testing.assert_allclose(character.frame[:, 0], quaternion_matrix(root) @ [1, 0, 0], atol=1e-9)
    assert abs(character.frame[:, 2] @ (head @ [0, 0, 1])) > 0.97  # forward ~ the (tilted) head's forward


def test_vrm0_facing_minus_z_looks_to_its_own_left():
    scene = eye_scene(rotation_about((0, 1, 0), 180))
    character = character_for(scene, "generic")
    np.testing.assert_allclose(character.frame[:, 2], [0, 0, -1], atol=1e-9)
    curves = retarget(behaviour(30.0, 0.0), character, scene, 1e6)
    direction = gaze_after(scene, character, curves, "Left")
    assert direction[0] < -0.49  # the character's left is world -X


def test_limits_keep_the_eyes_in_their_sockets():
    scene = eye_scene()
    character = character_for(scene, "generic")
    curves = retarget(behaviour(0.0, 60.0), character, scene, 1e6)
    pitch = np.degrees(np.arcsin(gaze_after(scene, character, curves, "Left")[1]))
    assert pitch == pytest.approx(30.0, abs=1e-6)  # the generic profile's "up" limit


def test_arkit_head_without_eye_bones_gazes_by_look_weights():
    names = [f"eyeLook{d}{s}" for d in ("Up", "Down", "In", "Out") for s in ("Left", "Right")] + [
        "eyeBlinkLeft",
        "eyeBlinkRight",
        "jawOpen",
    ]
    scene = scene_with([("Head", None, 0, names)])
    character = character_for(scene, "auto")
    assert character.family == "ARKit blendshapes" and character.gaze_by == "morphs"

    def blended(weights, side):
        """Where linearly blended look shapes (30 deg sideways, 25 deg vertical at weight 1) put the pupil."""
        shape = {
            "Out": (30 if side == "Left" else -30, 0),
            "In": (-30 if side == "Left" else 30, 0),
            "Up": (0, 25),
            "Down": (0, -25),
        }
        forward = np.array([0.0, 0.0, 1.0])
        point = forward + sum(
            weights[f"eyeLook{d}{side}"] * (angles_to_directions(np.array([y]), np.array([p]))[0] - forward)
            for d, (y, p) in shape.items()
        )
        return point / np.linalg.norm(point)

    for yaw, pitch in ((15.0, -12.5), (30.0, 0.0), (-22.0, 20.0), (5.0, 24.0)):
        weights = dict(zip(names, retarget(behaviour(yaw, pitch), character, scene, 1e6).weights[0][0]))
        for side in ("Left", "Right"):
            # focus 1e6 m: converging by ~3e-8
            np.testing.assert_allclose(
                blended(weights, side), angles_to_directions(np.array([yaw]), np.array([pitch]))[0], atol=1e-6
            )
        assert weights["jawOpen"] == 0 and min(weights.values()) >= 0
    assert weights["eyeLookUpLeft"] > 0 and weights["eyeLookDownLeft"] == 0
    assert weights["eyeLookOutLeft"] > 0 and weights["eyeLookInLeft"] == 0
    full = dict(zip(names, retarget(behaviour(30.0, 0.0), character, scene, 1e6).weights[0][0]))
    assert full["eyeLookOutLeft"] == pytest.approx(1.0) and full["eyeLookInRight"] == pytest.approx(1.0)
