"""Rig profiles: how a family of characters names the semantic channels (data in rigs/profiles/*.toml).

A profile maps our channels (joints ``LeftEye``, ``RightEye`` and ``Head``, the joint ``--head``
turns; morph channels ``eyeBlinkLeft`` ... and, for look-by-morph rigs, ``eyeLook*`` or VRM's
``look*``) to the names a family uses. ``source`` says where names are looked up:
- ``names``: node names and morph target names in the file; ``joints`` / ``morphs`` list exact
  candidates in order of preference, ``joint_patterns`` / ``morph_patterns`` regular
  expressions (case-insensitive, matched against the whole name, with or without a
  ``prefix:`` or ``prefix|`` namespace);
- ``vrm1`` / ``vrm0``: VRM humanoid bone names and expression (blend shape) preset names.
``gaze.by`` is ``bones`` (turn eye joints, ``limits`` in degrees), ``morphs`` (ARKit eyeLook*
weights reaching 1 at ``horizontal`` / ``vertical`` degrees) or ``lookAt`` (as the VRM file says).
Retargeting has one strategy per pair it reads: ``names`` with ``bones`` or ``morphs``, ``vrm1`` or ``vrm0``
with ``lookAt`` (gazeexport.retarget.mapping); it refuses a profile with any other pair.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from gazeexport.core.errors import InputError

PROFILE_DIR = Path(__file__).with_name("profiles")
SOURCES = ("names", "vrm1", "vrm0")
GAZE_MODES = ("bones", "morphs", "lookAt")


@dataclass(frozen=True)
class Profile:
    """One family's mapping from semantic channels to its own names (see the module docstring)."""

    name: str
    family: str
    order: int
    source: str
    detect: dict = field(default_factory=dict)
    joints: dict[str, tuple[str, ...]] = field(default_factory=dict)
    joint_patterns: dict[str, tuple[re.Pattern, ...]] = field(default_factory=dict)
    morphs: dict[str, tuple[str, ...]] = field(default_factory=dict)
    morph_patterns: dict[str, tuple[re.Pattern, ...]] = field(default_factory=dict)
    gaze: dict = field(default_factory=dict)

    @property
    def gaze_by(self) -> str:
        return self.gaze.get("by", "bones")


def _patterns(table: dict) -> dict[str, tuple[re.Pattern, ...]]:
    return {channel: tuple(re.compile(p, re.IGNORECASE) for p in patterns) for channel, patterns in table.items()}


def read_profile(path: Path) -> Profile:
    """Parse one profile file; InputError names the file and the problem."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
        profile = Profile(
            name=path.stem,
            family=data["family"],
            order=int(data["order"]),
            source=data["source"],
            detect=data.get("detect", {}),
            joints={k: tuple(v) for k, v in data.get("joints", {}).items()},
            joint_patterns=_patterns(data.get("joint_patterns", {})),
            morphs={k: tuple(v) for k, v in data.get("morphs", {}).items()},
            morph_patterns=_patterns(data.get("morph_patterns", {})),
            gaze=data.get("gaze", {}),
        )
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, KeyError, TypeError, ValueError, re.error) as error:
        raise InputError(f"rig profile {path}: {error}") from None
    if profile.source not in SOURCES or profile.gaze_by not in GAZE_MODES:
        raise InputError(f"rig profile {path}: source must be one of {SOURCES} and gaze.by one of {GAZE_MODES}")
    return profile


def load_profiles() -> dict[str, Profile]:
    """Every profile in rigs/profiles, by name, in auto-detection order."""
    profiles = [read_profile(path) for path in sorted(PROFILE_DIR.glob("*.toml"))]
    return {p.name: p for p in sorted(profiles, key=lambda p: p.order)}


def bare_name(name: str) -> str:
    """A node or target name without its ``prefix:`` / ``prefix|`` namespace (for patterns)."""
    return re.split(r"[:|]", name)[-1]
