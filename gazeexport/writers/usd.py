"""USD writer: Curves + Rig -> .usda / .usdc / .usdz with UsdSkel animation.

Stage: defaultPrim ``/Character`` (SkelRoot), upAxis Y, metersPerUnit 1,
timeCodesPerSecond = framesPerSecond = fps, time code k = frame k (start 0, end N-1).
- ``/Character/Skeleton`` (Skeleton): the rig's joints as paths (``Head``, ``Head/LeftEye`` ...),
  bind transforms (rig space) and rest transforms (parent space); ``skel:animationSource``
  points at ``/Character/Gaze``.
- ``/Character/Gaze`` (SkelAnimation): the animated joints, their rotations as time samples
  (translations and scales at rest), ``blendShapes`` and ``blendShapeWeights`` time samples.
- one Mesh per rig primitive (``/Character/<Mesh>_<Material>``), bound with SkelBindingAPI:
  joint indices and weights (rigid), ``skel:blendShapes`` and ``skel:blendShapeTargets``
  naming its ``BlendShape`` children (``offsets`` per point); a UsdPreviewSurface material
  from ``/Character/Looks``.
The anim-only layer holds just ``/Character/Gaze`` and an ``over`` of the Skeleton that binds
it, for a character with the same paths to sublayer or reference.
Time samples go straight into the layer (``Sdf.Layer.SetTimeSample``, one array per frame and
attribute) inside one ``Sdf.ChangeBlock``, so USD sends no change notices per sample.

A .usda's skeleton, looks and meshes are the same text for every clip on a rig, and writing them is most of
a clip's time (1.6 of a 60 s clip's 2.4 MB). So the second .usda on a rig (a batch worker's) keeps that text
(``_rig_text``: taken from a whole two-frame file, and kept only if splicing it into that file's own
animation gives the file back exactly); it and every later clip on the rig author only their animation and
stage metadata and get the rig's text spliced in where OpenUSD put it. A command writing one clip pays nothing.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdShade, UsdSkel, Vt

from gazeexport.core.curves import Curves
from gazeexport.core.errors import InputError
from gazeexport.core.rig import Rig
from gazeexport.core.rotation import transform_matrix
from gazeexport.formats.usd import set_time_samples, usdz_bytes

ROOT = Sdf.Path("/Character")
SKELETON = ROOT.AppendChild("Skeleton")
ANIMATION = ROOT.AppendChild("Gaze")
LOOKS = ROOT.AppendChild("Looks")


def joint_paths(rig: Rig) -> list[str]:
    """UsdSkel joint tokens: each joint's path from the root joint, e.g. ``Head/LeftEye``."""
    paths: list[str] = []
    for joint in rig.joints:
        paths.append(joint.name if joint.parent is None else f"{paths[joint.parent]}/{joint.name}")
    return paths


def _matrices(matrices: np.ndarray) -> Vt.Matrix4dArray:
    """Column-vector 4x4 transforms -> USD's row-vector Matrix4d array."""
    return Vt.Matrix4dArray.FromNumpy(np.ascontiguousarray(matrices.transpose(0, 2, 1)))


def _stage_metadata(stage: Usd.Stage, curves: Curves) -> None:
    stage.SetDefaultPrim(stage.GetPrimAtPath(ROOT))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(curves.fps)
    stage.SetFramesPerSecond(curves.fps)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(len(curves) - 1)


def _write_animation(stage: Usd.Stage, curves: Curves, rig: Rig) -> None:
    animation = UsdSkel.Animation.Define(stage, ANIMATION)
    animated = [index for index, joint in enumerate(rig.joints) if joint.name in curves.rotations]
    paths = joint_paths(rig)
    animation.CreateJointsAttr([paths[i] for i in animated])
    animation.CreateTranslationsAttr(Vt.Vec3fArray([Gf.Vec3f(*rig.joints[i].translation) for i in animated]))
    animation.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(1, 1, 1)] * len(animated)))
    rotations = animation.CreateRotationsAttr()
    shapes = [name for name in rig.target_names if name in curves.weights]
    animation.CreateBlendShapesAttr(shapes)
    weights = animation.CreateBlendShapeWeightsAttr()
    rotation_keys = np.stack([curves.rotations[rig.joints[i].name] for i in animated], axis=1).astype(np.float32)
    weight_keys = np.stack([curves.weights[name] for name in shapes], axis=1).astype(np.float32)
    layer = stage.GetEditTarget().GetLayer()
    time_codes = np.arange(len(curves), dtype=float)
    set_time_samples(
        layer, [(rotations, rotation_keys, Vt.QuatfArray), (weights, weight_keys, Vt.FloatArray)], time_codes
    )


def _write_skeleton(stage: Usd.Stage, rig: Rig) -> UsdSkel.Skeleton:
    skeleton = UsdSkel.Skeleton.Define(stage, SKELETON)
    skeleton.CreateJointsAttr(joint_paths(rig))
    skeleton.CreateBindTransformsAttr(_matrices(rig.rest_world_matrices()))
    skeleton.CreateRestTransformsAttr(
        _matrices(np.array([transform_matrix(j.translation, j.rotation) for j in rig.joints]))
    )
    UsdSkel.BindingAPI.Apply(skeleton.GetPrim()).CreateAnimationSourceRel().SetTargets([ANIMATION])
    return skeleton


def _write_materials(stage: Usd.Stage, rig: Rig) -> list[UsdShade.Material]:
    UsdGeom.Scope.Define(stage, LOOKS)
    materials = []
    for spec in rig.materials:
        material = UsdShade.Material.Define(stage, LOOKS.AppendChild(spec.name))
        shader = UsdShade.Shader.Define(stage, material.GetPath().AppendChild("PreviewSurface"))
        shader.CreateIdAttr("UsdPreviewSurface")
        shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*spec.base_color[:3]))
        shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(spec.roughness)
        shader.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(0.0)
        material.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
        materials.append(material)
    return materials


def _write_meshes(stage: Usd.Stage, rig: Rig, skeleton: UsdSkel.Skeleton, materials) -> None:
    for mesh in rig.meshes:
        for primitive in mesh.primitives:
            path = ROOT.AppendChild(f"{mesh.name}_{rig.materials[primitive.material].name}")
            geometry = UsdGeom.Mesh.Define(stage, path)
            points = Vt.Vec3fArray.FromNumpy(primitive.positions)
            geometry.CreatePointsAttr(points)
            geometry.CreateExtentAttr(UsdGeom.PointBased.ComputeExtent(points))
            geometry.CreateFaceVertexCountsAttr(Vt.IntArray(len(primitive.indices) // 3, 3))
            geometry.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(primitive.indices.astype(np.int32)))
            geometry.CreateNormalsAttr(Vt.Vec3fArray.FromNumpy(primitive.normals))
            geometry.SetNormalsInterpolation(UsdGeom.Tokens.vertex)
            geometry.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
            UsdShade.MaterialBindingAPI.Apply(geometry.GetPrim()).Bind(materials[primitive.material])
            binding = UsdSkel.BindingAPI.Apply(geometry.GetPrim())
            binding.CreateSkeletonRel().SetTargets([skeleton.GetPath()])
            binding.CreateJointIndicesPrimvar(False, 1).Set(Vt.IntArray.FromNumpy(primitive.joint.astype(np.int32)))
            binding.CreateJointWeightsPrimvar(False, 1).Set(Vt.FloatArray(len(primitive.positions), 1.0))
            binding.CreateGeomBindTransformAttr(Gf.Matrix4d(1.0))
            if primitive.targets:
                targets = []
                for name, offsets in primitive.targets.items():
                    shape = UsdSkel.BlendShape.Define(stage, path.AppendChild(name))
                    shape.CreateOffsetsAttr(Vt.Vec3fArray.FromNumpy(offsets))
                    targets.append(shape.GetPath())
                binding.CreateBlendShapesAttr(list(primitive.targets))
                binding.CreateBlendShapeTargetsRel().SetTargets(targets)


def _fill_stage(stage: Usd.Stage, curves: Curves, rig: Rig, anim_only: bool) -> None:
    if not rig.joints:
        raise InputError(f"rig {rig.name!r} has no skeleton: an animation-only USD layer needs one to bind to")
    if anim_only:
        stage.OverridePrim(ROOT)
        skeleton = stage.OverridePrim(SKELETON)
        UsdSkel.BindingAPI.Apply(skeleton).CreateAnimationSourceRel().SetTargets([ANIMATION])
    else:
        UsdSkel.Root.Define(stage, ROOT)
        skeleton = _write_skeleton(stage, rig)
        _write_meshes(stage, rig, skeleton, _write_materials(stage, rig))
    _write_animation(stage, curves, rig)
    if anim_only:  # defining the animation authored a def on its parent: keep it an over
        stage.GetRootLayer().GetPrimAtPath(ROOT).specifier = Sdf.SpecifierOver
    _stage_metadata(stage, curves)


OPENING = 'def SkelRoot "Character"\n{\n'
"""Where a whole .usda's root prim opens: the rig's prims follow it."""
ANIMATION_OPENING = '    def SkelAnimation "Gaze"'
"""Where the rig's prims end in a whole .usda: the animation is the root's last child."""
_PENDING = object()  # a rig seen once: its text is taken on its next clip
_RIG_TEXTS: dict[int, tuple[Rig, object]] = {}  # id(rig) -> (rig, its prims' .usda text, _PENDING or None)
MAX_RIG_TEXTS = 8


def _animation_text(curves: Curves, rig: Rig) -> str:
    """A .usda of the root, the clip's animation and the stage metadata alone."""
    stage = Usd.Stage.CreateInMemory()
    UsdSkel.Root.Define(stage, ROOT)
    _write_animation(stage, curves, rig)
    _stage_metadata(stage, curves)
    return stage.GetRootLayer().ExportToString()


def _rig_text(curves: Curves, rig: Rig) -> str | None:
    """The rig's prims as OpenUSD writes them in a whole .usda (of the first two frames of ``curves``), or None
    where splicing them into that file's _animation_text does not give the file back exactly."""
    probe = Curves(
        curves.fps,
        curves.times[:2],
        {key: values[:2] for key, values in curves.rotations.items()},
        {key: values[:2] for key, values in curves.weights.items()},
    )
    stage = Usd.Stage.CreateInMemory()
    _fill_stage(stage, probe, rig, anim_only=False)
    whole = stage.GetRootLayer().ExportToString()
    start, end = whole.find(OPENING), whole.find(ANIMATION_OPENING)
    if start < 0 or end < start:
        return None
    text = whole[start + len(OPENING) : end]
    return text if _animation_text(probe, rig).replace(OPENING, OPENING + text, 1) == whole else None


def _usda_text(curves: Curves, rig: Rig) -> str | None:
    """The whole .usda from the rig's kept text (module docstring); None for the rig's first clip, for a rig
    whose text could not be kept, and for an animation-only layer."""
    kept = _RIG_TEXTS.get(id(rig))
    if kept is None or kept[0] is not rig:
        if len(_RIG_TEXTS) >= MAX_RIG_TEXTS:
            _RIG_TEXTS.clear()
        _RIG_TEXTS[id(rig)] = (rig, _PENDING)  # the first clip on this rig: written whole
        return None
    if kept[1] is _PENDING:
        kept = _RIG_TEXTS[id(rig)] = (rig, _rig_text(curves, rig))
    return None if kept[1] is None else _animation_text(curves, rig).replace(OPENING, OPENING + kept[1], 1)


def usd_bytes(path: Path, curves: Curves, rig: Rig, anim_only: bool = False) -> bytes:
    """The file's bytes for path's extension: .usda, .usdc, or .usdz (packaged by UsdUtils)."""
    suffix = path.suffix.lower()
    layer_suffix = ".usdc" if suffix == ".usdz" else suffix
    spliced = _usda_text(curves, rig) if suffix == ".usda" and not anim_only else None
    if spliced is not None:
        return spliced.encode()
    with tempfile.TemporaryDirectory(prefix="gazeexport-usd-") as folder:
        # saved under a short name: OpenUSD saves through a temporary file whose longer name an output name
        # near the 255-byte limit would overflow; a .usdz's entry then takes the output's name (a rename)
        saved = Path(folder) / f"layer{layer_suffix}"
        stage = Usd.Stage.CreateNew(str(saved))
        _fill_stage(stage, curves, rig, anim_only)
        stage.GetRootLayer().Save()
        if suffix != ".usdz":
            return saved.read_bytes()
        return usdz_bytes(saved.rename(saved.with_name(path.with_suffix(layer_suffix).name)), path.name)
