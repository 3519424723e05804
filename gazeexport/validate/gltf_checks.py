"""Our own structural checks of a glTF gaze animation (beside the Khronos validator's).

They check what engines need to play the animation as it is: an animation with rotation
and/or weights channels, keys at strictly increasing times, unit quaternions continuous in
sign, a weights output of (keys x targets) values in [0, 1], named morph targets
(``mesh.extras.targetNames``) and no required extension.
"""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np
import pygltflib as g

from .report import FileReport

SOURCE = "gazeexport glTF checks"
_DTYPES = {g.FLOAT: np.float32, g.UNSIGNED_INT: np.uint32, g.UNSIGNED_SHORT: np.uint16, g.UNSIGNED_BYTE: np.uint8, g.SHORT: np.int16, g.BYTE: np.int8}
_WIDTH = {g.SCALAR: 1, g.VEC2: 2, g.VEC3: 3, g.VEC4: 4, g.MAT4: 16}


def load(path: Path) -> tuple[g.GLTF2, list[bytes]]:
    """The document and the bytes of each of its buffers (glb chunk or files beside it)."""
    gltf = g.GLTF2.load(str(path))
    buffers = []
    for index, buffer in enumerate(gltf.buffers):
        if buffer.uri is None:
            buffers.append(gltf.binary_blob() if index == 0 else b"")
        elif buffer.uri.startswith("data:"):
            buffers.append(base64.b64decode(buffer.uri.split(",", 1)[1]))
        else:
            buffers.append((Path(path).parent / buffer.uri).read_bytes())
    return gltf, buffers


def read_accessor(gltf: g.GLTF2, buffers: list[bytes], index: int) -> np.ndarray:
    """(count, width) values of a non-sparse accessor (normalized integers are not scaled)."""
    accessor = gltf.accessors[index]
    dtype, width = np.dtype(_DTYPES[accessor.componentType]), _WIDTH[accessor.type]
    if accessor.bufferView is None:
        return np.zeros((accessor.count, width), dtype)
    view = gltf.bufferViews[accessor.bufferView]
    data = buffers[view.buffer]
    start = (view.byteOffset or 0) + (accessor.byteOffset or 0)
    stride = view.byteStride or dtype.itemsize * width
    rows = np.ndarray((accessor.count, width), dtype, buffer=data, offset=start, strides=(stride, dtype.itemsize))
    return np.array(rows)


def check(path: Path, report: FileReport) -> None:
    """Add our structural findings for a .glb / .gltf file to the report."""
    try:
        gltf, buffers = load(path)
    except Exception as error:  # pygltflib raises many kinds on broken files
        report.add("error", SOURCE, f"cannot read the file as glTF: {error}")
        return
    add = lambda severity, message: report.add(severity, SOURCE, message)  # noqa: E731
    if gltf.extensionsRequired:
        add("error", f"requires extensions {gltf.extensionsRequired}: not every engine plays it")
    for index, mesh in enumerate(gltf.meshes):
        targets = len(mesh.primitives[0].targets or []) if mesh.primitives else 0
        names = (mesh.extras or {}).get("targetNames") if isinstance(mesh.extras, dict) else None
        if targets and (names is None or len(names) != targets):
            add("warning", f"mesh {mesh.name or index} has {targets} morph targets but extras.targetNames names {len(names or [])}")
    if not gltf.animations:
        add("error", "no animation")
        return
    animated = []
    for animation in gltf.animations:
        seen = set()
        for channel in animation.channels:
            node = gltf.nodes[channel.target.node]
            label = f"{node.name or channel.target.node}.{channel.target.path}"
            if (channel.target.node, channel.target.path) in seen:
                add("error", f"animation {animation.name!r} animates {label} twice")
            seen.add((channel.target.node, channel.target.path))
            animated.append(label)
            sampler = animation.samplers[channel.sampler]
            times = read_accessor(gltf, buffers, sampler.input)[:, 0]
            values = read_accessor(gltf, buffers, sampler.output)
            _check_channel(add, label, channel.target.path, sampler.interpolation, times, values, gltf, node)
    rotations = [a for a in animated if a.endswith(".rotation")]
    weights = [a for a in animated if a.endswith(".weights")]
    if not rotations and not weights:
        add("error", "the animation turns no node and moves no morph target")
    report.checkers.append(f"{SOURCE}: {len(rotations)} rotation channels ({', '.join(rotations)}), {len(weights)} weights channels ({', '.join(weights)})")


def _check_channel(add, label, path, interpolation, times, values, gltf, node) -> None:
    if np.any(np.diff(times) <= 0):
        add("error", f"{label}: key times do not increase strictly")
    if interpolation != "LINEAR":
        add("info", f"{label}: {interpolation} interpolation (gazeexport writes LINEAR)")
    if path == "rotation":
        norms = np.linalg.norm(values, axis=1)
        if np.any(np.abs(norms - 1) > 1e-3):
            add("error", f"{label}: quaternion not of unit length at key {int(np.argmax(np.abs(norms - 1)))}")
        flips = np.flatnonzero(np.einsum("ij,ij->i", values[1:], values[:-1]) < 0)
        if len(flips):
            add("warning", f"{label}: quaternion sign flips at key {flips[0] + 1}; engines interpolating componentwise spin the eye")
    elif path == "weights":
        mesh = gltf.meshes[node.mesh] if node.mesh is not None else None
        targets = len(mesh.primitives[0].targets or []) if mesh and mesh.primitives else 0
        if values.size != len(times) * targets:
            add("error", f"{label}: {values.size} weights for {len(times)} keys x {targets} targets")
        elif np.any((values < -1e-6) | (values > 1 + 1e-6)):
            add("warning", f"{label}: weights outside [0, 1]")
