"""The typed shape of the glTF JSON the tool reads (msgspec Structs), checked at the door.

Only what some code reads is typed: buffers, views, accessors (sparse too), nodes, meshes and
primitives, skins, animations, images, scenes, and the VRM extensions' humanoid, expressions,
lookAt (VRM 1.0, ``VRMC_vrm``) and humanoid, blendShapeMaster, firstPerson (VRM 0.x, ``VRM``).
Unknown fields pass; numbers must be finite (float32 range), indices whole and naming an object
that exists. The document itself stays the plain JSON value (``check_document`` only checks it).
"""

from __future__ import annotations

import re
from typing import Annotated, Any

import msgspec
from msgspec import UNSET, Meta, Struct, UnsetType, field

FLOAT32_MAX = 3.4028234663852886e38
Index = Annotated[int, Meta(ge=0, le=2**31 - 1)]  # a position in one of the document's lists
Size = Annotated[int, Meta(ge=0, le=2**53)]  # bytes or a count
Number = Annotated[float, Meta(ge=-FLOAT32_MAX, le=FLOAT32_MAX)]  # finite
Positive = Annotated[float, Meta(gt=0, le=FLOAT32_MAX)]
Stride = Annotated[int, Meta(ge=4, le=252, multiple_of=4)]  # bytes between elements, as glTF allows
Vec3 = Annotated[list[Number], Meta(min_length=3, max_length=3)]
Vec4 = Annotated[list[Number], Meta(min_length=4, max_length=4)]
Mat4 = Annotated[list[Number], Meta(min_length=16, max_length=16)]  # column-major


class _Object(Struct, rename="camel"):
    """A JSON object with these fields typed (camelCase in the file) and any others allowed."""


class Asset(_Object):
    version: str


class MeshoptFallback(_Object):
    fallback: bool | UnsetType = UNSET


class BufferExtensions(_Object):
    meshopt: MeshoptFallback | UnsetType = field(default=UNSET, name="EXT_meshopt_compression")


class Buffer(_Object):
    byte_length: Size
    uri: str | UnsetType = UNSET
    extensions: BufferExtensions | UnsetType = UNSET


class BufferView(_Object):
    buffer: Index
    byte_length: Size
    byte_offset: Size | UnsetType = UNSET
    byte_stride: Stride | UnsetType = UNSET


class SparseIndices(_Object):
    buffer_view: Index
    component_type: int
    byte_offset: Size | UnsetType = UNSET


class SparseValues(_Object):
    buffer_view: Index
    byte_offset: Size | UnsetType = UNSET


class Sparse(_Object):
    count: Size
    indices: SparseIndices
    values: SparseValues


class Accessor(_Object):
    component_type: int
    count: Size
    type: str
    buffer_view: Index | UnsetType = UNSET
    byte_offset: Size | UnsetType = UNSET
    sparse: Sparse | UnsetType = UNSET


class Node(_Object):
    name: str | UnsetType = UNSET
    children: list[Index] | UnsetType = UNSET
    mesh: Index | UnsetType = UNSET
    skin: Index | UnsetType = UNSET
    translation: Vec3 | UnsetType = UNSET
    rotation: Vec4 | UnsetType = UNSET
    scale: Vec3 | UnsetType = UNSET
    matrix: Mat4 | UnsetType = UNSET
    weights: list[Number] | UnsetType = UNSET


class Primitive(_Object):
    attributes: dict[str, Index]
    indices: Index | UnsetType = UNSET
    targets: list[dict[str, Index]] | UnsetType = UNSET


class Mesh(_Object):
    primitives: list[Primitive]
    name: str | UnsetType = UNSET
    weights: list[Number] | UnsetType = UNSET
    extras: Any = UNSET  # any JSON (glTF's rule); targetNames is read only when it is a list of strings


class Skin(_Object):
    joints: list[Index]
    inverse_bind_matrices: Index | UnsetType = UNSET
    skeleton: Index | UnsetType = UNSET


class Target(_Object):
    path: str
    node: Index | UnsetType = UNSET


class Channel(_Object):
    sampler: Index
    target: Target


class Sampler(_Object):
    input: Index
    output: Index
    interpolation: str | UnsetType = UNSET


class Animation(_Object):
    channels: list[Channel]
    samplers: list[Sampler]
    name: str | UnsetType = UNSET


class Image(_Object):
    uri: str | UnsetType = UNSET
    buffer_view: Index | UnsetType = UNSET


class Scene(_Object):
    nodes: list[Index] | UnsetType = UNSET


# VRM 1.0 (VRMC_vrm): what rig mapping reads; a null where an object may be is read as absent.
class HumanBone(_Object):
    node: Index | UnsetType = UNSET


class Humanoid(_Object):
    human_bones: dict[str, HumanBone | None] | None = None


class MorphTargetBind(_Object):
    node: Index | UnsetType = UNSET
    index: Index | UnsetType = UNSET
    weight: Number | UnsetType = UNSET


class Expression(_Object):
    morph_target_binds: list[MorphTargetBind] | None = None


class Expressions(_Object):
    preset: dict[str, Expression | None] | None = None
    custom: dict[str, Expression | None] | None = None


class RangeMap(_Object):
    input_max_value: Positive | UnsetType = UNSET
    output_scale: Number | UnsetType = UNSET


class LookAt(_Object):
    type: str | UnsetType = UNSET
    range_map_horizontal_inner: RangeMap | None = None
    range_map_horizontal_outer: RangeMap | None = None
    range_map_vertical_down: RangeMap | None = None
    range_map_vertical_up: RangeMap | None = None


class Vrm1(_Object):
    humanoid: Humanoid | None = None
    expressions: Expressions | None = None
    look_at: LookAt | None = None


# VRM 0.x (VRM)
class Vrm0Bone(_Object):
    bone: str | UnsetType = UNSET
    node: Index | UnsetType = UNSET


class Vrm0Humanoid(_Object):
    human_bones: list[Vrm0Bone] | None = None


class Vrm0Bind(_Object):
    mesh: Index | UnsetType = UNSET
    index: Index | UnsetType = UNSET
    weight: Number | UnsetType = UNSET


class BlendShapeGroup(_Object):
    preset_name: str | UnsetType = UNSET
    binds: list[Vrm0Bind] | None = None


class BlendShapeMaster(_Object):
    blend_shape_groups: list[BlendShapeGroup] | None = None


class Vrm0Range(_Object):
    x_range: Positive | UnsetType = UNSET
    y_range: Number | UnsetType = UNSET


class FirstPerson(_Object):
    look_at_type_name: str | UnsetType = UNSET
    look_at_horizontal_inner: Vrm0Range | None = None
    look_at_horizontal_outer: Vrm0Range | None = None
    look_at_vertical_down: Vrm0Range | None = None
    look_at_vertical_up: Vrm0Range | None = None


class Vrm0(_Object):
    humanoid: Vrm0Humanoid | None = None
    blend_shape_master: BlendShapeMaster | None = None
    first_person: FirstPerson | None = None


class Extensions(_Object):
    vrm1: Vrm1 | UnsetType = field(default=UNSET, name="VRMC_vrm")
    vrm0: Vrm0 | UnsetType = field(default=UNSET, name="VRM")


class Gltf(_Object):
    asset: Asset
    buffers: list[Buffer] = []
    buffer_views: list[BufferView] = []
    accessors: list[Accessor] = []
    nodes: list[Node] = []
    meshes: list[Mesh] = []
    skins: list[Skin] = []
    animations: list[Animation] = []
    images: list[Image] = []
    scenes: list[Scene] = []
    scene: Index | UnsetType = UNSET
    extensions: Extensions | UnsetType = UNSET
    extensions_required: list[str] | UnsetType = UNSET


_BOUND = re.compile(r"Expected `float` [<>]=? -?3\.4028234663852886e\+38")  # the float32 range: "finite"


def check_document(document) -> None:
    """Check a glTF JSON value against the types above and its indices against the lists they
    name; ValueError with the first problem and its JSON path (``$.nodes[3].rotation: ...``)."""
    _check_indices(typed(document, Gltf))


def typed(value, kind: type[Struct], where: str = "$"):
    """A JSON value read as ``kind``; ValueError with the first problem and its JSON path, ``where`` being the
    value's own path in its document (``$.extensions.VRM.humanoid[2].node: Expected int >= 0``)."""
    try:
        return msgspec.convert(value, kind)
    except msgspec.ValidationError as error:
        text, _, at = str(error).partition(" - at ")
        text = _BOUND.sub("Expected a finite number", text)
        raise ValueError(f"{where}{at.strip('`')[1:]}: {text.replace('`', '')}") from None


def _check_indices(gltf: Gltf) -> None:
    counts = {
        "buffer": len(gltf.buffers),
        "bufferView": len(gltf.buffer_views),
        "accessor": len(gltf.accessors),
        "node": len(gltf.nodes),
        "mesh": len(gltf.meshes),
        "skin": len(gltf.skins),
        "scene": len(gltf.scenes),
    }

    def ref(where: str, value, kind: str) -> None:
        if value is not UNSET and value >= counts[kind]:
            raise ValueError(f"{where}: names {kind} {value}, which does not exist (the file has {counts[kind]})")

    for i, view in enumerate(gltf.buffer_views):
        ref(f"$.bufferViews[{i}].buffer", view.buffer, "buffer")
    for i, accessor in enumerate(gltf.accessors):
        ref(f"$.accessors[{i}].bufferView", accessor.buffer_view, "bufferView")
        if accessor.sparse is not UNSET:
            ref(f"$.accessors[{i}].sparse.indices.bufferView", accessor.sparse.indices.buffer_view, "bufferView")
            ref(f"$.accessors[{i}].sparse.values.bufferView", accessor.sparse.values.buffer_view, "bufferView")
    for i, node in enumerate(gltf.nodes):
        for j, child in enumerate(node.children or ()):
            ref(f"$.nodes[{i}].children[{j}]", child, "node")
        ref(f"$.nodes[{i}].mesh", node.mesh, "mesh")
        ref(f"$.nodes[{i}].skin", node.skin, "skin")
    for i, mesh in enumerate(gltf.meshes):
        for j, primitive in enumerate(mesh.primitives):
            where = f"$.meshes[{i}].primitives[{j}]"
            for name, accessor in primitive.attributes.items():
                ref(f"{where}.attributes.{name}", accessor, "accessor")
            ref(f"{where}.indices", primitive.indices, "accessor")
            for k, target in enumerate(primitive.targets or ()):
                for name, accessor in target.items():
                    ref(f"{where}.targets[{k}].{name}", accessor, "accessor")
    for i, skin in enumerate(gltf.skins):
        for j, joint in enumerate(skin.joints):
            ref(f"$.skins[{i}].joints[{j}]", joint, "node")
        ref(f"$.skins[{i}].inverseBindMatrices", skin.inverse_bind_matrices, "accessor")
        ref(f"$.skins[{i}].skeleton", skin.skeleton, "node")
    for i, animation in enumerate(gltf.animations):
        counts["sampler"] = len(animation.samplers)
        for j, channel in enumerate(animation.channels):
            ref(f"$.animations[{i}].channels[{j}].sampler", channel.sampler, "sampler")
            ref(f"$.animations[{i}].channels[{j}].target.node", channel.target.node, "node")
        for j, sampler in enumerate(animation.samplers):
            ref(f"$.animations[{i}].samplers[{j}].input", sampler.input, "accessor")
            ref(f"$.animations[{i}].samplers[{j}].output", sampler.output, "accessor")
    for i, image in enumerate(gltf.images):
        ref(f"$.images[{i}].bufferView", image.buffer_view, "bufferView")
    ref("$.scene", gltf.scene, "scene")
    for i, scene in enumerate(gltf.scenes):
        for j, node in enumerate(scene.nodes or ()):
            ref(f"$.scenes[{i}].nodes[{j}]", node, "node")
