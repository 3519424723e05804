"""A user's UsdSkel character (.usd, .usda, .usdc, .usdz): read it, and write the gaze as a layer over it.

Reading: the file and every file it reaches are checked first (``formats.usd_files``: relative
paths inside the character's folder, regular files within ``MAX_ASSET_FILE_BYTES``, layers nested
within ``MAX_USD_NESTING``; OpenUSD opens them by path), then the stage's Skeleton prims; each joint
is a Scene node with its rest transform (``restTransforms``, else derived from
``bindTransforms``) under a root node holding the Skeleton prim's own world transform; each
mesh bound to the skeleton is a node whose targets are its ``skel:blendShapes``. The stage's up
axis and metersPerUnit travel in the Scene.
Joint paths must be unique and every rest transform finite; an error OpenUSD raises while
reading or writing is an InputError naming the file.

Writing never edits the character's file. The default output is a layer that sublayers the
character (by a path relative to the output) and adds:
- a new SkelAnimation ``Gaze`` beside the Skeleton: the eye joints' rotations as time samples
  (translations and scales at rest, as UsdSkel needs all three), ``blendShapes`` and
  ``blendShapeWeights`` for the driven targets;
- an ``over`` of the Skeleton with SkelBindingAPI and ``skel:animationSource`` -> ``Gaze``.
A Skeleton can have one animation source: when the character already has one (a body idle,
say), ``Gaze`` also carries that animation's joints and blend shapes, sampled at every time
code of either (USD interpolates between them exactly as it did before), so the composed stage
plays both; on the eye joints and the driven shapes the gaze wins.
Time samples sit at the character's own timeCodesPerSecond (time code = seconds x that rate),
so the sublayer is not rescaled. ``flatten`` (and any .usdz output) writes the composed
stage as one self-contained layer instead; what that layer reaches (the textures a .usdz packs)
is checked against the character's folder again before it is written.
"""

from __future__ import annotations

import os
import tempfile
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdSkel, Vt

from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.core.rotation import decompose
from gazeexport.formats.suffixes import USD
from gazeexport.formats.usd import set_time_samples, tf_reason, usdz_bytes
from gazeexport.formats.usd_files import check_composed, check_dependencies, open_layers

from .mapping import Character
from .mapping.scene import Scene, SceneNode

ANIMATION_NAME = "Gaze"
FLOAT_MAX = float(np.finfo(np.float32).max)  # a SkelAnimation's translations are float3
HALF_RANGE = (float(np.finfo(np.float16).tiny), float(np.finfo(np.float16).max))  # its scales half3 (normal values)


@dataclass(frozen=True)
class UsdCharacter:
    """The opened stage and the Skeleton the Scene was made from."""

    path: Path
    stage: Usd.Stage
    skeleton: Sdf.Path
    joints: tuple[str, ...]
    existing_animation: Sdf.Path | None


def open_stage(path: Path) -> Usd.Stage:
    """The composed stage of a USD file; InputError when it or a file it reaches breaks the rule of
    ``formats.usd_files`` (checked before OpenUSD opens any), its prims nest too deep once composed,
    or OpenUSD cannot open it."""
    layers = open_layers(path, "USD character")  # held while the stage composes: no layer is read twice
    try:
        stage = Usd.Stage.Open(str(path))
    except Tf.ErrorException as error:
        raise InputError(f"{shown(path)}: OpenUSD cannot open it ({tf_reason(error)})") from None
    finally:
        del layers
    if stage is None:
        raise InputError(f"{shown(path)}: OpenUSD cannot open it")
    check_composed(stage, shown(path))
    return stage


def read_usd_characters(path: Path) -> list[tuple[UsdCharacter, Scene]]:
    """Every Skeleton of the stage, each with its Scene."""
    stage = open_stage(path)
    try:
        skeletons = [UsdSkel.Skeleton(prim) for prim in stage.Traverse() if prim.IsA(UsdSkel.Skeleton)]
        if not skeletons:
            raise InputError(
                f"{shown(path)}: no UsdSkel Skeleton in the stage; a USD character needs one for its eyes to turn"
            )
        up = (0.0, 0.0, 1.0) if UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z else (0.0, 1.0, 0.0)
        units, rate = UsdGeom.GetStageMetersPerUnit(stage), stage.GetTimeCodesPerSecond()
        for name, value in (("metersPerUnit", units), ("timeCodesPerSecond", rate)):
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"{shown(path)}: the stage's {name} is {value:g}; it must be a positive number")
        return [_character(path, stage, skeleton, up, units) for skeleton in skeletons]
    except Tf.ErrorException as error:
        raise InputError(f"{shown(path)}: OpenUSD cannot read it ({tf_reason(error)})") from None


def _character(
    path: Path, stage: Usd.Stage, skeleton: UsdSkel.Skeleton, up, units: float
) -> tuple[UsdCharacter, Scene]:
    joints = [str(j) for j in skeleton.GetJointsAttr().Get() or []]
    twice = sorted(joint for joint, times in Counter(joints).items() if times > 1)  # one pass: skeletons are large
    if twice:
        raise InputError(
            f"{shown(path)}: skeleton {skeleton.GetPath()} names joint {twice[0]!r} more than once; each joint path "
            "must be unique"
        )
    for joint in joints:  # before UsdSkel parses them, which warns on stderr of each malformed one
        valid = Sdf.Path.IsValidPathString(joint)  # truthy, or falsy with the reason at [1]
        if not valid:
            raise InputError(
                f"{shown(path)}: skeleton {skeleton.GetPath()} has a joint {joint!r} that is no joint path ({valid[1]})"
            )
    topology = UsdSkel.Topology(joints)
    valid, why = topology.Validate()
    if not valid:
        raise InputError(f"{shown(path)}: skeleton {skeleton.GetPath()} has a bad joint hierarchy ({why})")
    local = _rest_transforms(path, skeleton, topology, len(joints))
    root_world = np.array(UsdGeom.Xformable(skeleton.GetPrim()).ComputeLocalToWorldTransform(Usd.TimeCode.Default())).T
    nodes = [_node(path, skeleton.GetPrim().GetName(), None, root_world, key=str(skeleton.GetPath()))]
    for index, token in enumerate(joints):
        parent = topology.GetParent(index)
        nodes.append(
            _node(path, token.rsplit("/", 1)[-1], 0 if parent < 0 else parent + 1, local[index], key=token, joint=True)
        )
    for prim in stage.Traverse():
        binding = UsdSkel.BindingAPI(prim)
        if (
            prim.IsA(UsdGeom.Mesh)
            and prim.HasAPI(UsdSkel.BindingAPI)
            and binding.GetInheritedSkeleton().GetPath() == skeleton.GetPath()
        ):
            shapes = tuple(str(s) for s in (binding.GetBlendShapesAttr().Get() or []))
            nodes.append(
                SceneNode(
                    prim.GetName(),
                    None,
                    targets=shapes,
                    weights=(0.0,) * len(shapes),
                    skinned=True,
                    key=str(prim.GetPath()),
                )
            )
    source = UsdSkel.BindingAPI(skeleton.GetPrim()).GetInheritedAnimationSource()
    existing = source.GetPath() if source else None
    character = UsdCharacter(path, stage, skeleton.GetPath(), tuple(joints), existing)
    return character, Scene(tuple(nodes), {}, up, units)


def _rest_transforms(path: Path, skeleton: UsdSkel.Skeleton, topology: UsdSkel.Topology, count: int) -> np.ndarray:
    """(J, 4, 4) joint-local rest transforms, column vectors."""
    rest = skeleton.GetRestTransformsAttr().Get()
    if rest is not None and len(rest) == count:
        return np.array(rest).transpose(0, 2, 1)
    bind = skeleton.GetBindTransformsAttr().Get()
    if bind is None or len(bind) != count:
        raise InputError(
            f"{shown(path)}: skeleton {skeleton.GetPath()} has neither rest nor bind transforms for its {count} joints"
        )
    world = np.array(bind).transpose(0, 2, 1)
    try:
        return np.array(
            [
                world[i] if topology.GetParent(i) < 0 else np.linalg.inv(world[topology.GetParent(i)]) @ world[i]
                for i in range(count)
            ]
        )
    except np.linalg.LinAlgError:
        raise InputError(
            f"{shown(path)}: skeleton {skeleton.GetPath()} has a bind transform that cannot be inverted (zero scale)"
        ) from None


def _node(path: Path, name: str, parent: int | None, matrix: np.ndarray, key: str, joint: bool = False) -> SceneNode:
    where = f"{shown(path)}: {'joint' if joint else 'skeleton prim'} {key!r} has a rest transform"
    if not np.isfinite(matrix).all():
        raise InputError(f"{where} that is not finite (NaN or infinity)")
    beyond = (
        f"{where} beyond what a SkelAnimation stores (values within {FLOAT_MAX:.3g} as 32-bit floats, scales "
        f"{HALF_RANGE[0]:.3g} to {HALF_RANGE[1]:g} as 16-bit)"
    )
    if np.abs(matrix).max() > FLOAT_MAX:
        raise InputError(beyond)
    try:
        translation, rotation, scale = decompose(matrix)
    except ValueError as error:
        raise InputError(f"{where} with {error}; it cannot be animated") from None
    if not HALF_RANGE[0] <= min(scale) <= max(scale) <= HALF_RANGE[1]:
        raise InputError(beyond)
    return SceneNode(name, parent, translation, rotation, scale, joint=joint, key=key)


def layer_files(
    character: UsdCharacter, scene: Scene, mapped: Character, curves, output: Path, flatten: bool = False
) -> dict[Path, bytes]:
    """The output file: an animation layer over the character, or (``flatten``, .usdz) the composed stage."""
    suffix = output.suffix.lower()
    if suffix not in USD:
        raise InputError(
            f"a USD character is written as {', '.join(sorted(USD))}, not {output.suffix or '(no extension)'}"
        )
    try:
        return _layer_files(character, scene, mapped, curves, output, flatten, suffix)
    except Tf.ErrorException as error:
        raise InputError(
            f"{shown(character.path)}: OpenUSD cannot write the gaze over it ({tf_reason(error)})"
        ) from None


def _layer_files(
    character: UsdCharacter, scene: Scene, mapped: Character, curves, output: Path, flatten: bool, suffix: str
):
    with tempfile.TemporaryDirectory(prefix="gazeexport-usd-") as folder:
        layer_path = Path(folder) / f"layer{'.usda' if suffix == '.usdz' else suffix if suffix != '.usd' else '.usdc'}"
        layer = Sdf.Layer.CreateNew(str(layer_path))
        reference = character.path.resolve()
        layer.subLayerPaths.append(str(reference))  # absolute while authoring: the layer sits in a temporary folder
        stage = Usd.Stage.Open(layer)
        _author(stage, character, scene, mapped, curves)
        if flatten or suffix == ".usdz":
            flat = Path(folder) / f"flat{'.usdc' if suffix in ('.usdz', '.usd') else suffix}"
            stage.Flatten().Export(str(flat))
            check_dependencies(flat, character.path, shown(character.path))  # what packaging would copy
            layer_path = flat
        else:
            del stage  # else it recomposes, and warns, when the sublayer path turns relative to the output's folder
            layer.subLayerPaths[0] = Path(os.path.relpath(reference, output.resolve().parent)).as_posix()
            layer.Save()
        return {output: usdz_bytes(layer_path, output.name) if suffix == ".usdz" else layer_path.read_bytes()}


def _author(stage: Usd.Stage, character: UsdCharacter, scene: Scene, mapped: Character, curves) -> None:
    source = character.stage
    rate = source.GetTimeCodesPerSecond()
    for key in ("upAxis", "metersPerUnit"):
        if source.HasAuthoredMetadata(key):
            stage.SetMetadata(key, source.GetMetadata(key))
    if source.GetRootLayer().defaultPrim:
        stage.GetRootLayer().defaultPrim = source.GetRootLayer().defaultPrim
    stage.SetTimeCodesPerSecond(rate)
    stage.SetFramesPerSecond(source.GetFramesPerSecond() if source.HasAuthoredMetadata("framesPerSecond") else rate)
    codes = curves.times * rate
    stage.SetStartTimeCode(float(codes[0]))
    stage.SetEndTimeCode(float(codes[-1]))

    path = character.skeleton.GetParentPath().AppendChild(ANIMATION_NAME)
    number = 2
    while source.GetPrimAtPath(path):
        path, number = character.skeleton.GetParentPath().AppendChild(f"{ANIMATION_NAME}{number}"), number + 1
    animation = UsdSkel.Animation.Define(stage, path)
    eye_nodes = list(curves.rotations)
    animation.CreateJointsAttr([scene.nodes[n].key for n in eye_nodes])
    animation.CreateTranslationsAttr(Vt.Vec3fArray([Gf.Vec3f(*scene.nodes[n].translation) for n in eye_nodes]))
    animation.CreateScalesAttr(Vt.Vec3hArray([Gf.Vec3h(*scene.nodes[n].scale) for n in eye_nodes]))
    names, columns = _shape_weights(scene, mapped, curves)
    animation.CreateBlendShapesAttr(names)
    samples = []
    if eye_nodes:
        rotations = np.stack([curves.rotations[n] for n in eye_nodes], axis=1).astype(np.float32)
        samples.append((animation.CreateRotationsAttr(), rotations, Vt.QuatfArray))
    if names:
        samples.append(
            (animation.CreateBlendShapeWeightsAttr(), np.stack(columns, axis=1).astype(np.float32), Vt.FloatArray)
        )
    set_time_samples(stage.GetRootLayer(), samples, codes)
    if character.existing_animation is not None:
        _merge_existing(stage, animation, UsdSkel.Animation(stage.GetPrimAtPath(character.existing_animation)), scene)
    skeleton = stage.OverridePrim(character.skeleton)
    UsdSkel.BindingAPI.Apply(skeleton).CreateAnimationSourceRel().SetTargets([path])


_CHANNELS = (
    ("translations", Vt.Vec3fArray),
    ("rotations", Vt.QuatfArray),
    ("scales", Vt.Vec3hArray),
    ("blendShapeWeights", Vt.FloatArray),
)


def _merge_existing(stage: Usd.Stage, gaze: UsdSkel.Animation, existing: UsdSkel.Animation, scene: Scene) -> None:
    """Re-author ``gaze`` with the existing animation's joints and blend shapes added. Each
    channel is sampled at the union of both animations' time codes for it (a default value when
    neither has samples); the gaze's joints and shapes win where both have them. A channel the
    existing animation lacks, or has with the wrong length (UsdSkel ignores it then), is the
    joint's rest value or a weight of 0: what the character showed without it."""
    ours = {
        "joints": [str(j) for j in gaze.GetJointsAttr().Get()],
        "shapes": [str(s) for s in gaze.GetBlendShapesAttr().Get()],
    }
    theirs = {
        "joints": [str(j) for j in existing.GetJointsAttr().Get() or []],
        "shapes": [str(s) for s in existing.GetBlendShapesAttr().Get() or []],
    }
    merged = {kind: theirs[kind] + [item for item in ours[kind] if item not in theirs[kind]] for kind in ours}
    rest = {node.key: node for node in scene.nodes if node.joint}
    at_rest = [rest.get(joint, SceneNode(joint, None)) for joint in merged["joints"]]
    defaults = {
        "translations": np.array([n.translation for n in at_rest], np.float32).reshape(-1, 3),
        "rotations": np.array([n.rotation for n in at_rest], np.float32).reshape(-1, 4),
        "scales": np.array([n.scale for n in at_rest], np.float32).reshape(-1, 3),
        "blendShapeWeights": np.zeros(len(merged["shapes"]), np.float32),
    }
    for name, array in _CHANNELS:
        kind = "shapes" if name == "blendShapeWeights" else "joints"
        theirs_at = (existing.GetPrim().GetAttribute(name), [merged[kind].index(item) for item in theirs[kind]])
        ours_at = (gaze.GetPrim().GetAttribute(name), [merged[kind].index(item) for item in ours[kind]])
        times = sorted({*theirs_at[0].GetTimeSamples(), *ours_at[0].GetTimeSamples()})
        keys = [_merged_key(defaults[name], theirs_at, ours_at, time) for time in times or [Usd.TimeCode.Default()]]
        ours_at[0].Clear()
        if times:
            set_time_samples(stage.GetRootLayer(), [(ours_at[0], keys, array)], np.array(times))
        else:
            ours_at[0].Set(array.FromNumpy(keys[0]))
    gaze.GetJointsAttr().Set(merged["joints"])
    gaze.GetBlendShapesAttr().Set(merged["shapes"])


def _merged_key(
    default: np.ndarray, theirs: tuple[Usd.Attribute, list[int]], ours: tuple[Usd.Attribute, list[int]], time
) -> np.ndarray:
    """One key of a merged channel at ``time``: the defaults, overwritten by the existing
    animation's values at its slots (when it has one per slot), then by ours at ours."""
    key = default.copy()
    (their_attr, their_slots), (our_attr, our_slots) = theirs, ours
    seen = their_attr.Get(time)
    if seen is not None and len(seen) == len(their_slots):
        key[their_slots] = np.array(seen)
    if our_slots:
        key[our_slots] = np.array(our_attr.Get(time))
    return key


def _shape_weights(scene: Scene, mapped: Character, curves) -> tuple[list[str], list[np.ndarray]]:
    """Names and (N,) weights of the driven blend shapes (USD applies a weight to every bound
    mesh's shape of that name, so shapes of one name on several meshes take the largest)."""
    by_name: dict[str, np.ndarray] = {}
    for drive in mapped.morphs:
        name = scene.nodes[drive.node].targets[drive.target]
        column = curves.weights[drive.node][:, drive.target]
        by_name[name] = np.maximum(by_name[name], column) if name in by_name else column
    return list(by_name), list(by_name.values())
