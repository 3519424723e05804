"""What the VRM strategies (vrm1.py, vrm0.py) share: the file's own extension names the eyes and the
morph targets, and its lookAt says how the gaze turns the eyes and how far.

Gaze ranges: every direction (outward, inward, up, down) maps an eye angle a (degrees from rest)
to min(|a|, input_max) / input_max * output: degrees of joint rotation (a bone lookAt) or a
morph weight (an expression lookAt), from the file's range maps, as the VRM specifications
define them.

The humanoid and the expressions are read as gltf_schema types them (``part``: the reading that checked
the file); the lookAt is read from the JSON itself, since its range maps get this module's stricter check
(range_map_problem) with its own messages, which the typed reading (a float for every number, inputs above
0 refused before that check) would change.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar, TypeVar

from msgspec import Struct

from gazeexport.core.errors import InputError
from gazeexport.formats.gltf_schema import typed
from rigs.profile import Profile

from .scene import Scene
from .types import Found, Gaze, GazeBy, MorphDrive, NoGaze

VRM_LOOK = ("lookDown", "lookLeft", "lookRight", "lookUp")  # the look expression channels, sorted
Part = TypeVar("Part", bound=Struct)
MAX_INPUT_DEG = 180.0  # a range map's input: degrees off straight ahead
MAX_OUTPUT = 90.0  # a range map's output: degrees (no eye turns further in its socket) or a weight (clipped to 1)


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


def _range_value(holder: dict, key: str, field: str, default: float, is_input: bool) -> float:
    """A VRM lookAt range map's ``field`` (``default`` when absent); InputError when range_map_problem finds one."""
    entry = holder.get(key)
    value = entry.get(field, default) if isinstance(entry, dict) else default
    problem = range_map_problem(value, is_input)
    if problem:
        raise InputError(f"the VRM lookAt {key}.{field} {problem}")
    return float(value)


@dataclass(frozen=True)
class Vrm(ABC):
    """A VRM profile: ``EXTENSION`` is the document extension it reads, ``LOOK_AT`` where that keeps its
    lookAt; a version's subclass reads its humanoid (``joint_hits``) and expressions (``binds``)."""

    profile: Profile
    scene: Scene
    extension: dict
    EXTENSION: ClassVar[str]
    LOOK_AT: ClassVar[LookAtLayout]
    missing_note: ClassVar[str] = "; the file's expressions for it are missing or bind no morph target"

    @classmethod
    def detected(cls, profile: Profile, scene: Scene) -> bool:
        """Whether the file declares the extension the profile's ``detect.extension`` names."""
        return not profile.detect or profile.detect["extension"] in scene.extensions

    @classmethod
    def searched_joints(cls, profile: Profile) -> tuple[str, ...]:
        return ()  # humanoid bones, not names

    @classmethod
    def open(cls, profile: Profile, scene: Scene) -> Vrm:
        extension = scene.extensions.get(cls.EXTENSION)
        if not isinstance(extension, dict):
            raise NoGaze(f"the file has no {profile.detect.get('extension')} extension")
        return cls(profile, scene, extension)

    def gaze(self) -> Gaze:
        """Bones or expressions as the file's lookAt type says, each direction through its range map."""
        layout = self.LOOK_AT
        holder = self.extension.get(layout.holder) or {}
        by = GazeBy.EXPRESSIONS if holder.get(layout.type_key) == layout.by_expressions else GazeBy.BONES
        default_out = 1.0 if by is GazeBy.EXPRESSIONS else 10.0
        ranges = {
            direction: (
                _range_value(holder, key, layout.input_field, 90.0, True),
                _range_value(holder, key, layout.output_field, default_out, False),
            )
            for direction, key in layout.maps.items()
        }
        unit = "" if by is GazeBy.EXPRESSIONS else " deg"
        note = "the file's lookAt range maps " + ", ".join(
            f"{d} {i:g} deg -> {o:g}{unit}" for d, (i, o) in ranges.items()
        )
        return Gaze(by, ranges, note, VRM_LOOK if by is GazeBy.EXPRESSIONS else ())

    @abstractmethod
    def joint_hits(self, semantic: str) -> tuple[list[int], str]:
        """The nodes the humanoid gives for the profile's bones for ``semantic``, and which bones those are."""

    @abstractmethod
    def binds(self, channel: str, preset: str) -> list[MorphDrive]:
        """The morph targets expression (blend shape group) ``preset`` binds, as drives of ``channel``."""

    def morph_drives(self, channel: str, only: str | None = None) -> Found | None:
        """The first of the profile's presets for the channel that binds a morph target."""
        for preset in self.profile.morphs.get(channel, ()):
            if only is not None and preset != only:
                continue
            drives = self.binds(channel, preset)
            if drives:
                return preset, drives
        return None

    def look_note(self, drives: list[MorphDrive], source: str, lids_only: bool) -> str | None:
        return None

    def part(self, key: str, kind: type[Part]) -> Part:
        """The extension's ``key`` object read as gltf_schema's ``kind`` (absent or null: kind's defaults), the
        reading that checked the file; InputError with its JSON path for a part that breaks it."""
        value = self.extension.get(key)
        if value is None:
            return kind()
        try:
            return typed(value, kind, f"$.extensions.{self.EXTENSION}.{key}")
        except ValueError as error:
            raise InputError(str(error)) from None

    def humanoid_nodes(self, named: list[tuple[str, object]]) -> list[int]:
        """Of the nodes a humanoid gives for its bones ((bone, node index) pairs), those mapping may use (with
        --character, the chosen one's); InputError for an index the file has no node for: the humanoid is
        broken, and guessing the eyes by name instead could turn other nodes."""
        for bone, node in named:
            if not (isinstance(node, int) and not isinstance(node, bool) and 0 <= node < len(self.scene.nodes)):
                raise InputError(
                    f"the {self.EXTENSION} humanoid's {bone} bone names node {node!r}, which the file does not have "
                    f"({len(self.scene.nodes)} nodes); fix the humanoid, or name the node with --profile generic "
                    "--map LeftEye=NODE --map RightEye=NODE"
                )
        return [node for _, node in named if self.scene.is_candidate(node)]
