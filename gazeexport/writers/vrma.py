"""VRM Animation writer (VRMC_vrm_animation-1.0): a baked Behaviour -> .vrma bytes, a GLB for VRM runtimes.

What it writes (docs/formats.md, ".vrma (VRM Animation)"): four root nodes and one animation, no humanoid,
no mesh. Node 0 ``lookAt`` (the extension's lookAt node): its rotation is the cyclopean gaze,
the roll-free look rotation turning +Z onto the gaze direction, q = R_Y(yaw) R_X(-pitch) with
yaw and pitch in degrees as gazeexport.core.gaze has them (yaw + toward the character's left
+X, pitch + up); read as the spec's extrinsic ZXY Euler angles that is VRM yaw = yaw and VRM
pitch (about +X, + down) = -pitch. Nodes 1-3 ``blink``, ``blinkLeft``, ``blinkRight`` (preset
expressions): the weight in translation.x; ``blink`` carries the lid closure (0..1), the
per-eye ones stay 0 so that no lid is closed twice. Every sampler is LINEAR on the frame times
(s). The expression nodes come last, in channel order, as UniVRM's importer expects.

A behaviour that turns the head adds the extension's ``humanoid``: the bones VRMC_vrm requires (``SKELETON``,
in the VRM T-pose: facing +Z, its left +X, no rotation or scale at rest), between the lookAt node and the
expressions. Only ``head`` is animated, its rotation the head's turn as the reference rig's ``Head`` joint
has it (the look rotation of the head's yaw and pitch); the lookAt stays the eyes' gaze in the head, as the
VRMC_vrm lookAt is. A runtime applies a clip's tracks only to the bones it animates, so a body animation
played beside it keeps every other bone.
"""

from __future__ import annotations

import json

import numpy as np

from gazeexport.animation.animate import Behaviour
from gazeexport.core.gaze import angles_to_directions, look_rotations
from gazeexport.formats import glb
from gazeexport.formats.accessors import BufferBuilder
from gazeexport.formats.gltf_animation import AnimationBuilder

EXTENSION = "VRMC_vrm_animation"
EXPRESSIONS = ("blink", "blinkLeft", "blinkRight")
"""The preset expressions written, in node order after the lookAt node (and the humanoid's)."""
SKELETON = (
    ("hips", None, (0.0, 0.95, 0.0)),
    ("spine", "hips", (0.0, 0.1, 0.0)),
    ("head", "spine", (0.0, 0.52, 0.0)),
    ("leftUpperLeg", "hips", (0.09, -0.05, 0.0)),
    ("leftLowerLeg", "leftUpperLeg", (0.0, -0.42, 0.0)),
    ("leftFoot", "leftLowerLeg", (0.0, -0.42, 0.0)),
    ("rightUpperLeg", "hips", (-0.09, -0.05, 0.0)),
    ("rightLowerLeg", "rightUpperLeg", (0.0, -0.42, 0.0)),
    ("rightFoot", "rightLowerLeg", (0.0, -0.42, 0.0)),
    ("leftUpperArm", "spine", (0.18, 0.35, 0.0)),
    ("leftLowerArm", "leftUpperArm", (0.28, 0.0, 0.0)),
    ("leftHand", "leftLowerArm", (0.25, 0.0, 0.0)),
    ("rightUpperArm", "spine", (-0.18, 0.35, 0.0)),
    ("rightLowerArm", "rightUpperArm", (-0.28, 0.0, 0.0)),
    ("rightHand", "rightLowerArm", (-0.25, 0.0, 0.0)),
)
"""The humanoid a head-turning .vrma carries: (bone, parent bone, translation from the parent in metres), the
bones VRMC_vrm requires, in a 1.6 m T-pose (VRM 1.0 axes: facing +Z, the figure's left +X, +Y up)."""


def vrma_document(behaviour: Behaviour, name: str = "Gaze") -> tuple[dict, bytes]:
    """The .vrma's glTF JSON (a dict) and its binary buffer."""
    views, accessors = [], []
    buffer = BufferBuilder(views, accessors)
    clip = AnimationBuilder(buffer, behaviour.times)
    closure = behaviour.closure.astype(np.float32)
    weights = {"blink": closure, "blinkLeft": np.zeros_like(closure), "blinkRight": np.zeros_like(closure)}
    clip.add(0, "rotation", look_rotations(behaviour.directions()))
    nodes = [{"name": "lookAt"}]
    extension, roots = {"specVersion": "1.0"}, [0]
    if behaviour.head_yaw is not None:
        bones = _humanoid_nodes(nodes)
        extension["humanoid"] = {"humanBones": {bone: {"node": node} for bone, node in bones.items()}}
        head = look_rotations(angles_to_directions(behaviour.head_yaw, behaviour.head_pitch))
        clip.add(bones["head"], "rotation", head)
        roots.append(bones["hips"])
    first_expression = len(nodes)
    for expression in EXPRESSIONS:
        translation = np.zeros((len(closure), 3), np.float32)
        translation[:, 0] = weights[expression]
        clip.add(len(nodes), "translation", translation)
        nodes.append({"name": expression})
    animation = {"name": name, "samplers": clip.samplers, "channels": clip.channels}
    presets = {expression: {"node": first_expression + i} for i, expression in enumerate(EXPRESSIONS)}
    extension.update(expressions={"preset": presets}, lookAt={"node": 0})
    blob = bytes(buffer.data)
    document = {
        "asset": {"version": "2.0", "generator": "gazeexport"},
        "extensionsUsed": [EXTENSION],
        "extensions": {EXTENSION: extension},
        "scene": 0,
        "scenes": [{"name": name, "nodes": roots + list(range(first_expression, len(nodes)))}],
        "nodes": nodes,
        "animations": [animation],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    return document, blob


def _humanoid_nodes(nodes: list[dict]) -> dict[str, int]:
    """Append ``SKELETON``'s nodes to ``nodes``, each parent listing its children; {bone: node index}."""
    index = {}
    for bone, parent, translation in SKELETON:
        index[bone] = len(nodes)
        nodes.append({"name": bone, "translation": list(translation)})
        if parent:
            nodes[index[parent]].setdefault("children", []).append(index[bone])
    return index


def vrma_bytes(behaviour: Behaviour, name: str = "Gaze") -> bytes:
    """The .vrma file (GLB) of a baked Behaviour."""
    document, blob = vrma_document(behaviour, name)
    return glb.join(json.dumps(document, separators=(",", ":")).encode(), blob)
