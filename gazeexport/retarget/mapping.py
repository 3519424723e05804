"""Mapping: a Scene plus a rig profile (rigs/profiles) -> the Character to animate.

The character's frame comes from the file, never from a convention: left is the direction
from the right eye to the left eye, up is the file's +Y made perpendicular to it, forward is
left x up (so a VRM 0.x model facing -Z gets forward -Z; a Z-up USD stage gets up +Z). Each eye at rest is taken to look
along forward, whatever its joint's local axes are. A rig that gazes by morph targets only
(ARKit heads with no eye bones) has no eye positions: it gets +X as left and the file's up
(glTF: +Z forward) and eyes 63 mm apart for the convergence.

Gaze ranges: every direction (outward, inward, up, down) maps an eye angle a (degrees from
rest) to min(|a|, input_max) / input_max * output: degrees of joint rotation (bones) or a
morph weight. Profiles' plain ``limits`` are clamps (output = input_max); VRM files give their
own range maps, which are applied as the VRM specifications define them. Look-by-morph rigs
clamp at the angles their shapes reach at weight 1.

Look shapes are not trusted by their names alone: when the scene can read its geometry
(glTF, shapes.py), a look-by-morph mapping is refused if no look target moves an eyeball
vertex (lids and skin only; no eye joint turns the eyeballs either).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.core.rig import EYE_SIDES
from rigs.profile import Profile, bare_name, load_profiles

from .scene import Scene

SIDES = ("Left", "Right")
EYE_JOINT = {side: joint for joint, side in EYE_SIDES.items()}  # side -> the joint name curves use
INTEROCULAR_M = 0.063
DEFAULT_LIMITS = {"outward": 35.0, "inward": 35.0, "up": 30.0, "down": 35.0}
VRM_LOOK = {"lookLeft", "lookRight", "lookUp", "lookDown"}


@dataclass(frozen=True)
class MorphDrive:
    """Semantic ``channel`` drives morph target ``target`` of scene node ``node`` at ``weight`` x its value."""

    channel: str
    node: int
    target: int
    weight: float = 1.0


@dataclass(frozen=True)
class Character:
    """What retargeting animates, and how.

    - ``frame``: (3, 3) world directions of the character's left, up, forward (columns).
    - ``eyes``: side ("Left"/"Right") -> scene node index of the eye joint (empty when the
      gaze is by morphs); ``centres``: side -> rest eye position, world metres.
    - ``gaze_by``: "bones" (turn the eye joints) or "morphs" (per-eye eyeLook* weights) or
      "expressions" (VRM's shared lookLeft/Right/Up/Down).
    - ``ranges``: direction -> (input_max degrees, output) (module docstring).
    - ``morphs``: every morph target driven; ``report``: what was found and mapped, and what not.
    """

    family: str
    frame: np.ndarray
    eyes: dict[str, int]
    centres: dict[str, np.ndarray]
    gaze_by: str
    ranges: dict[str, tuple[float, float]]
    morphs: tuple[MorphDrive, ...]
    report: tuple[str, ...]


def parse_maps(items) -> dict[str, str]:
    """``--map SEMANTIC=NAME`` options -> {semantic: name}; InputError for malformed ones."""
    result = {}
    for item in items or ():
        semantic, sep, name = item.partition("=")
        if not sep or not semantic.strip() or not name.strip():
            raise InputError(f"--map {item!r} must look like SEMANTIC=NAME, e.g. LeftEye=J_Adj_L_FaceEye")
        result[semantic.strip()] = name.strip()
    return result


def character_for(
    scene: Scene,
    profile_name: str = "auto",
    maps: dict[str, str] | None = None,
    source: str = "character",
    lids_only: bool = False,
) -> Character:
    """Pick the profile (``auto``: the first, in profile order, that finds the gaze) and map the scene;
    ``lids_only``: look shapes that move no eyeball are driven for the lids' follow of the gaze instead of
    refused."""
    profiles = load_profiles()
    maps = maps or {}
    if profile_name != "auto":
        if profile_name not in profiles:
            raise InputError(f"unknown rig profile {profile_name!r}; known: auto, {', '.join(profiles)}")
        return _map(scene, profiles[profile_name], maps, source, lids_only)
    tried = []
    for profile in profiles.values():
        if not _detected(scene, profile):
            continue
        try:
            return _map(scene, profile, maps, source, lids_only)
        except NoGaze as error:
            tried.append(f"{profile.family}: {error}")
    searched = "; ".join(tried) or "no profile's markers matched"
    raise InputError(
        f"{source}: found no eyes to animate ({searched}); searched eye bones {_joint_help(profiles)} "
        f"and ARKit eyeLook* morph targets; name yours with --map LeftEye=NODE --map RightEye=NODE"
    )


class NoGaze(InputError):
    """The profile found nothing to turn the eyes with."""


def _joint_help(profiles: dict[str, Profile]) -> str:
    names = {
        n
        for p in profiles.values()
        for side in EYE_JOINT.values()
        for n in p.joints.get(side, ())
        if p.source == "names"
    }
    return ", ".join(sorted(names)) + " and name patterns like eye.L, Eye_L, LeftEyeball"


def _detected(scene: Scene, profile: Profile) -> bool:
    detect = profile.detect
    if not detect:
        return True
    if "extension" in detect:
        return detect["extension"] in scene.extensions
    names = [node.name for _, node in scene.candidates()]
    targets = {t for _, node in scene.candidates() for t in node.targets}
    return (
        (
            any(n.startswith(tuple(detect.get("node_prefixes", ()))) for n in names)
            if detect.get("node_prefixes")
            else False
        )
        or any(re.fullmatch(p, n) for p in detect.get("node_patterns", ()) for n in names)
        or any(m in targets for m in detect.get("morphs", ()))
    )


def _map(scene: Scene, profile: Profile, maps: dict[str, str], source: str, lids_only: bool = False) -> Character:
    report = [f"{source}: {profile.family} (rig profile {profile.name})"]
    ext = _vrm_extension(scene, profile)
    known = {*EYE_JOINT.values(), *profile.morphs, *profile.morph_patterns}
    unknown = sorted(set(maps) - known)
    if unknown:
        raise InputError(
            f"--map {unknown[0]}=...: not a channel of the {profile.name} profile; channels: {', '.join(sorted(known))}"
        )
    gaze_by, ranges, range_note = _gaze_mode(profile, ext)
    eyes: dict[str, int] = {}
    if gaze_by == "bones":
        for side in SIDES:
            eyes[side] = _eye_joint(scene, profile, ext, EYE_JOINT[side], maps)
            report.append(f"{EYE_JOINT[side]}: node {scene.nodes[eyes[side]].name!r} (turned from its rest pose)")
    gaze_channels = _gaze_channels(profile, gaze_by)
    found: dict[str, tuple[str, list[MorphDrive]]] = {}
    for channel in [*gaze_channels, "eyeBlinkLeft", "eyeBlinkRight"]:
        hit = _morph_drives(scene, profile, ext, channel, maps)
        if hit is None:
            report.append(
                f"not animated: {channel} (no {' / '.join(_candidates(profile, channel))} target{_empty_note(profile)})"
            )
        else:
            found[channel] = hit
    shared = _shared_blink(profile, found)
    if shared:
        for channel in ("eyeBlinkLeft", "eyeBlinkRight"):
            found[channel] = _morph_drives(scene, profile, ext, channel, {}, only=shared)
    drives: list[MorphDrive] = []
    for channel, (label, channel_drives) in found.items():
        drives.extend(channel_drives)
        targets = ", ".join(
            f"{scene.nodes[d.node].name}:{scene.nodes[d.node].targets[d.target]}"
            + (f" x{d.weight:g}" if d.weight != 1 else "")
            for d in channel_drives
        )
        report.append(f"{channel}: {label} -> {targets}")
    if gaze_by != "bones" and not any(d.channel in gaze_channels for d in drives):
        raise NoGaze(f"no {' / '.join(gaze_channels)} morph target found")
    if gaze_by == "morphs" and scene.shapes is not None:
        report.append(_look_shapes_checked(scene, [d for d in drives if d.channel in gaze_channels], source, lids_only))
    left_alone = sorted(
        {
            c
            for c in (*profile.morphs, *profile.morph_patterns)
            if c not in gaze_channels and not c.startswith("eyeBlink")
        }
    )
    if left_alone:
        report.append(
            f"left alone: {', '.join(left_alone)} (the eyes turn by {gaze_by}; driving both would turn them twice)"
        )
    report.append(f"gaze: {gaze_by}, {range_note}")
    report.append("not animated: pupil size (the family has no pupil control)")
    frame, centres = _frame(scene, eyes)
    if not eyes:
        report.append("frame: no eye positions in the file, so the glTF convention (+Z forward, +X left) is assumed")
    return Character(profile.family, frame, eyes, centres, gaze_by, ranges, tuple(drives), tuple(report))


def _look_shapes_checked(scene: Scene, drives: list[MorphDrive], source: str, lids_only: bool) -> str:
    """The report line on what the look targets move; InputError when they move no eyeball
    vertex (morph gaze has no eye joint, so nothing would turn the eyeballs), unless ``lids_only``."""
    verdict = scene.shapes.look_verdict([(d.node, d.target) for d in drives], [i for i, _ in scene.candidates()])
    if verdict.moved is False and lids_only:
        return (
            f"lids only (--lids-only): the eyeLook* morph targets move no vertex of the eyeballs "
            f"({', '.join(verdict.eyeballs)}), so the eyes stay still; they drive the lids' follow of the gaze, "
            "and the blinks play"
        )
    if verdict.moved is False:
        raise InputError(
            f"{source}: the eyeLook* morph targets move no vertex of the eyeballs ({', '.join(verdict.eyeballs)}; "
            "they move only the lids and skin) and no eye joint turns them, so the eyes would stare ahead; name the "
            "eye bones with --map LeftEye=NODE --map RightEye=NODE, add eye joints or look shapes that move the "
            "eyeballs, or animate only the blinks and the lids' follow with --lids-only"
        )
    return verdict.note


def _vrm_extension(scene: Scene, profile: Profile) -> dict:
    if profile.source == "names":
        return {}
    ext = scene.extensions.get({"vrm1": "VRMC_vrm", "vrm0": "VRM"}[profile.source])
    if not isinstance(ext, dict):
        raise NoGaze(f"the file has no {profile.detect.get('extension')} extension")
    return ext


def _gaze_mode(profile: Profile, ext: dict) -> tuple[str, dict[str, tuple[float, float]], str]:
    """(gaze_by, ranges, description) from the profile, or from the VRM file's lookAt."""
    if profile.gaze_by == "bones":
        limits = {**DEFAULT_LIMITS, **profile.gaze.get("limits", {})}
        return (
            "bones",
            {k: (float(v), float(v)) for k, v in limits.items()},
            "limits " + ", ".join(f"{k} {v:g} deg" for k, v in limits.items()),
        )
    if profile.gaze_by == "morphs":
        h, v = float(profile.gaze["horizontal"]), float(profile.gaze["vertical"])
        return (
            "morphs",
            {"outward": (h, h), "inward": (h, h), "up": (v, v), "down": (v, v)},
            f"look shapes taken to turn the eyes {h:g} deg sideways and {v:g} deg up or down at weight 1, eyes kept "
            "within those angles",
        )
    layout = LOOK_AT_LAYOUTS[profile.source]
    holder = ext.get(layout.holder) or {}
    by = "expressions" if holder.get(layout.type_key) == layout.by_expressions else "bones"
    default_out = 1.0 if by == "expressions" else 10.0
    ranges = {
        direction: (
            _range_value(holder, key, layout.input_field, 90.0),
            _range_value(holder, key, layout.output_field, default_out),
        )
        for direction, key in layout.maps.items()
    }
    unit = "" if by == "expressions" else " deg"
    note = "the file's lookAt range maps " + ", ".join(f"{d} {i:g} deg -> {o:g}{unit}" for d, (i, o) in ranges.items())
    return by, ranges, note


@dataclass(frozen=True)
class LookAtLayout:
    """Where a VRM version keeps its lookAt: the object holding it, the key and value that say it turns
    expressions (not bones), each direction's range-map key, and the map's input and output fields."""

    holder: str
    type_key: str
    by_expressions: str
    maps: dict[str, str]
    input_field: str
    output_field: str


LOOK_AT_LAYOUTS = {
    "vrm1": LookAtLayout(
        "lookAt",
        "type",
        "expression",
        {
            "inward": "rangeMapHorizontalInner",
            "outward": "rangeMapHorizontalOuter",
            "down": "rangeMapVerticalDown",
            "up": "rangeMapVerticalUp",
        },
        "inputMaxValue",
        "outputScale",
    ),
    "vrm0": LookAtLayout(
        "firstPerson",
        "lookAtTypeName",
        "BlendShape",
        {
            "inward": "lookAtHorizontalInner",
            "outward": "lookAtHorizontalOuter",
            "down": "lookAtVerticalDown",
            "up": "lookAtVerticalUp",
        },
        "xRange",
        "yRange",
    ),
}


MAX_INPUT_DEG = 180.0  # a range map's input: degrees off straight ahead
MAX_OUTPUT = 90.0  # a range map's output: degrees (no eye turns further in its socket) or a weight (clipped to 1)


def range_map_problem(value, is_input: bool) -> str | None:
    """Why ``value`` cannot be a VRM lookAt range map's input (``is_input``: VRM 1.0 inputMaxValue, 0.x
    xRange, degrees) or output (outputScale, yRange: degrees or a weight), or None when it can: an input must
    be a finite number above 0 (0 would divide by zero) and at most MAX_INPUT_DEG, an output one from 0 to
    MAX_OUTPUT. The reason reads after the field's name: "is 3e+38; it must be a number ..."."""
    high = MAX_INPUT_DEG if is_input else MAX_OUTPUT
    valid = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if valid and (0 < value <= high if is_input else 0 <= value <= high):
        return None
    bounds = "above 0 and at most" if is_input else "from 0 to"
    return f"is {str(value)[:20]}; it must be a number {bounds} {high:g}"


def _range_value(holder: dict, key: str, field: str, default: float) -> float:
    """A VRM lookAt range map's ``field`` (``default`` when absent); InputError when range_map_problem finds one."""
    entry = holder.get(key)
    value = entry.get(field, default) if isinstance(entry, dict) else default
    problem = range_map_problem(value, field in ("inputMaxValue", "xRange"))
    if problem:
        raise InputError(f"the VRM lookAt {key}.{field} {problem}")
    return float(value)


def _gaze_channels(profile: Profile, gaze_by: str) -> list[str]:
    if gaze_by == "bones":
        return []
    if gaze_by == "expressions":
        return sorted(VRM_LOOK)
    return [c for c in (*profile.morphs, *profile.morph_patterns) if c.startswith("eyeLook")]


def _eye_joint(scene: Scene, profile: Profile, ext: dict, semantic: str, maps: dict[str, str]) -> int:
    """The one movable node for an eye; NoGaze (with the reason) when there is none."""
    if semantic in maps:
        hits, how = scene.find(maps[semantic]), f"--map {semantic}={maps[semantic]}"
        if not hits:
            raise InputError(f"{how}: the file has no node called {maps[semantic]!r}")
    else:
        hits, how = _joint_hits(scene, profile, ext, semantic)
    movable = [i for i in hits if not scene.nodes[i].skinned]
    # An eyeball mesh parented to an eye bone matches the same names: the bone wins.
    for preferred in (
        [i for i in movable if scene.nodes[i].joint],
        [i for i in movable if scene.nodes[i].mesh is None],
    ):
        if preferred:
            movable = preferred
            break
    if len(movable) == 1:
        return movable[0]
    if len(movable) > 1:
        characters = scene.character_names(movable)
        if len(set(characters)) == len(characters):
            names = ", ".join(f"{scene.nodes[i].name!r} in {c!r}" for i, c in zip(movable, characters))
            choose = f"choose the character with --character {' or '.join(characters)}, or "
        else:
            names, choose = ", ".join(repr(scene.nodes[i].name) for i in movable), ""
        raise InputError(
            f"several nodes could be the {semantic} ({names}; the file may hold several characters): {choose}name "
            f"the node with --map {semantic}=NAME"
        )
    if hits:
        raise NoGaze(
            f"{semantic} {scene.nodes[hits[0]].name!r} holds a skinned mesh and is no joint; glTF ignores the "
            "transform of a skinned mesh's node, so those eyes cannot be turned (add eye bones)"
        )
    raise NoGaze(f"no {semantic} ({how})")


def _joint_hits(scene: Scene, profile: Profile, ext: dict, semantic: str) -> tuple[list[int], str]:
    if profile.source == "vrm1":
        bones = (ext.get("humanoid") or {}).get("humanBones") or {}
        nodes = [(bones.get(b) or {}).get("node") for b in profile.joints.get(semantic, ())]
        return _valid_nodes(scene, nodes), f"humanoid {' / '.join(profile.joints.get(semantic, ()))}"
    if profile.source == "vrm0":
        bones = (ext.get("humanoid") or {}).get("humanBones") or []
        wanted = profile.joints.get(semantic, ())
        return _valid_nodes(
            scene, [b.get("node") for b in bones if isinstance(b, dict) and b.get("bone") in wanted]
        ), f"humanoid {' / '.join(wanted)}"
    for name in profile.joints.get(semantic, ()):
        if scene.find(name):
            return scene.find(name), f"name {name}"
    patterns = profile.joint_patterns.get(semantic, ())
    hits = [
        i
        for i, node in scene.candidates()
        if any(p.fullmatch(node.name) or p.fullmatch(bare_name(node.name)) for p in patterns)
    ]
    return hits, "names " + " / ".join([*profile.joints.get(semantic, ()), *(p.pattern for p in patterns)])


def _valid_nodes(scene: Scene, nodes) -> list[int]:
    return [n for n in nodes if isinstance(n, int) and scene.is_candidate(n)]


def _candidates(profile: Profile, channel: str) -> list[str]:
    return [*profile.morphs.get(channel, ()), *(p.pattern for p in profile.morph_patterns.get(channel, ()))]


def _morph_drives(
    scene: Scene, profile: Profile, ext: dict, channel: str, maps: dict[str, str], only: str | None = None
):
    """(label, drives) for the first candidate of ``channel`` that binds a target; None if none does."""
    if channel in maps:
        name = maps[channel]
        drives = [
            MorphDrive(channel, i, node.targets.index(name)) for i, node in scene.candidates() if name in node.targets
        ]
        if not drives:
            raise InputError(f"--map {channel}={name}: the file has no morph target called {name!r}")
        return name, drives
    if profile.source in ("vrm1", "vrm0"):
        for preset in profile.morphs.get(channel, ()):
            if only is not None and preset != only:
                continue
            drives = _vrm_binds(scene, profile, ext, channel, preset)
            if drives:
                return preset, drives
        return None
    names = [only] if only is not None else profile.morphs.get(channel, ())
    for name in names:
        drives = [
            MorphDrive(channel, i, node.targets.index(name)) for i, node in scene.candidates() if name in node.targets
        ]
        if drives:
            return name, drives
    if only is None:
        targets = list(dict.fromkeys(t for _, node in scene.candidates() for t in node.targets))
        for pattern in profile.morph_patterns.get(channel, ()):
            for name in targets:
                if pattern.fullmatch(name) or pattern.fullmatch(bare_name(name)):
                    return _morph_drives(scene, profile, ext, channel, {}, only=name)
    return None


def _vrm_binds(scene: Scene, profile: Profile, ext: dict, channel: str, preset: str) -> list[MorphDrive]:
    """Morph targets an expression (VRM 1.0) or blend shape group (VRM 0.x) binds, weights 0..1."""
    drives = []
    if profile.source == "vrm1":
        expressions = ext.get("expressions") or {}
        expression = (
            (expressions.get("preset") or {}).get(preset) or (expressions.get("custom") or {}).get(preset) or {}
        )
        for bind in expression.get("morphTargetBinds") or []:
            node, index = bind.get("node"), bind.get("index")
            if _has_target(scene, node, index):
                drives.append(MorphDrive(channel, node, index, float(bind.get("weight", 1.0))))
        return drives
    groups = (ext.get("blendShapeMaster") or {}).get("blendShapeGroups") or []
    for group in groups:
        if isinstance(group, dict) and str(group.get("presetName", "")).lower() == preset:
            for bind in group.get("binds") or []:
                for node_index, node in scene.candidates():
                    if node.mesh == bind.get("mesh") and _has_target(scene, node_index, bind.get("index")):
                        drives.append(
                            MorphDrive(channel, node_index, bind["index"], float(bind.get("weight", 100.0)) / 100.0)
                        )
    return drives


def _has_target(scene: Scene, node, index) -> bool:
    """Whether ``node`` is a node mapping may use (with --character, the chosen one's) with morph target ``index``."""
    return (
        isinstance(node, int)
        and scene.is_candidate(node)
        and isinstance(index, int)
        and 0 <= index < len(scene.nodes[node].targets)
    )


def _empty_note(profile: Profile) -> str:
    if profile.source == "names":
        return ""
    return "; the file's expressions for it are missing or bind no morph target"


def _shared_blink(profile: Profile, found: dict) -> str | None:
    """The both-eyes blink to use for both eyes when either eye fell back to it, else None
    (a per-side blink on the other eye as well would close that eye twice)."""
    shared = set(_candidates(profile, "eyeBlinkLeft")) & set(_candidates(profile, "eyeBlinkRight"))
    for channel in ("eyeBlinkLeft", "eyeBlinkRight"):
        if channel in found and found[channel][0] in shared:
            return found[channel][0]
    return None


def _frame(scene: Scene, eyes: dict[str, int]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(frame, centres) from the eyes' rest positions (module docstring)."""
    if not eyes:
        left, up = np.array([1.0, 0.0, 0.0]), np.asarray(scene.up, dtype=float)
        frame = np.stack([left, up, np.cross(left, up)], axis=1)
        return frame, {"Left": left * INTEROCULAR_M / 2, "Right": -left * INTEROCULAR_M / 2}
    world = scene.world_matrices()
    centres = {side: world[node][:3, 3] * scene.meters_per_unit for side, node in eyes.items()}
    across = centres["Left"] - centres["Right"]
    if np.linalg.norm(across) < 1e-6:
        raise InputError("the left and right eye joints sit at the same point; the character's left cannot be found")
    left = across / np.linalg.norm(across)
    file_up = np.asarray(scene.up, dtype=float)
    up = file_up - (file_up @ left) * left
    if np.linalg.norm(up) < 1e-3:
        raise InputError("the eyes lie along the file's up axis; the character's up cannot be found")
    up /= np.linalg.norm(up)
    return np.stack([left, up, np.cross(left, up)], axis=1), centres
