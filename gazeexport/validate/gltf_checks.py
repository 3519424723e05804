"""Our own structural checks of a glTF gaze animation (beside the Khronos validator's).

They check what engines need to play the animation as it is: a file that reads safely (the
container, strict JSON, the typed schema of gazeexport.formats.gltf_schema, buffers by the
export's URI rules), an animation with rotation and/or weights channels, finite keys at
strictly increasing times, unit quaternions continuous in sign, a weights output of (keys x
targets) values in [0, 1], named morph targets (``mesh.extras.targetNames``) and no required
extension. Keyframes in EXT_meshopt_compression views are decoded to be checked, and normalized
integer keys (KHR_mesh_quantization) are read as the floats they stand for. Each check runs on
its own: a broken part is one finding, never a crash.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.formats import uris
from gazeexport.formats.accessors import AccessorReader
from gazeexport.formats.gltf_files import buffer_data, read_gltf, usable_sizes, views_past_their_buffer
from gazeexport.formats.gltf_schema import check_document

from .report import FileReport

SOURCE = "gazeexport glTF checks"
BROKEN = (LookupError, TypeError, ValueError, AttributeError, ArithmeticError)  # what a malformed part raises


@contextmanager
def guarded(add, what: str):
    """Run a check; when the part it reads is malformed, one error finding (``what``: the part) instead."""
    try:
        yield
    except BROKEN as error:  # InputError is a ValueError
        add("error", f"{what}: {' '.join(str(error).split()) or type(error).__name__}")


def check(path: Path, report: FileReport) -> None:
    """Add our structural findings for a .glb / .gltf file to the report."""
    add = lambda severity, message: report.add(severity, SOURCE, message)  # noqa: E731
    try:
        gltf, bin_chunk = read_gltf(path)
    except InputError as error:
        add("error", f"cannot read the file as glTF: {error}")
        return
    with guarded(add, "the glTF JSON"):
        check_document(gltf)
    buffers = []
    for index in range(len(gltf.get("buffers", [])) if isinstance(gltf.get("buffers"), list) else 0):
        buffers.append(b"")
        with guarded(add, f"buffer {index}"):
            buffers[-1] = buffer_data(path, gltf, index, bin_chunk)
    with guarded(add, "bufferViews"):
        for index, end, size in views_past_their_buffer(gltf, usable_sizes(gltf, [len(b) for b in buffers])):
            add("error", f"bufferView {index} ends at byte {end}, past its buffer ({size} bytes)")
    for index, image in enumerate(gltf.get("images", []) if isinstance(gltf.get("images"), list) else []):
        with guarded(add, f"image {index}"):
            uris.local_path(path, image.get("uri", "data:"), f"image {index}")
    with guarded(add, "extensionsRequired"):
        if gltf.get("extensionsRequired"):
            add("error", f"requires extensions {gltf['extensionsRequired']}: not every engine plays it")
    with guarded(add, "meshes"):
        for index, mesh in enumerate(gltf.get("meshes", [])):
            with guarded(add, f"mesh {index}"):
                _check_names(add, index, mesh)
    with guarded(add, "animations"):
        _check_animations(add, report, gltf, AccessorReader(gltf, buffers))


def _check_names(add, index: int, mesh: dict) -> None:
    targets = _target_count(mesh)
    extras = mesh.get("extras")
    names = extras.get("targetNames") if isinstance(extras, dict) else None
    if targets and (not isinstance(names, list) or len(names) != targets):
        add(
            "warning",
            f"mesh {mesh.get('name') or index} has {targets} morph targets but extras.targetNames names "
            f"{len(names) if isinstance(names, list) else 0}",
        )


def _check_animations(add, report: FileReport, gltf: dict, reader: AccessorReader) -> None:
    if not gltf.get("animations"):
        add("error", "no animation")
        return
    animated = []
    for a, animation in enumerate(gltf["animations"]):
        with guarded(add, f"animation {a}"):
            _check_animation(add, gltf, reader, a, animation, animated)
    rotations = [a for a in animated if a.endswith(".rotation")]
    weights = [a for a in animated if a.endswith(".weights")]
    if not rotations and not weights:
        add("error", "the animation turns no node and moves no morph target")
    report.checkers.append(
        f"{SOURCE}: {len(rotations)} rotation channels ({', '.join(rotations)}), {len(weights)} weights channels "
        f"({', '.join(weights)})"
    )


def _check_animation(add, gltf: dict, reader: AccessorReader, a: int, animation: dict, animated: list[str]) -> None:
    seen = set()
    for c, channel in enumerate(animation["channels"]):
        with guarded(add, f"animation {a} channel {c}"):
            target = channel["target"]
            node = gltf["nodes"][target["node"]]
            label = f"{node.get('name') or target['node']}.{target['path']}"
            if (target["node"], target["path"]) in seen:
                add("error", f"animation {animation.get('name')!r} animates {label} twice")
            seen.add((target["node"], target["path"]))
            animated.append(label)
            sampler = animation["samplers"][channel["sampler"]]
            times = reader.read(sampler["input"])[:, 0]
            values = reader.floats(sampler["output"])
            interpolation = sampler.get("interpolation", "LINEAR")
            _check_channel(add, label, target["path"], interpolation, times, values, gltf, node)


def _check_channel(add, label, path, interpolation, times, values, gltf, node) -> None:
    for what, keys in (("key times", times), ("keyframe values", values)):
        finite = np.isfinite(np.asarray(keys, float))
        bad = np.flatnonzero(~(finite.all(axis=1) if finite.ndim > 1 else finite))
        if len(bad):
            add("error", f"{label}: {what} not finite (NaN or infinity) at key {int(bad[0])}")
            return  # the other checks would only repeat it
    if np.any(np.diff(times) <= 0):
        add("error", f"{label}: key times do not increase strictly")
    if interpolation != "LINEAR":
        add("info", f"{label}: {interpolation} interpolation (gazeexport writes LINEAR)")
    if path == "rotation":
        norms = np.linalg.norm(np.asarray(values, float), axis=1)
        off = ~(np.abs(norms - 1) <= 1e-3)  # NaN-safe: a NaN length is off
        if np.any(off):
            add("error", f"{label}: quaternion not of unit length at key {int(np.argmax(off))}")
        flips = np.flatnonzero(np.einsum("ij,ij->i", values[1:], values[:-1]) < 0)
        if len(flips):
            add(
                "warning",
                f"{label}: quaternion sign flips at key {flips[0] + 1}; engines interpolating componentwise spin the "
                "eye",
            )
    elif path == "weights":
        targets = _target_count(gltf["meshes"][node["mesh"]]) if "mesh" in node else 0
        if values.size != len(times) * targets:
            add("error", f"{label}: {values.size} weights for {len(times)} keys x {targets} targets")
        elif np.any((values < -1e-6) | (values > 1 + 1e-6)):
            add("warning", f"{label}: weights outside [0, 1]")


def _target_count(mesh: dict) -> int:
    primitives = mesh.get("primitives", [])
    return len(primitives[0].get("targets", [])) if primitives else 0
