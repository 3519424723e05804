"""What a written clip on the reference head plays, read back as a track: for plotting a .glb or .gltf
like a track CSV.

Reads our channel convention (docs/formats.md, "Conventions and choices"): the ``LeftEye`` and
``RightEye`` nodes' rotation channels (local to a head at rest, eyes looking along +Z) and the
``eyeBlink*`` and ``pupilDilate*`` morph weights, and the ``Head`` node's rotation channel when it turns (the
track's head columns: the eyes' gaze is then in the turned head). The gaze is the mean of the two eyes'
directions, turned back into device space; the pupil is read on the reference head's scale
(rigs.reference_head.PUPIL_MM); a frame is a blink while the lids cover the pupil (closure at least
gazeexport.core.blink.PUPIL_COVERED), the frames an eye tracker filming the character would flag.

Only a clip on the reference head reads this way. A copy of a user's character (``--rig``) is
refused in one line: its eye joints turn from that character's rest pose, in its own frame (a VRM's
through its lookAt range maps too), and it keeps the character's own animations, so its rotations
are not the gaze in head space. The USD files and the .vrma have readers of their own (usd_clip,
vrma_clip); ``eyes_to_track`` is the reading they share.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from msgspec import UNSET

from gazeexport.core.blink import covered
from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.core.gaze import angles_to_device, directions_to_angles
from gazeexport.core.rig import EYE_JOINTS, EYE_SIDES, HEAD_JOINT
from gazeexport.core.track import PUPIL_RANGE_MM, GazeTrack
from gazeexport.formats.accessors import AccessorReader
from gazeexport.formats.gltf_files import load_gltf
from gazeexport.formats.gltf_schema import Gltf, Node, check_document, typed
from rigs.reference_head import PUPIL_MM

WEIGHTS = tuple(f"{kind}{side}" for kind in ("eyeBlink", "pupilDilate") for side in EYE_SIDES.values())
"""The reference head's morph targets a clip must drive to be read back."""
INSTEAD = (
    "plot reads back clips on gazeexport's reference head and .vrma files; for a character's copy (--rig), plot the "
    "track CSV it was made from"
)
"""What every refusal of a clip ends with."""


def read_clip(path: Path) -> GazeTrack:
    """The track a gazeexport .glb/.gltf on the reference head plays (module docstring); InputError, one line
    saying why, for any other glTF (a character's copy, a file without the eye channels)."""
    document, buffers = load_gltf(path)
    try:
        check_document(document)
        gltf = typed(document, Gltf)
    except ValueError as error:
        raise InputError(f"{shown(path)}: not a glTF plot can read ({error})") from None
    if gltf.extensions is not UNSET and (gltf.extensions.vrm1 is not UNSET or gltf.extensions.vrm0 is not UNSET):
        raise InputError(
            f"{shown(path)}: a VRM character, whose eye bones turn from their rest pose through its lookAt range "
            "maps, so plot cannot read the gaze back from them; plot the .vrma that --rig writes beside its copy, or "
            "the track CSV"
        )
    if not gltf.animations:
        raise InputError(f"{shown(path)}: not a gaze clip plot can read back: it holds no animation; {INSTEAD}")
    if len(gltf.animations) > 1:
        raise InputError(
            f"{shown(path)}: holds {len(gltf.animations)} animations, and a clip on the reference head one (a "
            f"character's copy keeps the character's own); {INSTEAD}"
        )
    try:
        return _track(gltf, AccessorReader(document, buffers))
    except ValueError as error:  # InputError is one, from the accessors
        raise InputError(f"{shown(path)}: not a gaze clip plot can read back: {error}; {INSTEAD}") from None


def _track(gltf: Gltf, reader: AccessorReader) -> GazeTrack:
    animation = gltf.animations[0]
    channels = {
        (channel.target.node, channel.target.path): animation.samplers[channel.sampler]
        for channel in animation.channels
        if channel.target.node is not UNSET
    }
    eyes = {}
    for eye in EYE_JOINTS:
        named = [i for i, node in enumerate(gltf.nodes) if node.name == eye]
        if len(named) != 1:
            raise ValueError(f"{len(named)} nodes are called {eye}, not one")
        if (named[0], "rotation") not in channels:
            raise ValueError(f"no rotation channel for {eye}")
        eyes[eye] = named[0]
    turned = [eye for eye, index in eyes.items() if not _upright(gltf, index)]
    if turned:
        raise ValueError(
            f"{', '.join(turned)} rest turned or under a turned node, as a character's bones do, so their rotations "
            "are not the gaze in head space"
        )
    times = reader.floats(channels[eyes[EYE_JOINTS[0]], "rotation"].input)[:, 0]
    rotations = {eye: reader.floats(channels[index, "rotation"].output) for eye, index in eyes.items()}
    weights = {}
    for index, node in enumerate(gltf.nodes):
        sampler = channels.get((index, "weights"))
        names = _target_names(gltf, node)
        if sampler is not None and names:
            values = reader.floats(sampler.output)
            if values.size != len(times) * len(names):
                raise ValueError(f"{node.name or index}: {values.size} weights for {len(times)} keys of {len(names)}")
            weights.update({name: values.reshape(len(times), len(names))[:, k] for k, name in enumerate(names)})
    heads = [i for i, node in enumerate(gltf.nodes) if node.name == HEAD_JOINT and (i, "rotation") in channels]
    head = reader.floats(channels[heads[0], "rotation"].output) if len(heads) == 1 else None
    return eyes_to_track(times, rotations, weights, head)


def _upright(gltf: Gltf, index: int | None) -> bool:
    """Whether node ``index`` and every node above it rest unturned (no rotation, no matrix)."""
    parents = {child: parent for parent, node in enumerate(gltf.nodes) for child in node.children or ()}
    seen = set()
    while index is not None and index not in seen:
        if not _unturned(gltf.nodes[index]):
            return False
        seen.add(index)
        index = parents.get(index)
    return True


def _unturned(node: Node) -> bool:
    return node.matrix is UNSET and (node.rotation is UNSET or abs(abs(node.rotation[3]) - 1.0) < 1e-6)


def _target_names(gltf: Gltf, node: Node) -> list[str]:
    """The morph target names of a node's mesh (``mesh.extras.targetNames``), or none."""
    extras = gltf.meshes[node.mesh].extras if node.mesh is not UNSET else None
    names = extras.get("targetNames") if isinstance(extras, dict) else None
    return names if isinstance(names, list) and all(isinstance(n, str) for n in names) else []


def eyes_to_track(
    times: np.ndarray, rotations: dict[str, np.ndarray], weights: dict[str, np.ndarray], head: np.ndarray | None = None
) -> GazeTrack:
    """The track of the reference head's curves: ``times`` (N,) s, ``rotations`` eye joint -> (N, 4) x, y, z, w
    quaternions in head space, ``weights`` morph target name -> (N,) weights (those of WEIGHTS are read),
    ``head`` the ``Head`` joint's (N, 4) rotations when it turns (the track's head columns);
    ValueError naming what is missing or of the wrong length."""
    missing = [name for name in WEIGHTS if name not in weights]
    if missing:
        raise ValueError(f"no weights for {', '.join(missing)}")
    curves = [rotations[eye] for eye in EYE_JOINTS] + [weights[name] for name in WEIGHTS]
    if any(len(curve) != len(times) for curve in curves) or any(r.shape[1:] != (4,) for r in curves[:2]):
        raise ValueError(f"curves of {len(times)} keys do not all have {len(times)} values")
    forward = sum(forward_of(rotations[eye]) for eye in EYE_JOINTS)
    x, y = device_of(forward)
    closure = np.mean([weights[f"eyeBlink{side}"] for side in EYE_SIDES.values()], axis=0)
    dilation = np.mean([weights[f"pupilDilate{side}"] for side in EYE_SIDES.values()], axis=0)
    pupil = PUPIL_MM[0] + (PUPIL_MM[1] - PUPIL_MM[0]) * dilation
    turned = (None, None)
    if head is not None:
        if len(head) != len(times):
            raise ValueError(f"{len(head)} head rotations for {len(times)} keys")
        turned = turn_of(head)
    return GazeTrack(np.asarray(times, np.float64), x, y, np.clip(pupil, *PUPIL_RANGE_MM), covered(closure), *turned)


def forward_of(quaternions: np.ndarray) -> np.ndarray:
    """(N, 3) where (N, 4) x, y, z, w rotations turn +Z."""
    x, y, z, w = np.asarray(quaternions, np.float64).T
    return np.stack([2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)], axis=1)


def turn_of(head: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(yaw, pitch) degrees of a head's (N, 4) x, y, z, w look rotations from rest (+ yaw: toward its left)."""
    return directions_to_angles(forward_of(head))


def device_of(forward: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Device space x, y (clipped to [0, 1]) of (N, 3) head-space gaze directions (+X left, +Y up, +Z ahead)."""
    x, y = angles_to_device(*directions_to_angles(forward / np.linalg.norm(forward, axis=1, keepdims=True)))
    return np.clip(x, 0, 1), np.clip(y, 0, 1)
