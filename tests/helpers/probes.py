"""The real client probes (tests/clients/): Blender's importers and three.js in headless Chromium,
and what they measure on our files and on retargeted avatars.

Each probe imports a file, evaluates the animation at given times and reports the deformed
pupil and eyeball centroids and the morph target weights (see the probes' docstrings).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from gazeexport.animation.animate import bake
from gazeexport.cli import main
from gazeexport.core.gaze import angles_to_directions
from gazeexport.retarget.avatar import load_avatar
from gazeexport.retarget.motion import mapped_angles, retarget

from .avatars import angle_deg, truth_of
from .tools import CLIENTS, REPO, bpy_importable, chromium_available, require
from .tracks import synthetic_track, write_track_csv

ANGLE_TOLERANCE_DEG = 0.05
"""How far a client may see an eye from where the gaze says (the issue allows 0.5 deg; 0.05
also catches a one-frame offset)."""
WEIGHT_TOLERANCE = 0.02
"""How far a client's morph weight may be from the written one."""


def run_probe(client: str, path: Path, times: list[float], animation: str | None = None) -> subprocess.CompletedProcess:
    """Run one client probe (playing only ``animation`` when given) and return the finished process."""
    if client == "blender":
        require(bpy_importable(), "bpy (Blender 4.5 as a Python module)")
        command = [sys.executable, str(CLIENTS / "blender_probe.py")]
    else:
        require(chromium_available(), "node, Debian's chromium and npm packages three + playwright-core")
        command = ["node", str(CLIENTS / "threejs_probe.mjs")]
    only = ["--animation", animation] if animation else []
    return subprocess.run(
        [*command, str(path), json.dumps(times), *only], capture_output=True, text=True, timeout=300, cwd=REPO
    )


def probe(client: str, path: Path, times: list[float], animation: str | None = None) -> list[dict]:
    """The probe's samples, in the order of ``times``; the probe must succeed."""
    result = run_probe(client, path, times, animation)
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout)["samples"]


FORMATS = ("glb", "gltf", "usda", "usdc", "usdz")
CLIENT_FORMATS = [("blender", fmt) for fmt in FORMATS] + [("threejs", "glb"), ("threejs", "gltf")]
"""Each client with each format it reads."""


def export(folder: Path, name: str, *source: str) -> dict[str, Path]:
    """Export with the CLI (no filter) to every format, name.<fmt> in folder."""
    assert main(["export", *source, "-o", str(folder / name), "--format", ",".join(FORMATS), "--no-filter"]) == 0
    return {fmt: folder / f"{name}.{fmt}" for fmt in FORMATS}


def client_errors(client: str, output, avatar, truth: dict, track, frames: list[int], only_ours: bool = True) -> dict:
    """Worst errors of a client playing the gaze animation in ``output`` at ``frames``, in degrees
    and weight units: ``gaze`` (pupils against the gaze asked for), ``blend`` (morph-driven eyes:
    pupils against where the blended shapes put them; 0 for bones), ``weight`` (driven targets).
    ``only_ours``: play our clip alone (glTF: the one named after the file; a USD layer has one).
    A track that turns the head adds ``centre`` (m): how far each eyeball's centre is from where the
    head's turn about its joint carries the centre the client shows at a probed frame where the head
    is at rest (one must be probed), the gaze and blend turned with it; and ``carried`` (m), how far
    the turn moves an eyeball centre at most."""
    behaviour = bake(track, 60.0, smooth=False)
    curves = retarget(behaviour, avatar.character, avatar.scene, 1.5)
    samples = probe(
        client, output, [float(behaviour.times[f]) for f in frames], animation=output.stem if only_ours else None
    )
    angles = mapped_angles(behaviour, avatar.character, 1.5)
    frame_matrix = np.stack([truth["left"], truth["up"], truth["forward"]], axis=1)
    forward = np.array(truth["forward"])
    by_morphs = avatar.character.gaze_by == "morphs"
    worst = {"gaze": 0.0, "blend": 0.0, "weight": 0.0}
    turns = head_turns(behaviour, truth)
    if turns is not None:
        scene = avatar.scene
        to_probe = GLTF_AXES[scene.up]  # the probes report positions in glTF's axes, whatever the file's up
        pivot = to_probe @ scene.world_matrices()[avatar.character.head][:3, 3] * scene.meters_per_unit
        at_rest = next(s for f, s in zip(frames, samples) if behaviour.head_yaw[f] == 0 == behaviour.head_pitch[f])
        worst.update(centre=0.0, carried=0.0)
    driven = {(d.node, d.target) for d in avatar.character.morphs}
    for frame, sample in zip(frames, samples):
        turn = np.eye(3) if turns is None else turns[frame]
        for side in ("Left", "Right"):
            yaw, pitch = (a[frame] for a in angles[side])
            gaze = turn @ frame_matrix @ angles_to_directions(np.array([yaw]), np.array([pitch]))[0]
            centre = np.array(sample["eye_centres"][side.lower()])
            seen = np.array(sample["pupils"][side.lower()]) - centre
            worst["gaze"] = max(worst["gaze"], angle_deg(seen, gaze))
            if by_morphs:  # blended morphs move the pupil along chords: rest + sum of w x (shape at 1 - rest)
                blend = forward + sum(
                    sample["weights"][name] * (np.array(look["direction"]) - forward)
                    for name, look in truth["look_morphs"].items()
                    if look["side"] == side.lower()
                )
                worst["blend"] = max(worst["blend"], angle_deg(seen, turn @ blend))
            if turns is not None:
                rest = np.array(at_rest["eye_centres"][side.lower()])
                worst["centre"] = max(worst["centre"], float(np.linalg.norm(centre - pivot - turn @ (rest - pivot))))
                worst["carried"] = max(worst["carried"], float(np.linalg.norm(centre - rest)))
        for node, target in driven:
            name = avatar.scene.nodes[node].targets[target]
            worst["weight"] = max(worst["weight"], abs(sample["weights"][name] - curves.weights[node][frame, target]))
    return worst


GLTF_AXES = {
    (0.0, 1.0, 0.0): np.eye(3),
    (0.0, 0.0, 1.0): np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),  # Z up: (x, y, z) -> (x, z, -y)
}
"""A file's up axis -> the rotation from its axes to the glTF axes the probes report in."""


def head_turns(behaviour, truth: dict) -> np.ndarray | None:
    """(N, 3, 3) world rotations of the head at each frame of a behaviour that turns it (None when it does
    not): its yaw (toward the character's left) then pitch (up), no roll, in the character's own frame."""
    if behaviour.head_yaw is None:
        return None
    frame_matrix = np.stack([truth["left"], truth["up"], truth["forward"]], axis=1)
    yaw, pitch = np.radians(behaviour.head_yaw), np.radians(behaviour.head_pitch)
    c, s, cp, sp = np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch)
    zero, one = np.zeros_like(yaw), np.ones_like(yaw)
    about_up = np.stack([np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)], 1)
    about_left = np.stack(
        [np.stack([one, zero, zero], -1), np.stack([zero, cp, sp], -1), np.stack([zero, -sp, cp], -1)], 1
    )
    return frame_matrix @ about_up @ about_left @ frame_matrix.T


TO_USD = """
import sys, bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=sys.argv[1])
clip = sys.argv[3] if len(sys.argv) > 3 else None
if clip:
    next(o for o in bpy.data.objects if o.type == "ARMATURE").animation_data.action = bpy.data.actions[clip]
bpy.ops.wm.usd_export(filepath=sys.argv[2], export_animation=bool(clip))
"""


def to_usd(glb: Path, usd: Path, *clip: str) -> Path:
    """Blender's USD export of a glTF character (with ``clip`` as its animation, when given)."""
    done = subprocess.run(
        [sys.executable, "-c", TO_USD, str(glb), str(usd), *clip], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
    return usd


def nodding_errors(glb: Path, folder: Path, frames: list[int]) -> dict[str, float]:
    """Blender's USD export of the character ``glb`` nodding (its Nod clip as its animation), our
    layer of synthetic_track() over it, both played in Blender at ``frames`` (60 fps): how far the
    nod moves an eyeball centre at most (m, ``nod``), how far our layer puts one from where the nod
    alone does (m, ``centre``), and the worst difference between each eye's turn from the nodding
    head's direction and the gaze's angle (deg, ``turn``)."""
    character = to_usd(glb, folder / "nodding.usda", "Nod")
    track_csv = write_track_csv(folder)
    layer = folder / "nodding_gaze.usda"
    command = ["export", str(track_csv), "--rig", str(character), "-o", str(layer), "--no-filter", "--force"]
    assert main(command) == 0
    behaviour, truth = bake(synthetic_track(), 60.0, smooth=False), truth_of(glb)
    times = [float(behaviour.times[f]) for f in frames]
    alone, ours = probe("blender", character, times), probe("blender", layer, times)
    angles = mapped_angles(behaviour, load_avatar(character).character, 1.5)
    frame_matrix = np.stack([truth["left"], truth["up"], truth["forward"]], axis=1)
    worst = {"nod": 0.0, "centre": 0.0, "turn": 0.0}
    for frame, nodding, with_gaze in zip(frames, alone, ours):
        for side in ("Left", "Right"):
            key = side.lower()
            centre = np.array(nodding["eye_centres"][key])
            gaze = frame_matrix @ angles_to_directions(*(np.array([a[frame]]) for a in angles[side]))[0]
            turned = angle_deg(
                np.subtract(with_gaze["pupils"][key], with_gaze["eye_centres"][key]),
                np.subtract(nodding["pupils"][key], centre),
            )
            worst["nod"] = max(worst["nod"], float(np.linalg.norm(centre - alone[0]["eye_centres"][key])))
            moved = float(np.abs(np.subtract(with_gaze["eye_centres"][key], centre)).max())
            worst["centre"] = max(worst["centre"], moved)
            worst["turn"] = max(worst["turn"], abs(turned - angle_deg(gaze, np.array(truth["forward"]))))
    return worst
