"""The VRM extensions' JSON as their specifications' schemas state it (msgspec Structs).

What ``validate`` checks (gazeexport.validate.vrm_checks) and ``plot`` reads of a .vrma
(gazeexport.animation.vrma_clip), from vrm-c/vrm-specification: ``VRMC_vrm`` 1.0
(specification/VRMC_vrm-1.0/schema), the VRM 0.x ``VRM`` extension (specification/0.0/schema) and
``VRMC_vrm_animation`` 1.0. What a schema requires is required here, its enums are Literals and its
bounds Meta bounds (but the lookAt range maps', which vrm_checks holds to the stricter rule
retargeting applies), so reading a part with gazeexport.formats.gltf_schema.typed names the first
thing it breaks. Each extension's root is ``*Parts``: every part kept as plain JSON, and so is each
entry of a map by name (human bones, expressions), so each is typed (and reported, with its path)
on its own. Fields nothing reads pass untyped. gltf_schema's own VRM structs type only what
retargeting reads and tolerate the rest; these are the stricter reading of a checker. ``Host``
reads the glTF parts the extensions' indices point into.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from msgspec import UNSET, Meta, Struct, UnsetType, field

from gazeexport.formats.gltf_schema import Accessor, Animation, Buffer, Image, Index, Mesh, Node, Number, Vec3

HUMAN_BONES = (
    "hips", "spine", "chest", "upperChest", "neck", "head", "leftEye", "rightEye", "jaw",
    "leftUpperLeg", "leftLowerLeg", "leftFoot", "leftToes", "rightUpperLeg", "rightLowerLeg", "rightFoot", "rightToes",
    "leftShoulder", "leftUpperArm", "leftLowerArm", "leftHand",
    "rightShoulder", "rightUpperArm", "rightLowerArm", "rightHand",
    "leftThumbMetacarpal", "leftThumbProximal", "leftThumbDistal",
    "leftIndexProximal", "leftIndexIntermediate", "leftIndexDistal",
    "leftMiddleProximal", "leftMiddleIntermediate", "leftMiddleDistal",
    "leftRingProximal", "leftRingIntermediate", "leftRingDistal",
    "leftLittleProximal", "leftLittleIntermediate", "leftLittleDistal",
    "rightThumbMetacarpal", "rightThumbProximal", "rightThumbDistal",
    "rightIndexProximal", "rightIndexIntermediate", "rightIndexDistal",
    "rightMiddleProximal", "rightMiddleIntermediate", "rightMiddleDistal",
    "rightRingProximal", "rightRingIntermediate", "rightRingDistal",
    "rightLittleProximal", "rightLittleIntermediate", "rightLittleDistal",
)  # fmt: skip
"""VRMC_vrm 1.0's humanoid bones (VRMC_vrm.humanoid.humanBones.schema.json)."""
REQUIRED_BONES = (
    "hips", "spine", "head",
    "leftUpperLeg", "leftLowerLeg", "leftFoot", "rightUpperLeg", "rightLowerLeg", "rightFoot",
    "leftUpperArm", "leftLowerArm", "leftHand", "rightUpperArm", "rightLowerArm", "rightHand",
)  # fmt: skip
"""The bones VRMC_vrm 1.0 and VRMC_vrm_animation 1.0 require (the humanBones schemas' ``required``)."""
ANIMATION_BONES = tuple(b for b in HUMAN_BONES if b not in ("leftEye", "rightEye"))
"""VRMC_vrm_animation's humanoid bones: VRMC_vrm's but the eyes, which its lookAt turns."""
REQUIRED_BONES_0 = ("chest", "neck", *REQUIRED_BONES)
"""The bones VRM 0.x's table of defined bones marks required (specification/0.0/README.md; not in its schema)."""
HUMAN_BONES_0 = (
    *(b for b in HUMAN_BONES if b != "leftThumbMetacarpal" and b != "rightThumbMetacarpal"),
    "leftThumbIntermediate", "rightThumbIntermediate",
)  # fmt: skip
"""VRM 0.x's humanoid bones (vrm.humanoid.bone.schema.json's enum): 1.0's with Intermediate thumbs for Metacarpal."""
PRESETS = (
    "happy", "angry", "sad", "relaxed", "surprised", "aa", "ih", "ou", "ee", "oh",
    "blink", "blinkLeft", "blinkRight", "lookUp", "lookDown", "lookLeft", "lookRight", "neutral",
)  # fmt: skip
"""VRMC_vrm 1.0's preset expressions (VRMC_vrm.expressions.schema.json)."""
LOOK_PRESETS = ("lookUp", "lookDown", "lookLeft", "lookRight")
ANIMATION_PRESETS = tuple(p for p in PRESETS if p not in LOOK_PRESETS)
"""VRMC_vrm_animation's preset expressions: VRMC_vrm's but the look ones, which its lookAt carries."""
PRESETS_0 = (
    "unknown", "neutral", "a", "i", "u", "e", "o", "blink", "joy", "angry", "sorrow", "fun",
    "lookup", "lookdown", "lookleft", "lookright", "blink_l", "blink_r",
)  # fmt: skip
"""VRM 0.x's blend shape group presets (vrm.blendshape.group.schema.json)."""

Name = Annotated[str, Meta(min_length=1)]
Override = Literal["none", "block", "blend"]


class _Object(Struct, rename="camel"):
    """A JSON object with these fields typed (camelCase in the file) and any others allowed."""


# VRMC_vrm 1.0
class Vrm1Parts(_Object):
    spec_version: Any = UNSET
    meta: Any = UNSET
    humanoid: Any = UNSET
    look_at: Any = UNSET
    expressions: Any = UNSET
    first_person: Any = UNSET


class VrmMeta(_Object):
    name: Name
    authors: Annotated[list[Name], Meta(min_length=1)]
    license_url: str
    version: str | UnsetType = UNSET
    thumbnail_image: Index | UnsetType = UNSET
    avatar_permission: Literal["onlyAuthor", "onlySeparatelyLicensedPerson", "everyone"] | UnsetType = UNSET
    commercial_usage: Literal["personalNonProfit", "personalProfit", "corporation"] | UnsetType = UNSET
    credit_notation: Literal["required", "unnecessary"] | UnsetType = UNSET
    modification: Literal["prohibited", "allowModification", "allowModificationRedistribution"] | UnsetType = UNSET
    allow_excessively_violent_usage: bool | UnsetType = UNSET
    allow_excessively_sexual_usage: bool | UnsetType = UNSET
    allow_political_or_religious_usage: bool | UnsetType = UNSET
    allow_antisocial_or_hate_usage: bool | UnsetType = UNSET
    allow_redistribution: bool | UnsetType = UNSET


class NodeRef(_Object):
    """A human bone (VRMC_vrm, VRMC_vrm_animation), or a .vrma's expression: the node it is."""

    node: Index


class Humanoid(_Object):
    human_bones: dict[str, Any]  # name -> NodeRef


class RangeMap(_Object):
    input_max_value: Number | UnsetType = UNSET  # degrees
    output_scale: Number | UnsetType = UNSET  # degrees (type bone) or an expression weight


class LookAt(_Object):
    type: Literal["bone", "expression"] | UnsetType = UNSET
    offset_from_head_bone: Vec3 | UnsetType = UNSET  # metres, in the head bone's space
    range_map_horizontal_inner: RangeMap | UnsetType = UNSET
    range_map_horizontal_outer: RangeMap | UnsetType = UNSET
    range_map_vertical_down: RangeMap | UnsetType = UNSET
    range_map_vertical_up: RangeMap | UnsetType = UNSET

    def range_maps(self) -> dict[str, RangeMap]:
        """The range maps the file gives, by their JSON names."""
        maps = {
            "rangeMapHorizontalInner": self.range_map_horizontal_inner,
            "rangeMapHorizontalOuter": self.range_map_horizontal_outer,
            "rangeMapVerticalDown": self.range_map_vertical_down,
            "rangeMapVerticalUp": self.range_map_vertical_up,
        }
        return {name: entry for name, entry in maps.items() if entry is not UNSET}


class MorphTargetBind(_Object):
    node: Index
    index: Index  # of the morph target in that node's mesh
    weight: Number  # the morph weight at expression weight 1: [0, 1] (expressions.md)


class Expression(_Object):
    morph_target_binds: Annotated[list[MorphTargetBind], Meta(min_length=1)] | UnsetType = UNSET
    is_binary: bool | UnsetType = UNSET
    override_blink: Override | UnsetType = UNSET
    override_look_at: Override | UnsetType = UNSET
    override_mouth: Override | UnsetType = UNSET


class Expressions(_Object):
    preset: dict[str, Any] | UnsetType = UNSET  # name -> Expression
    custom: dict[str, Any] | UnsetType = UNSET


class MeshAnnotation(_Object):
    node: Index
    type: Literal["auto", "both", "thirdPersonOnly", "firstPersonOnly"]


class FirstPerson(_Object):
    mesh_annotations: Annotated[list[MeshAnnotation], Meta(min_length=1)] | UnsetType = UNSET


# VRM 0.x (no field is required by its schema)
class Vrm0Parts(_Object):
    humanoid: Any = UNSET
    blend_shape_master: Any = UNSET
    first_person: Any = UNSET


class Bone0(_Object):
    bone: Literal[HUMAN_BONES_0] | UnsetType = UNSET
    node: Index | UnsetType = UNSET


class Humanoid0(_Object):
    human_bones: list[Bone0] | UnsetType = UNSET


class Bind0(_Object):
    mesh: Index | UnsetType = UNSET  # an index into meshes, not nodes
    index: Index | UnsetType = UNSET
    weight: Annotated[float, Meta(ge=0, le=100)] | UnsetType = UNSET  # percent


class BlendShapeGroup0(_Object):
    name: str | UnsetType = UNSET
    preset_name: Literal[PRESETS_0] | UnsetType = UNSET
    binds: list[Bind0] | UnsetType = UNSET


class BlendShapeMaster0(_Object):
    blend_shape_groups: list[BlendShapeGroup0] | UnsetType = UNSET


class DegreeMap0(_Object):
    curve: list[Number] | UnsetType = UNSET  # Unity keyframes: (time, value, inTangent, outTangent) each
    x_range: Number | UnsetType = UNSET  # degrees of gaze
    y_range: Number | UnsetType = UNSET  # degrees of eye bone, or a weight


class MeshAnnotation0(_Object):
    mesh: Index | UnsetType = UNSET


class FirstPerson0(_Object):
    first_person_bone: int | UnsetType = UNSET
    mesh_annotations: list[MeshAnnotation0] | UnsetType = UNSET
    look_at_type_name: Literal["Bone", "BlendShape"] | UnsetType = UNSET
    look_at_horizontal_inner: DegreeMap0 | UnsetType = UNSET
    look_at_horizontal_outer: DegreeMap0 | UnsetType = UNSET
    look_at_vertical_down: DegreeMap0 | UnsetType = UNSET
    look_at_vertical_up: DegreeMap0 | UnsetType = UNSET

    def degree_maps(self) -> dict[str, DegreeMap0]:
        """The lookAt degree maps the file gives, by their JSON names."""
        maps = {
            "lookAtHorizontalInner": self.look_at_horizontal_inner,
            "lookAtHorizontalOuter": self.look_at_horizontal_outer,
            "lookAtVerticalDown": self.look_at_vertical_down,
            "lookAtVerticalUp": self.look_at_vertical_up,
        }
        return {name: entry for name, entry in maps.items() if entry is not UNSET}


# VRMC_vrm_animation 1.0
class AnimationParts(_Object):
    spec_version: Any = UNSET
    humanoid: Any = UNSET
    expressions: Any = UNSET
    look_at: Any = UNSET


class AnimationHumanoid(_Object):
    human_bones: dict[str, Any]  # name -> NodeRef


class AnimationExpressions(_Object):
    preset: dict[str, Any] | UnsetType = UNSET  # name -> NodeRef
    custom: dict[str, Any] | UnsetType = UNSET


class AnimationLookAt(_Object):
    node: Index
    offset_from_head_bone: Vec3 | UnsetType = UNSET


class Declared(Struct):
    """The root ``extensions`` object's VRM entries, as plain JSON."""

    vrm1: Any = field(default=UNSET, name="VRMC_vrm")
    vrm0: Any = field(default=UNSET, name="VRM")
    animation: Any = field(default=UNSET, name="VRMC_vrm_animation")


class Host(_Object):
    """The glTF parts the VRM extensions' indices point into (gltf_schema's types), and the extensions."""

    buffers: list[Buffer] = []
    nodes: list[Node] = []
    meshes: list[Mesh] = []
    accessors: list[Accessor] = []
    animations: list[Animation] = []
    images: list[Image] = []
    extensions_used: list[str] = []
    extensions: Declared = field(default_factory=Declared)
