"""One profile's strategy applied to a scene: the Character, and the report of what was found and what not."""

from __future__ import annotations

from gazeexport.core.errors import InputError
from rigs.profile import Profile

from .eyes import eye_joint, frame_of
from .head import HEAD, head_joint
from .scene import Scene
from .types import (
    EYE_JOINT,
    SIDES,
    Character,
    Found,
    GazeBy,
    MorphDrive,
    NoGaze,
    Strategy,
    candidate_names,
    target_drives,
)

BLINKS = ("eyeBlinkLeft", "eyeBlinkRight")


def map_character(
    kind: type[Strategy], profile: Profile, scene: Scene, maps: dict[str, str], source: str, lids_only: bool = False
) -> Character:
    """The Character ``profile`` (whose strategy is ``kind``) finds in ``scene``, ``maps`` (``--map``) naming
    channels over the profile; NoGaze when it finds nothing to turn the eyes with, InputError for a bad
    ``--map`` or a character it cannot animate (``source`` names the file in the messages)."""
    report = [f"{source}: {profile.family} (rig profile {profile.name})"]
    strategy = kind.open(profile, scene)
    _check_maps(profile, maps)
    gaze = strategy.gaze()
    eyes: dict[str, int] = {}
    if gaze.by is GazeBy.BONES:
        for side in SIDES:
            eyes[side] = eye_joint(strategy, scene, EYE_JOINT[side], maps)
            report.append(f"{EYE_JOINT[side]}: node {scene.nodes[eyes[side]].name!r} (turned from its rest pose)")
    drives = _morph_drives(strategy, profile, scene, gaze.channels, maps, report)
    looks = [d for d in drives if d.channel in gaze.channels]
    if gaze.by is not GazeBy.BONES and not looks:
        raise NoGaze(f"no {' / '.join(gaze.channels)} morph target found")
    note = strategy.look_note(looks, source, lids_only)
    if note is not None:
        report.append(note)
    channels = (*profile.morphs, *profile.morph_patterns)
    left_alone = sorted({c for c in channels if c not in gaze.channels and not c.startswith("eyeBlink")})
    if left_alone:
        report.append(
            f"left alone: {', '.join(left_alone)} (the eyes turn by {gaze.by}; driving both would turn them twice)"
        )
    report.append(f"gaze: {gaze.by}, {gaze.note}")
    report.append("not animated: pupil size (the family has no pupil control)")
    head = head_joint(strategy, scene, eyes, looks, maps)
    report.append(head.note)
    frame, centres = frame_of(scene, eyes)
    if not eyes:
        report.append("frame: no eye positions in the file, so the glTF convention (+Z forward, +X left) is assumed")
    return Character(
        profile.family,
        frame,
        eyes,
        centres,
        gaze.by,
        gaze.ranges,
        tuple(drives),
        tuple(report),
        head.node,
        head.problem,
    )


def _check_maps(profile: Profile, maps: dict[str, str]) -> None:
    """InputError for a ``--map`` channel the profile does not have."""
    known = {*EYE_JOINT.values(), HEAD, *profile.morphs, *profile.morph_patterns}
    unknown = sorted(set(maps) - known)
    if unknown:
        raise InputError(
            f"--map {unknown[0]}=...: not a channel of the {profile.name} profile; channels: {', '.join(sorted(known))}"
        )


def _morph_drives(
    strategy: Strategy,
    profile: Profile,
    scene: Scene,
    gaze_channels: tuple[str, ...],
    maps: dict[str, str],
    report: list[str],
) -> list[MorphDrive]:
    """The drives of the gaze's channels and the blinks, each channel's found or missing line added to ``report``."""
    found: dict[str, Found] = {}
    for channel in [*gaze_channels, *BLINKS]:
        hit = _channel_drives(strategy, scene, channel, maps)
        if hit is None:
            report.append(
                f"not animated: {channel} (no {' / '.join(candidate_names(profile, channel))} "
                f"target{strategy.missing_note})"
            )
        else:
            found[channel] = hit
    shared = _shared_blink(profile, found)
    if shared:
        for channel in BLINKS:
            found[channel] = strategy.morph_drives(channel, only=shared)
    drives: list[MorphDrive] = []
    for channel, (label, channel_drives) in found.items():
        drives.extend(channel_drives)
        targets = ", ".join(
            f"{scene.nodes[d.node].name}:{scene.nodes[d.node].targets[d.target]}"
            + (f" x{d.weight:g}" if d.weight != 1 else "")
            for d in channel_drives
        )
        report.append(f"{channel}: {label} -> {targets}")
    return drives


def _channel_drives(strategy: Strategy, scene: Scene, channel: str, maps: dict[str, str]) -> Found | None:
    """The morph target ``--map`` names for ``channel`` (InputError when the file has none of that name), else
    the strategy's."""
    if channel not in maps:
        return strategy.morph_drives(channel)
    name = maps[channel]
    drives = target_drives(scene, channel, name)
    if not drives:
        raise InputError(f"--map {channel}={name}: the file has no morph target called {name!r}")
    return name, drives


def _shared_blink(profile: Profile, found: dict[str, Found]) -> str | None:
    """The both-eyes blink to use for both eyes when either eye fell back to it, else None
    (a per-side blink on the other eye as well would close that eye twice)."""
    shared = set(candidate_names(profile, "eyeBlinkLeft")) & set(candidate_names(profile, "eyeBlinkRight"))
    for channel in BLINKS:
        if channel in found and found[channel][0] in shared:
            return found[channel][0]
    return None
