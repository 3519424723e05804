"""What a written clip plays, read back as a track: for plotting a .glb or .gltf like a track CSV.

Reads our channel convention (docs/formats.md, "Conventions and choices"): the ``LeftEye`` and
``RightEye`` nodes' rotation channels (local to a head at rest, eyes looking along +Z) and the
``eyeBlink*`` and ``pupilDilate*`` morph weights. The gaze is the mean of the two eyes'
directions, turned back into device space; the pupil is read on the reference head's scale
(rigs.reference_head.PUPIL_MM); a frame is a blink while the lids cover the pupil (closure at least
gazeexport.core.blink.PUPIL_COVERED), the frames an eye tracker filming the character would flag.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gazeexport.core.blink import PUPIL_COVERED
from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.core.gaze import angles_to_device
from gazeexport.core.rig import EYE_JOINTS
from gazeexport.core.track import PUPIL_RANGE_MM, GazeTrack
from gazeexport.formats.accessors import read_accessor
from gazeexport.formats.gltf_files import load_gltf
from rigs.reference_head import PUPIL_MM


def read_clip(path: Path) -> GazeTrack:
    """The track a gazeexport .glb/.gltf plays (module docstring); InputError if it has no eye channels."""
    document, buffers = load_gltf(path)
    try:
        return _track(document, buffers)
    except (KeyError, IndexError, TypeError, ValueError) as error:
        raise InputError(f"{shown(path)}: not a gaze clip this tool can read back ({error!r})") from None


def _track(document: dict, buffers: list[bytes]) -> GazeTrack:
    nodes = [node.get("name") for node in document.get("nodes", [])]
    animation = document["animations"][0]
    channels = {}
    for channel in animation["channels"]:
        target = channel["target"]
        sampler = animation["samplers"][channel["sampler"]]
        channels[(nodes[target["node"]], target["path"])] = sampler
    missing = [eye for eye in EYE_JOINTS if (eye, "rotation") not in channels]
    if missing:
        raise ValueError(f"no rotation channel for {', '.join(missing)}")
    first = channels[(EYE_JOINTS[0], "rotation")]
    times = read_accessor(document, buffers, first["input"])[:, 0].astype(np.float64)
    forward = np.zeros((len(times), 3))
    for eye in EYE_JOINTS:
        x, y, z, w = read_accessor(document, buffers, channels[(eye, "rotation")]["output"]).astype(np.float64).T
        forward += np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], axis=1)  # R @ +Z
    forward /= np.linalg.norm(forward, axis=1, keepdims=True)
    yaw, pitch = (
        np.degrees(np.arctan2(forward[:, 0], forward[:, 2])),
        np.degrees(np.arcsin(np.clip(forward[:, 1], -1.0, 1.0))),
    )
    x, y = angles_to_device(yaw, pitch)
    weights = _weights(document, buffers, channels, len(times))
    closure = np.mean([weights[f"eyeBlink{side}"] for side in ("Left", "Right")], axis=0)
    pupil = PUPIL_MM[0] + (PUPIL_MM[1] - PUPIL_MM[0]) * np.mean(
        [weights[f"pupilDilate{side}"] for side in ("Left", "Right")], axis=0
    )
    return GazeTrack(
        times,
        np.clip(x, 0, 1),
        np.clip(y, 0, 1),
        np.clip(pupil, *PUPIL_RANGE_MM),
        (closure >= PUPIL_COVERED - 1e-6).astype(np.uint8),
    )


def _weights(document: dict, buffers: list[bytes], channels: dict, keys: int) -> dict[str, np.ndarray]:
    """target name -> (keys,) weights from every weights channel (mesh.extras.targetNames)."""
    weights = {}
    for node in document["nodes"]:
        sampler = channels.get((node.get("name"), "weights"))
        if sampler is None or "mesh" not in node:
            continue
        names = document["meshes"][node["mesh"]]["extras"]["targetNames"]
        values = read_accessor(document, buffers, sampler["output"]).reshape(keys, len(names))
        weights.update({name: values[:, k].astype(np.float64) for k, name in enumerate(names)})
    wanted = [f"{kind}{side}" for kind in ("eyeBlink", "pupilDilate") for side in ("Left", "Right")]
    missing = [name for name in wanted if name not in weights]
    if missing:
        raise ValueError(f"no weights channel for {', '.join(missing)}")
    return weights
