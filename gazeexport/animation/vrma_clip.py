"""What a .vrma (VRMC_vrm_animation 1.0) plays, read back as a trace: its gaze and blinks, no pupil.

The first animation (the one VRM runtimes load) is read, through the extension's nodes: the
``lookAt`` node's rotation is the gaze (the direction it turns +Z, in the avatar's head space:
+X its left, +Y up), turned into device space as clip.py turns the eyes; the ``blink``,
``blinkLeft`` and ``blinkRight`` preset expressions' weights (their nodes' translation.x, clamped
to [0, 1] as runtimes do) close the lids, each eye by blink + its own side's weight (at most 1),
and a frame is a blink while the mean closure covers the pupil, as clip.py reads the reference
head's lids. The humanoid's ``head`` bone, where the file animates its rotation, is the head's turn (the
track's head columns; the lookAt is then the gaze in the turned head), read at the lookAt's key times. A .vrma
holds no pupil. Expression keys are read at the lookAt's key times (linear interpolation; a missing expression
never closes the lids); CUBICSPLINE samplers are refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from msgspec import UNSET

from gazeexport.core.blink import covered
from gazeexport.core.errors import InputError
from gazeexport.core.files import shown
from gazeexport.core.rig import EYE_SIDES
from gazeexport.formats import vrm_schema as vs
from gazeexport.formats.accessors import AccessorReader
from gazeexport.formats.gltf_files import load_gltf
from gazeexport.formats.gltf_schema import Sampler, check_document, typed

from .clip import device_of, forward_of, turn_of

BLINKS = ("blink", *(f"blink{side}" for side in EYE_SIDES.values()))
"""The preset expressions that close the lids: both eyes, then each side's."""


@dataclass(frozen=True)
class LookTrack:
    """A .vrma's trace: ``time`` (N,) s, ``x`` and ``y`` device space in [0, 1], ``blink`` (N,) 0 or 1;
    ``head_yaw_deg``, ``head_pitch_deg`` (N,) the head's turn where the file turns it, else None."""

    time: np.ndarray
    x: np.ndarray
    y: np.ndarray
    blink: np.ndarray
    head_yaw_deg: np.ndarray | None = None
    head_pitch_deg: np.ndarray | None = None


def read_vrma(path: Path) -> LookTrack:
    """The trace a .vrma plays (module docstring); InputError, one line saying why, when it cannot be read."""
    document, buffers = load_gltf(path)
    try:
        return _trace(document, AccessorReader(document, buffers))
    except ValueError as error:  # InputError is one, from the accessors
        raise InputError(f"{shown(path)}: not a .vrma plot can read back: {error}") from None


def _trace(document: dict, reader: AccessorReader) -> LookTrack:
    check_document(document)
    host = typed(document, vs.Host)
    where = "$.extensions.VRMC_vrm_animation"
    if host.extensions.animation is UNSET:
        raise ValueError("it has no VRMC_vrm_animation extension")
    parts = typed(host.extensions.animation, vs.AnimationParts, where)
    if parts.look_at is UNSET:
        raise ValueError("it has no lookAt, so it animates no gaze")
    look = typed(parts.look_at, vs.AnimationLookAt, f"{where}.lookAt")
    presets = {}
    if parts.expressions is not UNSET:
        presets = typed(parts.expressions, vs.AnimationExpressions, f"{where}.expressions").preset or {}
    blinks = {
        name: typed(presets[name], vs.NodeRef, f"{where}.expressions.preset.{name}")
        for name in BLINKS
        if name in presets
    }
    if not host.animations:
        raise ValueError("it holds no animation")
    animation = host.animations[0]
    samplers = {(c.target.node, c.target.path): animation.samplers[c.sampler] for c in animation.channels}
    if (look.node, "rotation") not in samplers:
        raise ValueError(f"its first animation has no rotation channel for the lookAt node {look.node}")
    times, rotations = _keys(reader, samplers[look.node, "rotation"])
    x, y = device_of(forward_of(rotations))
    weights = {}
    for name, ref in blinks.items():
        if (ref.node, "translation") in samplers:
            keys, values = _keys(reader, samplers[ref.node, "translation"])
            weights[name] = np.clip(np.interp(times, keys, values[:, 0]), 0.0, 1.0)
    both = weights.get("blink", np.zeros(len(times)))
    closure = np.mean([np.minimum(1.0, both + weights.get(f"blink{side}", 0.0)) for side in EYE_SIDES.values()], axis=0)
    return LookTrack(times, x, y, covered(closure), *_head_turn(parts, reader, samplers, times, where))


def _head_turn(parts: vs.AnimationParts, reader: AccessorReader, samplers: dict, times: np.ndarray, where: str):
    """(yaw, pitch) degrees of the humanoid head bone's rotation at ``times``, (None, None) where none turns;
    ValueError where its keys are not the lookAt's."""
    if parts.humanoid is UNSET:
        return None, None
    bones = typed(parts.humanoid, vs.AnimationHumanoid, f"{where}.humanoid").human_bones
    head = typed(bones["head"], vs.NodeRef, f"{where}.humanoid.humanBones.head") if "head" in bones else None
    if head is None or (head.node, "rotation") not in samplers:
        return None, None
    keys, rotations = _keys(reader, samplers[head.node, "rotation"])
    if len(keys) != len(times) or np.any(np.abs(keys - times) > 1e-6):
        raise ValueError("its head bone's keys are not at the lookAt's key times")
    return turn_of(rotations)


def _keys(reader: AccessorReader, sampler: Sampler) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of a sampler; ValueError for CUBICSPLINE keys or times and values of unequal counts."""
    if sampler.interpolation == "CUBICSPLINE":
        raise ValueError("its samplers are CUBICSPLINE, which plot does not read back")
    times, values = reader.floats(sampler.input)[:, 0], reader.floats(sampler.output)
    if len(values) != len(times) or len(times) < 2 or np.any(np.diff(times) <= 0):
        raise ValueError(f"a sampler's {len(times)} key times and {len(values)} values are not a clip")
    return times, values
