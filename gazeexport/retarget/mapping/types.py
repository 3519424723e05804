"""What mapping makes (Character, MorphDrive) and what each strategy provides (Strategy, Gaze)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import ClassVar, Protocol, Self

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.core.rig import EYE_SIDES
from rigs.profile import Profile

from .scene import Scene

SIDES = ("Left", "Right")
EYE_JOINT = {side: joint for joint, side in EYE_SIDES.items()}  # side -> the joint name curves use


class GazeBy(StrEnum):
    """How the gaze turns the eyes: the eye joints, per-eye eyeLook* weights, or VRM's shared look expressions."""

    BONES = "bones"
    MORPHS = "morphs"
    EXPRESSIONS = "expressions"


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
    - ``gaze_by``: how the gaze turns the eyes (GazeBy).
    - ``ranges``: direction -> (input_max degrees, output) (the package docstring).
    - ``morphs``: every morph target driven; ``report``: what was found and mapped, and what not.
    - ``head``: scene node index of the joint ``--head`` turns (an ancestor of the eyes), or None;
      ``head_problem``: why there is none, with what to do (one line; empty when there is one).
    """

    family: str
    frame: np.ndarray
    eyes: dict[str, int]
    centres: dict[str, np.ndarray]
    gaze_by: GazeBy
    ranges: dict[str, tuple[float, float]]
    morphs: tuple[MorphDrive, ...]
    report: tuple[str, ...]
    head: int | None = None
    head_problem: str = ""


class NoGaze(InputError):
    """The profile found nothing to turn the eyes with."""


@dataclass(frozen=True)
class Gaze:
    """How a strategy turns a character's eyes: ``by``; ``ranges`` (direction -> (input_max degrees,
    output)); ``note``, the report's description of the ranges; ``channels``, the morph channels that
    carry the gaze (none for bones)."""

    by: GazeBy
    ranges: dict[str, tuple[float, float]]
    note: str
    channels: tuple[str, ...] = ()


Found = tuple[str, list[MorphDrive]]  # (the name that bound, the drives it gives) for one channel


class Strategy(Protocol):
    """One kind of character (a profile's ``source`` and ``gaze.by``): how it is recognised and how
    it finds the eyes, the morph targets and the gaze's ranges in one scene (``open``)."""

    missing_note: ClassVar[str]  # appended to "not animated: CHANNEL (no ... target" lines

    @classmethod
    def detected(cls, profile: Profile, scene: Scene) -> bool:
        """Whether ``--profile auto`` should try the profile on the scene."""

    @classmethod
    def searched_joints(cls, profile: Profile) -> tuple[str, ...]:
        """The eye joint names the profile looks for, for the error that lists what was searched."""

    @classmethod
    def open(cls, profile: Profile, scene: Scene) -> Self:
        """The strategy for this scene; NoGaze when the file lacks what it reads (a VRM extension)."""

    def gaze(self) -> Gaze:
        """How the eyes turn; InputError for a range the file gives that means no angle."""

    def joint_hits(self, semantic: str) -> tuple[list[int], str]:
        """Candidate nodes for eye joint ``semantic`` ("LeftEye"), and how they were looked for."""

    def morph_drives(self, channel: str, only: str | None = None) -> Found | None:
        """The first of the channel's candidates (only ``only`` when given) that binds a morph target; None
        when none does."""

    def look_note(self, drives: list[MorphDrive], source: str, lids_only: bool) -> str | None:
        """The report line on what the gaze's morph targets move (None: nothing to say); InputError when
        they cannot turn the eyes."""


def candidate_names(profile: Profile, channel: str) -> list[str]:
    """The profile's names and name patterns for morph ``channel``, in order of preference."""
    return [*profile.morphs.get(channel, ()), *(p.pattern for p in profile.morph_patterns.get(channel, ()))]


def has_target(scene: Scene, node, index) -> bool:
    """Whether ``node`` is a node mapping may use (with --character, the chosen one's) with morph target ``index``."""
    return (
        isinstance(node, int)
        and scene.is_candidate(node)
        and isinstance(index, int)
        and 0 <= index < len(scene.nodes[node].targets)
    )


def target_drives(scene: Scene, channel: str, name: str) -> list[MorphDrive]:
    """``channel`` driving every candidate node's morph target called ``name``."""
    return [MorphDrive(channel, i, node.targets.index(name)) for i, node in scene.candidates() if name in node.targets]
