"""A user's glTF asset (.glb, .vrm, .gltf): read it safely, add one animation, keep the rest.

Reading checks what a hostile or broken file could use to make us read out of bounds or
fetch files: the GLB container (magic, version, lengths, chunk order), the JSON, buffer and
image URIs (only ``data:`` URIs and relative paths inside the asset's folder), buffer views
and accessors that would reach past their buffer, and the node tree (one parent per node,
no cycles). Mesh data is never decoded for writing, so compressed meshes (Draco, meshopt) and
any other extension pass through untouched; a head that gazes by look shapes has those
targets' deltas read (shapes.py) to see that they move its eyeballs.

Writing appends: the animation's bytes go after the existing binary data (GLB: at the end
of the BIN chunk; .gltf: in a new .bin file beside the output), so no existing buffer view
moves and every original byte of the binary data stays where it was (the trap in
``EXT_meshopt_compression``, whose offsets a repacking writer would break). The JSON keeps
every existing object as it was; the additions are buffer views, accessors, one animation and
the new buffer length (.gltf: one more buffer). The one change to an existing object: an
animated node (an eye joint, or a mesh node whose weights are keyed) given as a ``matrix`` is
rewritten as the same translation, rotation and scale, since glTF forbids animating a node
with a matrix.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.core.files import read_regular, shown
from gazeexport.core.limits import MAX_ASSET_FILE_BYTES
from gazeexport.core.rotation import decompose
from gazeexport.formats import glb, uris
from gazeexport.formats.accessors import BufferBuilder, element_bytes
from gazeexport.formats.gltf_animation import AnimationBuilder
from gazeexport.formats.gltf_files import buffer_data, linked_file, parse_gltf, usable_sizes, views_past_their_buffer
from gazeexport.formats.gltf_schema import check_document
from gazeexport.formats.suffixes import GLTF_CONTAINERS, suffix

from .mapping.scene import Scene, SceneNode
from .shapes import GltfShapes

MAX_COUNT = 1 << 28
UNIT_TOLERANCE = 0.01  # how far from 1 a rest rotation's length may be (exporters write float32: 1e-7)


@dataclass
class GltfAsset:
    """A parsed asset: its JSON document, the GLB BIN chunk (or None) and any chunks after it."""

    path: Path
    container: str  # "glb" (.glb, .vrm) or "gltf"
    document: dict
    bin_chunk: bytes | None
    extra_chunks: bytes = b""
    notes: list[str] = field(default_factory=list)  # what was accepted that a stricter reader would refuse


def read_asset(path: Path) -> GltfAsset:
    """Parse and check a .glb/.vrm/.gltf file; InputError (one line) for anything unsafe or broken."""
    return read_asset_bytes(path, read_regular(path, "character file", MAX_ASSET_FILE_BYTES))


def read_asset_bytes(path: Path, data: bytes) -> GltfAsset:
    """Parse and check an asset's bytes as if read from ``path`` (whose folder holds its files)."""
    path = Path(path)
    container = GLTF_CONTAINERS.get(suffix(path))
    if container is None:
        raise InputError(f"{shown(path)}: a glTF character must be .glb, .vrm or .gltf")
    document, bin_chunk, extra = parse_gltf(path, data, container)
    if not isinstance(document.get("asset"), dict) or not str(document["asset"].get("version", "")).startswith("2."):
        raise InputError(f"{shown(path)}: not a glTF 2.0 document (asset.version must be 2.x)")
    try:
        check_document(document)
    except ValueError as error:
        raise InputError(f"{shown(path)}: {error}") from None
    asset = GltfAsset(path, container, document, bin_chunk, extra)
    _check_buffers(asset)
    return asset


def local_file(asset: GltfAsset, uri: str, what: str) -> Path | None:
    """The file a relative URI names inside the asset's folder; None for a data: URI (uris.local_path's rules)."""
    return uris.local_path(asset.path, uri, what)


def buffer_bytes(asset: GltfAsset, index: int) -> int:
    """How many bytes buffer ``index`` really has (GLB BIN chunk, data: URI or file)."""
    return len(buffer_data(asset.path, asset.document, index, asset.bin_chunk))


def _check_buffers(asset: GltfAsset) -> None:
    """Refuse buffer views and accessors that reach past their data, and unsafe URIs. A view is
    measured against the buffer's real bytes (a GLB's BIN chunk may hold more than its declared
    byteLength: Blender's VRM exporter writes such files and clients read them)."""
    doc, where = asset.document, shown(asset.path)
    sizes = usable_sizes(doc, [buffer_bytes(asset, i) for i in range(len(doc.get("buffers", [])))])
    for i, buffer in enumerate(doc.get("buffers", [])):
        declared = buffer["byteLength"]
        if declared > sizes[i]:
            raise InputError(f"{where}: buffer {i} declares {declared} bytes but has {sizes[i]}")
        if declared < sizes[i] and i == 0 and asset.bin_chunk is not None:
            asset.notes.append(
                f"warning: buffer 0 declares {declared} bytes but its BIN chunk holds {sizes[i]}; read as the chunk "
                "(as Blender and three.js do), and the copy declares the chunk's length"
            )
    for image_index, image in enumerate(doc.get("images", [])):
        if "uri" in image:
            local_file(asset, image["uri"], f"image {image_index}")
    for i, end, _ in views_past_their_buffer(doc, sizes):
        raise InputError(f"{where}: bufferView {i} ends at byte {end}, past its buffer")
    views = doc.get("bufferViews", [])
    for i, accessor in enumerate(doc.get("accessors", [])):
        count = accessor["count"]
        if count > MAX_COUNT:
            raise InputError(f"{where}: accessor {i} has an absurd count ({count})")
        element = element_bytes(accessor["componentType"], accessor["type"])
        if element == 0:
            raise InputError(f"{where}: accessor {i} has an unknown componentType or type")
        if "bufferView" not in accessor:
            continue
        view = views[accessor["bufferView"]]
        stride = view.get("byteStride", element)
        end = accessor.get("byteOffset", 0) + (stride * (count - 1) + element if count else 0)
        if end > view["byteLength"]:
            raise InputError(
                f"{where}: accessor {i} reads {end} bytes from bufferView {accessor['bufferView']} of "
                f"{view['byteLength']}"
            )


def scene_of(asset: GltfAsset) -> Scene:
    """The asset's node tree as a Scene (keys are glTF node indices)."""
    doc, where = asset.document, shown(asset.path)
    nodes, meshes = doc.get("nodes", []), doc.get("meshes", [])
    parents: dict[int, int] = {}
    for index, node in enumerate(nodes):
        for child in node.get("children", []):
            if child in parents or child == index:
                raise InputError(f"{where}: node {index} has a bad or shared child {child!r}")
            parents[child] = index
    rooted: set[int] = set()  # nodes whose ancestors are known to end at a root: each is walked once
    for start in range(len(nodes)):  # a cycle would loop forever when resolving world transforms
        chain, at = set(), start
        while at in parents and at not in rooted:
            if at in chain:
                raise InputError(f"{where}: the node tree has a cycle through node {at}")
            chain.add(at)
            at = parents[at]
        rooted |= chain
    skins = [tuple(skin["joints"]) for skin in doc.get("skins", [])]
    joints = {j for skin in skins for j in skin}
    result = []
    for index, node in enumerate(nodes):
        translation, rotation, scale = node_trs(node, asset, index)
        mesh = node.get("mesh")
        targets: tuple[str, ...] = ()
        defaults: tuple[float, ...] = ()
        if mesh is not None:
            targets = mesh_target_names(meshes[mesh])
            defaults = tuple(node.get("weights") or meshes[mesh].get("weights") or [0.0] * len(targets))
        result.append(
            SceneNode(
                name=str(node.get("name", f"node{index}")),
                parent=parents.get(index),
                translation=translation,
                rotation=rotation,
                scale=scale,
                targets=targets,
                weights=defaults,
                skinned="skin" in node and mesh is not None,
                mesh=mesh,
                joint=index in joints,
                skin_joints=_skin_joints(node, skins),
                key=index,
            )
        )
    scene = Scene(tuple(result), doc.get("extensions", {}), shapes=GltfShapes(asset))
    if not np.all(np.isfinite(scene.world_matrices())):
        raise InputError(f"{where}: the node transforms overflow (numbers too large to place the nodes)")
    return scene


def _skin_joints(node: dict, skins: list[tuple[int, ...]]) -> tuple[int, ...]:
    return skins[node["skin"]] if "skin" in node else ()


def mesh_target_names(mesh: dict) -> tuple[str, ...]:
    """Morph target names of a mesh: ``extras.targetNames`` (what exporters write), else target0..."""
    primitives = mesh.get("primitives") or [{}]
    count = len(primitives[0].get("targets", []) or [])
    names = (mesh.get("extras") or {}).get("targetNames") if isinstance(mesh.get("extras"), dict) else None
    if isinstance(names, list) and len(names) == count and all(isinstance(n, str) for n in names):
        return tuple(names)
    return tuple(f"target{i}" for i in range(count))


def node_trs(node: dict, asset: GltfAsset, index: int):
    """A node's rest (translation, rotation unit quaternion, scale); a matrix is decomposed (no shear allowed)."""
    if "matrix" in node:
        try:
            trs = decompose(np.array(node["matrix"], dtype=float).reshape(4, 4).T)  # glTF stores column-major
        except ValueError as error:
            raise InputError(
                f"{shown(asset.path)}: node {index} has a matrix with {error}; it cannot be animated"
            ) from None
    else:
        trs = (
            tuple(node.get("translation", (0.0, 0.0, 0.0))),
            tuple(node.get("rotation", (0.0, 0.0, 0.0, 1.0))),
            tuple(node.get("scale", (1.0, 1.0, 1.0))),
        )
    length = float(np.linalg.norm(trs[1]))
    if not abs(length - 1) <= UNIT_TOLERANCE:
        raise InputError(
            f"{shown(asset.path)}: node {index} has a rotation of length {length:g}, not a unit quaternion"
        )
    return trs


def _unique_name(existing: list[dict], wanted: str) -> str:
    names = {a.get("name") for a in existing}
    name, number = wanted, 2
    while name in names:
        name, number = f"{wanted} ({number})", number + 1
    return name


def add_animation(asset: GltfAsset, scene: Scene, curves, output: Path, name: str) -> dict[Path, bytes]:
    """The files of a copy of the asset with ``curves`` (Curves (keyed by node)) as one more animation.

    GLB/VRM: one file, the animation's data appended to the BIN chunk. .gltf: the JSON, a
    new ``<output stem>.bin`` holding only the animation's data and, when ``output`` is in
    another folder, copies of the files the original names (same relative paths), so every
    URI stays as it was.
    """
    doc = copy.deepcopy(asset.document)
    for key in ("buffers", "bufferViews", "accessors", "animations"):
        doc.setdefault(key, [])
    if asset.container == "glb":
        if asset.bin_chunk is None and doc["buffers"] and "uri" in doc["buffers"][0]:
            raise InputError(
                f"{shown(asset.path)}: a GLB without a BIN chunk whose first buffer is a file is not supported; "
                "convert it to .gltf"
            )
        original = asset.bin_chunk or b""
        original += b"\0" * (-len(original) % 4)  # a valid BIN chunk is already 4-byte aligned
        buffer_index, base = 0, len(original)
        if not doc["buffers"]:
            doc["buffers"].append({"byteLength": 0})
    else:
        buffer_index, base = len(doc["buffers"]), 0
        doc["buffers"].append({"byteLength": 0, "uri": output.with_suffix(".bin").name})
    buffer = BufferBuilder(doc["bufferViews"], doc["accessors"], buffer_index, base)
    clip = AnimationBuilder(buffer, curves.times)
    for path, by_node in (("rotation", curves.rotations), ("weights", curves.weights)):
        for node, values in by_node.items():
            _trs_instead_of_matrix(doc["nodes"][node], scene.nodes[node])  # glTF forbids animating a matrix node
            clip.add(node, path, values.reshape(-1, 4) if path == "rotation" else values.ravel())
    doc["animations"].append(
        {"name": _unique_name(doc["animations"], name), "channels": clip.channels, "samplers": clip.samplers}
    )
    doc["buffers"][buffer_index]["byteLength"] = base + len(buffer.data)
    if asset.container == "gltf":
        text = (json.dumps(doc, indent=1, ensure_ascii=False) + "\n").encode("utf-8")
        return {
            **_companions(asset, asset.document, output.parent.resolve()),
            output.with_suffix(".bin"): bytes(buffer.data),
            output: text,
        }
    text = json.dumps(doc, separators=(",", ":"), ensure_ascii=False).encode("utf-8")
    return {output: glb.join(text, original + bytes(buffer.data), asset.extra_chunks)}


def _trs_instead_of_matrix(node: dict, scene_node: SceneNode) -> None:
    if "matrix" in node:
        del node["matrix"]
        node.update(
            translation=list(scene_node.translation), rotation=list(scene_node.rotation), scale=list(scene_node.scale)
        )


def _companions(asset: GltfAsset, document: dict, target: Path) -> dict[Path, bytes]:
    """The files the asset's relative URIs name, copied to the same names under ``target``
    (nothing when ``target`` is the asset's own folder), so the copy keeps its URIs as they are."""
    source = asset.path.resolve().parent
    if source == target:
        return {}
    files = {}
    for key in ("buffers", "images"):
        for index, item in enumerate(document.get(key, [])):
            uri = item.get("uri")
            local = local_file(asset, uri, f"{key[:-1]} {index}") if uri is not None else None
            if local is not None and local.is_file():
                files[target / local.relative_to(source)] = linked_file(asset.path, uri, f"{key[:-1]} {index}")
    return files
