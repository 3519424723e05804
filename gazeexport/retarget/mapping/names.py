"""The names strategy: eye joints and morph targets found by their names in the file, the eyes turned as bones.

Ready Player Me, Mixamo / Fuse and the generic name patterns (profiles with ``source = "names"`` and
``gaze.by = "bones"``). A profile's ``joints`` / ``morphs`` are exact names in order of preference,
its ``joint_patterns`` / ``morph_patterns`` regular expressions matched against the whole name, with
or without a ``prefix:`` / ``prefix|`` namespace. Its ``limits`` clamp each direction (degrees).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import ClassVar

from rigs.profile import Profile, bare_name

from .scene import Scene
from .types import EYE_JOINT, Found, Gaze, GazeBy, MorphDrive, target_drives

DEFAULT_LIMITS = {"outward": 35.0, "inward": 35.0, "up": 30.0, "down": 35.0}


@dataclass(frozen=True)
class Names:
    """A profile whose names are the file's node and morph target names (the module docstring)."""

    profile: Profile
    scene: Scene
    missing_note: ClassVar[str] = ""

    @classmethod
    def detected(cls, profile: Profile, scene: Scene) -> bool:
        """A profile without markers always; else any node name with one of its ``node_prefixes`` or
        matching one of its ``node_patterns``, or any morph target among its ``morphs``."""
        detect = profile.detect
        if not detect:
            return True
        names = [node.name for _, node in scene.candidates()]
        targets = {t for _, node in scene.candidates() for t in node.targets}
        prefixes = tuple(detect.get("node_prefixes", ()))
        return (
            (bool(prefixes) and any(n.startswith(prefixes) for n in names))
            or any(re.fullmatch(p, n) for p in detect.get("node_patterns", ()) for n in names)
            or any(m in targets for m in detect.get("morphs", ()))
        )

    @classmethod
    def searched_joints(cls, profile: Profile) -> tuple[str, ...]:
        return tuple(n for side in EYE_JOINT.values() for n in profile.joints.get(side, ()))

    @classmethod
    def open(cls, profile: Profile, scene: Scene) -> Names:
        return cls(profile, scene)

    def gaze(self) -> Gaze:
        """The eye joints turned, each direction clamped at the profile's limit (degrees)."""
        limits = {**DEFAULT_LIMITS, **self.profile.gaze.get("limits", {})}
        return Gaze(
            GazeBy.BONES,
            {k: (float(v), float(v)) for k, v in limits.items()},
            "limits " + ", ".join(f"{k} {v:g} deg" for k, v in limits.items()),
        )

    def joint_hits(self, semantic: str) -> tuple[list[int], str]:
        """The nodes called the first of the profile's names that any node has, else those its patterns match."""
        scene, names = self.scene, self.profile.joints.get(semantic, ())
        for name in names:
            if scene.find(name):
                return scene.find(name), f"name {name}"
        patterns = self.profile.joint_patterns.get(semantic, ())
        hits = [
            i
            for i, node in scene.candidates()
            if any(p.fullmatch(node.name) or p.fullmatch(bare_name(node.name)) for p in patterns)
        ]
        return hits, "names " + " / ".join([*names, *(p.pattern for p in patterns)])

    def morph_drives(self, channel: str, only: str | None = None) -> Found | None:
        """The profile's names for the channel in order, then the first target name one of its patterns matches."""
        for name in [only] if only is not None else self.profile.morphs.get(channel, ()):
            drives = target_drives(self.scene, channel, name)
            if drives:
                return name, drives
        if only is None:
            targets = list(dict.fromkeys(t for _, node in self.scene.candidates() for t in node.targets))
            for pattern in self.profile.morph_patterns.get(channel, ()):
                for name in targets:
                    if pattern.fullmatch(name) or pattern.fullmatch(bare_name(name)):
                        return self.morph_drives(channel, only=name)
        return None

    def look_note(self, drives: list[MorphDrive], source: str, lids_only: bool) -> str | None:
        return None
