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
"""

from __future__ import annotations

import json

import numpy as np

from gazeexport.animation.animate import Behaviour
from gazeexport.core.gaze import look_rotations
from gazeexport.formats import glb
from gazeexport.formats.accessors import BufferBuilder

EXTENSION = "VRMC_vrm_animation"
EXPRESSIONS = ("blink", "blinkLeft", "blinkRight")
"""The preset expressions written, in node order after the lookAt node."""


def vrma_document(behaviour: Behaviour, name: str = "Gaze") -> tuple[dict, bytes]:
    """The .vrma's glTF JSON (a dict) and its binary buffer."""
    views, accessors = [], []
    buffer = BufferBuilder(views, accessors)
    times = buffer.add(behaviour.times.astype(np.float32), bounds=True)
    closure = behaviour.closure.astype(np.float32)
    weights = {"blink": closure, "blinkLeft": np.zeros_like(closure), "blinkRight": np.zeros_like(closure)}
    outputs = [("rotation", buffer.add(look_rotations(behaviour.directions()).astype(np.float32)))]
    for expression in EXPRESSIONS:
        translation = np.zeros((len(closure), 3), np.float32)
        translation[:, 0] = weights[expression]
        outputs.append(("translation", buffer.add(translation)))
    nodes = [{"name": "lookAt"}] + [{"name": expression} for expression in EXPRESSIONS]
    animation = {
        "name": name,
        "samplers": [{"input": times, "output": output, "interpolation": "LINEAR"} for _, output in outputs],
        "channels": [
            {"sampler": index, "target": {"node": index, "path": path}} for index, (path, _) in enumerate(outputs)
        ],
    }
    blob = bytes(buffer.data)
    document = {
        "asset": {"version": "2.0", "generator": "gazeexport"},
        "extensionsUsed": [EXTENSION],
        "extensions": {
            EXTENSION: {
                "specVersion": "1.0",
                "expressions": {"preset": {expression: {"node": 1 + i} for i, expression in enumerate(EXPRESSIONS)}},
                "lookAt": {"node": 0},
            }
        },
        "scene": 0,
        "scenes": [{"name": name, "nodes": list(range(len(nodes)))}],
        "nodes": nodes,
        "animations": [animation],
        "buffers": [{"byteLength": len(blob)}],
        "bufferViews": views,
        "accessors": accessors,
    }
    return document, blob


def vrma_bytes(behaviour: Behaviour, name: str = "Gaze") -> bytes:
    """The .vrma file (GLB) of a baked Behaviour."""
    document, blob = vrma_document(behaviour, name)
    return glb.join(json.dumps(document, separators=(",", ":")).encode(), blob)
