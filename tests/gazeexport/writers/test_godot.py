"""Godot 3.2 (headless, Debian's godot3-server) imports and plays our files: the reference head
from our writers and a Ready Player Me avatar retargeted by ``gazeexport export --rig``.

The project's ``.import`` files set the importer to 60 fps with its lossy optimizer off (what a
Godot user must set: the defaults are 15 fps with the optimizer on). At sampled frames, each eye
bone's local rotation (rest * pose) is within 0.5 deg of our Curves and every blend shape within
0.02 of the written weight (0 where we drive none).
"""

from __future__ import annotations

import numpy as np
import pytest

from gazeexport.animation.animate import bake
from gazeexport.cli import main
from gazeexport.retarget.avatar import load_avatar
from gazeexport.retarget.motion import retarget
from helpers.godot import IMPORT_SETTINGS, godot_errors, godot_probe, import_params, import_project, require_godot
from helpers.tracks import head_track, synthetic_track, write_synthetic, write_track_csv

ANGLE_TOLERANCE_DEG = 0.5
WEIGHT_TOLERANCE = 0.02
FRAMES = list(range(0, 240, 3)) + [239]
"""Every third frame of synthetic_track()'s 4 s at 60 fps (both blinks' closing and opening), and the last."""
TIMES = [frame / 60 for frame in FRAMES]


@pytest.fixture(scope="module")
def reference_head(tmp_path_factory):
    """(folder, curves, rig) of the reference head written by our glb writer as folder / "ref.glb"."""
    require_godot()
    folder = tmp_path_factory.mktemp("godot_ref")
    rig, curves = write_synthetic(folder, "ref", formats=("glb",))
    return folder, curves, rig


def test_godot_imports_with_our_settings(reference_head, tmp_path):
    folder, _, _ = reference_head
    project = import_project(tmp_path / "project", [folder / "ref.glb"])
    params = import_params(project, "ref.glb")
    assert {key: params[key] for key in IMPORT_SETTINGS} == IMPORT_SETTINGS


def _reference_errors(reference_head, project, settings=IMPORT_SETTINGS) -> dict[str, float]:
    """godot_errors of the reference head imported into ``project`` with ``settings``."""
    folder, curves, _ = reference_head
    report = godot_probe(import_project(project, [folder / "ref.glb"], settings), "ref.glb", "ref", TIMES)
    assert report["animations"] == ["ref"]
    return godot_errors(report, FRAMES, curves.rotations, {"Eyelids": curves.weights, "Eyes": curves.weights})


def test_godot_plays_the_reference_head(reference_head, tmp_path):
    _, curves, _ = reference_head
    worst = _reference_errors(reference_head, tmp_path / "project")
    print("Godot, reference head:", worst)
    assert worst["angle"] < ANGLE_TOLERANCE_DEG and worst["weight"] < WEIGHT_TOLERANCE, worst
    closed = [curves.weights["eyeBlinkLeft"][f] for f in FRAMES]
    assert max(closed) > 0.95 and min(closed) < 0.05  # the sampled frames see the lids shut and open


def test_godot_defaults_bake_the_gaze_too_coarsely(reference_head, tmp_path):
    """Why the settings matter: Godot 3.2's defaults (15 fps, lossy optimizer) miss saccades by degrees."""
    defaults = {"animation/fps": "15", "animation/optimizer/enabled": "true"}
    worst = _reference_errors(reference_head, tmp_path / "project", defaults)
    print("Godot defaults, reference head:", worst)
    assert worst["angle"] > 5 * ANGLE_TOLERANCE_DEG, worst


def test_godot_plays_a_retargeted_avatar(avatar_files, tmp_path):
    require_godot()
    source, output = avatar_files["readyplayerme"], tmp_path / "rpm_gaze.glb"
    track_csv = write_track_csv(tmp_path)
    assert main(["export", str(track_csv), "--rig", str(source), "-o", str(output), "--no-filter"]) == 0
    avatar = load_avatar(source)
    curves = retarget(bake(synthetic_track(), 60.0, smooth=False), avatar.character, avatar.scene, 1.5)
    nodes = avatar.scene.nodes
    rotations = {nodes[node].name: keys for node, keys in curves.rotations.items()}
    weights = {
        nodes[node].name: {name: keys[:, t] for t, name in enumerate(nodes[node].targets)}
        for node, keys in curves.weights.items()
    }
    assert {nodes[avatar.character.eyes[side]].name for side in ("Left", "Right")} <= set(rotations)
    project = import_project(tmp_path / "project", [output])
    report = godot_probe(project, output.name, output.stem, TIMES)
    worst = godot_errors(report, FRAMES, rotations, weights)
    print("Godot, Ready Player Me avatar:", worst)
    assert worst["angle"] < ANGLE_TOLERANCE_DEG and worst["weight"] < WEIGHT_TOLERANCE, worst
    assert max(np.max(np.abs(w)) for targets in weights.values() for w in targets.values()) > 0.95


def test_godot_turns_the_head(tmp_path):
    """A track that turns the head plays in Godot with the Head bone's rotation as written, the eyes in it."""
    require_godot()
    folder = tmp_path / "files"
    folder.mkdir()
    _, curves = write_synthetic(folder, "head", formats=("glb",), track=head_track())
    report = godot_probe(import_project(tmp_path / "project", [folder / "head.glb"]), "head.glb", "head", TIMES)
    worst = godot_errors(report, FRAMES, curves.rotations, {"Eyelids": curves.weights, "Eyes": curves.weights})
    print("Godot, turning head:", worst)
    assert "Head" in curves.rotations and worst["angle"] < ANGLE_TOLERANCE_DEG, worst
    middle = curves.rotations["Head"][FRAMES[len(FRAMES) // 2]]
    assert np.degrees(2 * np.arccos(min(1.0, abs(middle[3])))) > 20  # the sampled frames see it turned
