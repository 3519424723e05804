"""Mapping: a Scene plus a rig profile (rigs/profiles) -> the Character to animate.

Each kind of character is one strategy (types.Strategy), picked by its profile's ``source`` and
``gaze.by``: ``names.py`` (eye joints and blinks by name, the eyes turned as bones: Ready Player Me,
Mixamo, the generic patterns), ``arkit_shapes.py`` (per-eye eyeLook* morph targets found by name),
``vrm1.py`` and ``vrm0.py`` (the VRM extensions' humanoid, expressions and lookAt; ``vrm.py`` holds
what they share). Each owns its detection, where it finds eyes and morph targets, and the gaze's
ranges; ``assemble.py`` applies one to a scene, ``eyes.py`` picks the eye nodes and the frame.

Gaze ranges: every direction (outward, inward, up, down) maps an eye angle a (degrees from
rest) to min(|a|, input_max) / input_max * output: degrees of joint rotation (bones) or a
morph weight. Profiles' plain ``limits`` are clamps (output = input_max); VRM files give their
own range maps, which are applied as the VRM specifications define them. Look-by-morph rigs
clamp at the angles their shapes reach at weight 1.
"""

from __future__ import annotations

from gazeexport.core.errors import InputError
from rigs.profile import Profile, load_profiles

from .arkit_shapes import ArkitShapes
from .assemble import map_character
from .names import Names
from .scene import Scene
from .types import Character, GazeBy, MorphDrive, NoGaze, Strategy
from .vrm import range_map_problem
from .vrm0 import Vrm0
from .vrm1 import Vrm1

__all__ = ["Character", "GazeBy", "MorphDrive", "NoGaze", "character_for", "parse_maps", "range_map_problem"]

STRATEGIES: dict[tuple[str, str], type[Strategy]] = {  # (profile source, gaze.by) -> its strategy
    ("names", "bones"): Names,
    ("names", "morphs"): ArkitShapes,
    ("vrm1", "lookAt"): Vrm1,
    ("vrm0", "lookAt"): Vrm0,
}


def parse_maps(items) -> dict[str, str]:
    """``--map SEMANTIC=NAME`` options -> {semantic: name}; InputError for malformed ones."""
    result = {}
    for item in items or ():
        semantic, sep, name = item.partition("=")
        if not sep or not semantic.strip() or not name.strip():
            raise InputError(f"--map {item!r} must look like SEMANTIC=NAME, e.g. LeftEye=J_Adj_L_FaceEye")
        result[semantic.strip()] = name.strip()
    return result


def strategy_for(profile: Profile) -> type[Strategy]:
    """The strategy of the profile's ``source`` and ``gaze.by``; InputError for a pair no strategy handles."""
    kind = STRATEGIES.get((profile.source, profile.gaze_by))
    if kind is None:
        pairs = ", ".join(f"{source} with {by}" for source, by in STRATEGIES)
        raise InputError(
            f"rig profile {profile.name}: source {profile.source!r} with gaze.by {profile.gaze_by!r} is not "
            f"supported ({pairs} are)"
        )
    return kind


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
    kinds = {name: strategy_for(profile) for name, profile in profiles.items()}
    maps = maps or {}
    if profile_name != "auto":
        if profile_name not in profiles:
            raise InputError(f"unknown rig profile {profile_name!r}; known: auto, {', '.join(profiles)}")
        return map_character(kinds[profile_name], profiles[profile_name], scene, maps, source, lids_only)
    tried = []
    for name, profile in profiles.items():
        if not kinds[name].detected(profile, scene):
            continue
        try:
            return map_character(kinds[name], profile, scene, maps, source, lids_only)
        except NoGaze as error:
            tried.append(f"{profile.family}: {error}")
    searched = "; ".join(tried) or "no profile's markers matched"
    joints = sorted({n for name, profile in profiles.items() for n in kinds[name].searched_joints(profile)})
    raise InputError(
        f"{source}: found no eyes to animate ({searched}); searched eye bones {', '.join(joints)} and name patterns "
        "like eye.L, Eye_L, LeftEyeball and ARKit eyeLook* morph targets; name yours with --map LeftEye=NODE "
        "--map RightEye=NODE"
    )
