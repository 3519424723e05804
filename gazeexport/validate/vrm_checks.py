"""Our checks of the VRM extensions (beside the glTF checks), for a .vrm, a .vrma, or a glTF declaring one.

``VRMC_vrm`` 1.0 (specVersion, meta, humanoid, lookAt, expressions, firstPerson), the VRM 0.x
``VRM`` extension (humanoid, blendShapeMaster, firstPerson) and ``VRMC_vrm_animation`` 1.0
(specVersion, humanoid, expressions, lookAt, and the animation channels on their nodes), each
read through vrm_schema's types, part by part, so a broken part is one finding and the others are
still checked. Every finding names its JSON path (``$.extensions.VRMC_vrm.humanoid...``).

An **error** is what a schema forbids (a required field missing, a wrong type or enum value, an
index naming no node or no morph target), what a specification says must not be (two human bones
on one node, a custom expression named like a preset, scale keys on a .vrma's human bone), or a
lookAt range map that retargeting refuses (mapping.vrm.range_map_problem: an input above 0 and at most
180 degrees, an output from 0 to 90). A **warning** is what loads but is odd: names runtimes ignore,
weights outside [0, 1], a spec version these checks do not know, VRM 0.x bones its README's table
marks required though its schema does not.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from msgspec import UNSET

from gazeexport.formats import vrm_schema as vs
from gazeexport.formats.accessors import AccessorReader
from gazeexport.formats.gltf_files import buffer_data, read_gltf
from gazeexport.formats.gltf_schema import Mesh, typed
from gazeexport.formats.suffixes import VRMA, suffix
from gazeexport.retarget.mapping.vrm import range_map_problem

from .gltf_checks import guarded
from .report import FileReport

SOURCE = "gazeexport VRM checks"
NAMES = {"vrm1": "VRMC_vrm", "vrm0": "VRM", "animation": "VRMC_vrm_animation"}
"""Each extension's attribute in vrm_schema.Declared and its name in the file."""
PATH_TYPES = {"rotation": "VEC4", "translation": "VEC3", "scale": "VEC3"}
"""The accessor type of each node channel's keyframe values (glTF 2.0)."""


@dataclass
class _Context:
    """One file's typed glTF parts and its report, with the index checks every extension needs."""

    path: Path
    host: vs.Host
    document: dict
    bin_chunk: bytes | None
    report: FileReport
    _reader: AccessorReader | None = field(default=None, init=False)

    def add(self, severity: str, message: str) -> None:
        self.report.add(severity, SOURCE, message)

    def part(self, value, kind, where: str):
        """``value`` read as ``kind``; None (and an error naming the path) when it is not one, None if absent."""
        if value is UNSET:
            return None
        try:
            return typed(value, kind, where)
        except ValueError as error:
            self.add("error", str(error))
            return None

    def entries(self, named, kind, where: str) -> dict:
        """Each entry of a JSON map by name (absent: none) read as ``kind``; one that is not: an error, left out."""
        read = {}
        for name, value in (named or {}).items():
            entry = self.part(value, kind, f"{where}.{name}")
            if entry is not None:
                read[name] = entry
        return read

    def node(self, where: str, index: int) -> bool:
        """Whether node ``index`` exists; an error at ``where`` when it does not."""
        if index < len(self.host.nodes):
            return True
        self.add("error", f"{where}: names node {index}, which does not exist (the file has {len(self.host.nodes)})")
        return False

    def mesh_targets(self, where: str, mesh: int, index: int) -> None:
        """An error at ``where`` unless mesh ``mesh`` exists and has morph target ``index``."""
        if mesh >= len(self.host.meshes):
            self.add(
                "error", f"{where}: names mesh {mesh}, which does not exist (the file has {len(self.host.meshes)})"
            )
        elif index >= (count := _target_count(self.host.meshes[mesh])):
            self.add("error", f"{where}: morph target {index}, but mesh {mesh} has {count}")

    def floats(self, accessor: int) -> np.ndarray:
        """An accessor's values as floats (normalized integers as the floats they stand for)."""
        if self._reader is None:
            buffers = [buffer_data(self.path, self.document, i, self.bin_chunk) for i in range(len(self.host.buffers))]
            self._reader = AccessorReader(self.document, buffers)
        return self._reader.floats(accessor)


def check(path: Path, report: FileReport) -> None:
    """Add the VRM findings for a glTF file to the report: for a .vrm or .vrma, and for any glTF that declares
    (extensionsUsed) or holds a VRM extension; nothing for other glTF files."""
    kind = suffix(path)
    try:
        document, bin_chunk = read_gltf(path)
        host = typed(document, vs.Host)
    except ValueError as error:  # InputError is one; the glTF checks report why the file does not read
        if kind in (".vrm", VRMA):
            report.add("info", SOURCE, f"not run: {' '.join(str(error).split())}")
        return
    context = _Context(path, host, document, bin_chunk, report)
    present = {key for key, name in NAMES.items() if getattr(host.extensions, key) is not UNSET}
    for key, name in NAMES.items():
        if name in host.extensions_used and key not in present:
            context.add("error", f"$.extensionsUsed names {name}, but $.extensions has no {name}")
    if kind == ".vrm" and not present & {"vrm1", "vrm0"}:
        context.add("error", "$.extensions: a .vrm holds VRMC_vrm (VRM 1.0) or VRM (VRM 0.x); this file has neither")
    if kind == VRMA and "animation" not in present:
        context.add("error", "$.extensions: a .vrma holds VRMC_vrm_animation; this file does not")
    checks = {"vrm1": _check_vrm1, "vrm0": _check_vrm0, "animation": _check_animation}
    for key in (k for k in NAMES if k in present):
        where = f"$.extensions.{NAMES[key]}"
        with guarded(context.add, where):
            summary = checks[key](context, getattr(host.extensions, key), where)
            report.checkers.append(f"{SOURCE}: {NAMES[key]} {summary}")


def _check_vrm1(context: _Context, value, where: str) -> str:
    parts = context.part(value, vs.Vrm1Parts, where)
    if parts is None:
        return "not read"
    for name, part in (("specVersion", parts.spec_version), ("meta", parts.meta), ("humanoid", parts.humanoid)):
        if part is UNSET:
            context.add("error", f"{where}.{name}: missing; the VRMC_vrm schema requires it")
    spec = context.part(parts.spec_version, str, f"{where}.specVersion")
    if spec is not None and spec != "1.0":
        context.add("warning", f"{where}.specVersion: {spec!r}; these checks follow VRMC_vrm 1.0")
    meta = context.part(parts.meta, vs.VrmMeta, f"{where}.meta")
    if meta is not None and meta.thumbnail_image is not UNSET and meta.thumbnail_image >= len(context.host.images):
        context.add(
            "error",
            f"{where}.meta.thumbnailImage: names image {meta.thumbnail_image}, which does not exist (the file has "
            f"{len(context.host.images)})",
        )
    humanoid = context.part(parts.humanoid, vs.Humanoid, f"{where}.humanoid")
    bones = {}
    if humanoid is not None:
        bones = _check_bones(context, humanoid.human_bones, f"{where}.humanoid.humanBones", vs.HUMAN_BONES, "VRMC_vrm")
    look = context.part(parts.look_at, vs.LookAt, f"{where}.lookAt")
    for name, entry in look.range_maps().items() if look is not None else ():
        _check_range_map(
            context,
            f"{where}.lookAt.{name}",
            ("inputMaxValue", entry.input_max_value),
            ("outputScale", entry.output_scale),
        )
    expressions = context.part(parts.expressions, vs.Expressions, f"{where}.expressions")
    count = _check_expressions1(context, expressions, f"{where}.expressions") if expressions is not None else 0
    first = context.part(parts.first_person, vs.FirstPerson, f"{where}.firstPerson")
    annotations = first.mesh_annotations or () if first is not None else ()
    for k, annotation in enumerate(annotations):
        at = f"{where}.firstPerson.meshAnnotations[{k}].node"
        if context.node(at, annotation.node) and context.host.nodes[annotation.node].mesh is UNSET:
            context.add("warning", f"{at}: node {annotation.node} has no mesh to annotate")
    look_type = "" if look is None or look.type is UNSET else f", lookAt {look.type}"
    return f"{spec or '(no specVersion)'}: {len(bones)} human bones, {count} expressions{look_type}"


def _check_bones(context: _Context, named: dict, where: str, known: tuple[str, ...], schema: str) -> dict[str, int]:
    """The human bones of a humanBones map (name -> node) whose node exists; the required ones there (errors),
    names ``known`` (warnings), nodes existing and unique (errors)."""
    missing = [name for name in vs.REQUIRED_BONES if name not in named]
    if missing:
        context.add("error", f"{where}: missing {', '.join(missing)}; the {schema} schema requires {_them(missing)}")
    bones: dict[str, int] = {}
    for name, bone in context.entries(named, vs.NodeRef, where).items():
        if name not in known:
            context.add("warning", f"{where}.{name}: not a {schema} human bone; runtimes ignore it")
        if not context.node(f"{where}.{name}.node", bone.node):
            continue
        if bone.node in bones.values():
            other = next(b for b, node in bones.items() if node == bone.node)
            context.add("error", f"{where}.{name}.node: node {bone.node} is also {other}; human bones are unique")
        bones[name] = bone.node
    return bones


def _check_expressions1(context: _Context, expressions: vs.Expressions, where: str) -> int:
    """Check the expressions' names and morph target binds; how many expressions there are."""
    count = 0
    for group, named in (("preset", expressions.preset), ("custom", expressions.custom)):
        for name, expression in context.entries(named, vs.Expression, f"{where}.{group}").items():
            count += 1
            at = f"{where}.{group}.{name}"
            if group == "preset" and name not in vs.PRESETS:
                context.add("warning", f"{at}: not a VRMC_vrm preset expression; runtimes ignore it")
            if group == "custom" and name in vs.PRESETS:
                context.add("error", f"{at}: a custom expression may not have a preset expression's name")
            for k, bind in enumerate(expression.morph_target_binds or ()):
                _check_bind1(context, bind, f"{at}.morphTargetBinds[{k}]")
    return count


def _check_bind1(context: _Context, bind: vs.MorphTargetBind, where: str) -> None:
    if context.node(f"{where}.node", bind.node):
        mesh = context.host.nodes[bind.node].mesh
        if mesh is UNSET:
            context.add("error", f"{where}.node: node {bind.node} has no mesh to morph")
        else:
            context.mesh_targets(f"{where}.index", mesh, bind.index)
    if not 0 <= bind.weight <= 1:
        context.add("warning", f"{where}.weight: {bind.weight:g}; a morph target bind's weight is from 0 to 1")


def _check_vrm0(context: _Context, value, where: str) -> str:
    parts = context.part(value, vs.Vrm0Parts, where)
    if parts is None:
        return "not read"
    humanoid = context.part(parts.humanoid, vs.Humanoid0, f"{where}.humanoid")
    bones: dict[str, int] = {}
    entries = humanoid.human_bones or () if humanoid is not None else ()
    for k, bone in enumerate(entries):
        at = f"{where}.humanoid.humanBones[{k}]"
        if bone.bone is UNSET or bone.node is UNSET:
            context.add("warning", f"{at}: names no {'bone' if bone.bone is UNSET else 'node'}; runtimes skip it")
        elif bone.bone in bones:
            context.add("error", f"{at}.bone: {bone.bone} is named twice (also node {bones[bone.bone]})")
        elif context.node(f"{at}.node", bone.node):
            if bone.node in bones.values():
                other = next(name for name, node in bones.items() if node == bone.node)
                context.add("error", f"{at}.node: node {bone.node} is also {other}; human bones are unique")
            bones[bone.bone] = bone.node
    if humanoid is not None:
        missing = [name for name in vs.REQUIRED_BONES_0 if name not in bones]
        if missing:
            context.add(
                "warning",
                f"{where}.humanoid.humanBones: no {', '.join(missing)}; VRM 0.x's table of bones marks "
                f"{_them(missing)} required (its schema does not)",
            )
    master = context.part(parts.blend_shape_master, vs.BlendShapeMaster0, f"{where}.blendShapeMaster")
    groups = master.blend_shape_groups or () if master is not None else ()
    for g, group in enumerate(groups):
        for k, bind in enumerate(group.binds or ()):
            at = f"{where}.blendShapeMaster.blendShapeGroups[{g}].binds[{k}]"
            if bind.mesh is UNSET or bind.index is UNSET:
                context.add("warning", f"{at}: names no {'mesh' if bind.mesh is UNSET else 'index'}; runtimes skip it")
            else:
                context.mesh_targets(at, bind.mesh, bind.index)
    first = context.part(parts.first_person, vs.FirstPerson0, f"{where}.firstPerson")
    if first is not None:
        _check_first_person0(context, first, f"{where}.firstPerson")
    look = "" if first is None or first.look_at_type_name is UNSET else f", lookAt {first.look_at_type_name}"
    return f"(VRM 0.x): {len(bones)} human bones, {len(groups)} blend shape groups{look}"


def _check_first_person0(context: _Context, first: vs.FirstPerson0, where: str) -> None:
    if first.first_person_bone is not UNSET and not 0 <= first.first_person_bone < len(context.host.nodes):
        context.add(
            "error",
            f"{where}.firstPersonBone: names node {first.first_person_bone}, which does not exist (the file has "
            f"{len(context.host.nodes)})",
        )
    for k, annotation in enumerate(first.mesh_annotations or ()):
        if annotation.mesh is not UNSET and annotation.mesh >= len(context.host.meshes):
            context.add(
                "error",
                f"{where}.meshAnnotations[{k}].mesh: names mesh {annotation.mesh}, which does not exist (the file has "
                f"{len(context.host.meshes)})",
            )
    for name, degree_map in first.degree_maps().items():
        _check_range_map(context, f"{where}.{name}", ("xRange", degree_map.x_range), ("yRange", degree_map.y_range))
        curve = degree_map.curve or []
        times = curve[::4]
        if len(curve) % 4:
            context.add("warning", f"{where}.{name}.curve: {len(curve)} numbers, not whole keys (time, value, in, out)")
        elif any(b <= a for a, b in zip(times, times[1:])):
            context.add("warning", f"{where}.{name}.curve: key times do not increase")


def _check_animation(context: _Context, value, where: str) -> str:
    parts = context.part(value, vs.AnimationParts, where)
    if parts is None:
        return "not read"
    if parts.spec_version is UNSET:
        context.add("error", f"{where}.specVersion: missing; the VRMC_vrm_animation schema requires it")
    spec = context.part(parts.spec_version, str, f"{where}.specVersion")
    if spec is not None and spec != "1.0":
        context.add("error", f"{where}.specVersion: {spec!r}; VRMC_vrm_animation 1.0 says it must be '1.0'")
    roles: dict[int, tuple[str, str]] = {}  # node -> (role, name): what the extension makes of its channels
    humanoid = context.part(parts.humanoid, vs.AnimationHumanoid, f"{where}.humanoid")
    if humanoid is not None:
        at = f"{where}.humanoid.humanBones"
        for eye in ("leftEye", "rightEye"):
            if eye in humanoid.human_bones:
                context.add("error", f"{at}.{eye}: a .vrma turns the eyes by its lookAt; it may not name eye bones")
        named = {name: bone for name, bone in humanoid.human_bones.items() if name not in ("leftEye", "rightEye")}
        bones = _check_bones(context, named, at, vs.ANIMATION_BONES, "VRMC_vrm_animation")
        roles.update({node: ("bone", name) for name, node in bones.items()})
    expressions = context.part(parts.expressions, vs.AnimationExpressions, f"{where}.expressions")
    for group, named in (("preset", expressions.preset), ("custom", expressions.custom)) if expressions else ():
        for name, ref in context.entries(named, vs.NodeRef, f"{where}.expressions.{group}").items():
            at = f"{where}.expressions.{group}.{name}"
            if group == "preset" and name in vs.LOOK_PRESETS:
                context.add("error", f"{at}: a .vrma carries the gaze in its lookAt; it may not animate {name}")
            elif group == "preset" and name not in vs.ANIMATION_PRESETS:
                context.add("warning", f"{at}: not a VRMC_vrm_animation preset expression; runtimes ignore it")
            if group == "custom" and name in vs.PRESETS:
                context.add("error", f"{at}: a custom expression may not have a preset expression's name")
            if context.node(f"{at}.node", ref.node):
                roles[ref.node] = ("expression", name)
    look = context.part(parts.look_at, vs.AnimationLookAt, f"{where}.lookAt")
    if look is not None and context.node(f"{where}.lookAt.node", look.node):
        roles[look.node] = ("lookAt", "lookAt")
    channels = _check_channels(context, roles)
    kinds = [role for role, _ in roles.values()]
    return (
        f"{spec or '(no specVersion)'}: {kinds.count('bone')} human bones, {kinds.count('expression')} expressions, "
        f"{'a' if 'lookAt' in kinds else 'no'} lookAt; {channels} channels on their nodes"
    )


def _check_channels(context: _Context, roles: dict[int, tuple[str, str]]) -> int:
    """Check every channel on the extension's nodes: a sampler whose keys fit the path, and the paths the
    specification allows for the node's role; the number of channels checked."""
    checked = 0
    accessors = context.host.accessors
    for a, animation in enumerate(context.host.animations):
        for c, channel in enumerate(animation.channels):
            node = channel.target.node
            if node is UNSET or node not in roles:
                continue
            checked += 1
            role, name = roles[node]
            at, path = f"$.animations[{a}].channels[{c}]", channel.target.path
            label = f"{at} ({role} {name}, {path})"
            if role == "bone" and (path == "scale" or (path == "translation" and name != "hips")):
                context.add("error", f"{label}: VRMC_vrm_animation forbids {path} keys on human bone {name}")
            if role == "expression" and path != "translation":
                context.add(
                    "warning", f"{label}: an expression's weight is its node's translation.x; runtimes ignore this"
                )
            if role == "lookAt" and path != "rotation":
                context.add("warning", f"{label}: the gaze is the lookAt node's rotation; runtimes ignore this")
            if channel.sampler >= len(animation.samplers):
                context.add("error", f"{label}: names sampler {channel.sampler}, which does not exist")
                continue
            sampler = animation.samplers[channel.sampler]
            if sampler.input >= len(accessors) or sampler.output >= len(accessors):
                context.add("error", f"{label}: its sampler names an accessor that does not exist")
                continue
            keys, values = accessors[sampler.input], accessors[sampler.output]
            per_key = 3 if sampler.interpolation == "CUBICSPLINE" else 1
            if keys.type != "SCALAR" or values.type != PATH_TYPES.get(path, values.type):
                context.add(
                    "error",
                    f"{label}: keys are {keys.type}, values {values.type}; {path} needs SCALAR and "
                    f"{PATH_TYPES.get(path)}",
                )
            elif values.count != keys.count * per_key:
                context.add("error", f"{label}: {values.count} values for {keys.count} key times")
            elif role == "expression" and path == "translation":
                with guarded(context.add, label):
                    weights = context.floats(sampler.output)[:, 0]
                    if np.any((weights < -1e-6) | (weights > 1 + 1e-6)):
                        context.add("warning", f"{label}: expression weights outside [0, 1] (runtimes clamp them)")
    return checked


def _them(names: list[str]) -> str:
    return "it" if len(names) == 1 else "them"


def _target_count(mesh: Mesh) -> int:
    return len(mesh.primitives[0].targets or ()) if mesh.primitives else 0


def _check_range_map(context: _Context, where: str, source: tuple[str, object], target: tuple[str, object]) -> None:
    """An error for each of a lookAt range map's input (``source``: field name, value) and output (``target``)
    that mapping.vrm.range_map_problem refuses; an absent one (UNSET) takes its default and passes."""
    for (field_name, number), is_input in ((source, True), (target, False)):
        problem = None if number is UNSET else range_map_problem(number, is_input)
        if problem:
            context.add("error", f"{where}.{field_name} {problem}")
