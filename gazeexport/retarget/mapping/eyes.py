"""Where the eyes are: the one node each eye joint is, and the character's frame from the eyes' rest positions.

The frame comes from the file, never from a convention: left is the direction from the right eye
to the left eye, up is the file's +Y made perpendicular to it, forward is left x up (so a VRM 0.x
model facing -Z gets forward -Z; a Z-up USD stage gets up +Z). Each eye at rest is taken to look
along forward, whatever its joint's local axes are. A rig that gazes by morph targets only (ARKit
heads with no eye bones) has no eye positions: it gets +X as left and the file's up (glTF: +Z
forward) and eyes 63 mm apart for the convergence.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.errors import InputError

from .scene import Scene
from .types import NoGaze, Strategy

INTEROCULAR_M = 0.063


def eye_joint(strategy: Strategy, scene: Scene, semantic: str, maps: dict[str, str]) -> int:
    """The one movable node for eye joint ``semantic`` (``--map`` first, else the strategy's hits); NoGaze
    (with the reason) when there is none, InputError when several could be it."""
    hits, how = joint_candidates(strategy, scene, semantic, maps)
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
        raise InputError(_several(scene, semantic, movable))
    if hits:
        raise NoGaze(
            f"{semantic} {scene.nodes[hits[0]].name!r} holds a skinned mesh and is no joint; glTF ignores the "
            "transform of a skinned mesh's node, so those eyes cannot be turned (add eye bones)"
        )
    raise NoGaze(f"no {semantic} ({how})")


def joint_candidates(strategy: Strategy, scene: Scene, semantic: str, maps: dict[str, str]) -> tuple[list[int], str]:
    """(candidate nodes, how they were looked for) for joint channel ``semantic``: the node ``--map`` names
    (InputError when the file has none of that name), else the strategy's hits."""
    if semantic not in maps:
        return strategy.joint_hits(semantic)
    hits, how = scene.find(maps[semantic]), f"--map {semantic}={maps[semantic]}"
    if not hits:
        raise InputError(f"{how}: the file has no node called {maps[semantic]!r}")
    return hits, how


def _several(scene: Scene, semantic: str, movable: list[int]) -> str:
    """The error for several nodes that could be one eye: by character when each is another's."""
    characters = scene.character_names(movable)
    if len(set(characters)) == len(characters):
        names = ", ".join(f"{scene.nodes[i].name!r} in {c!r}" for i, c in zip(movable, characters))
        choose = f"choose the character with --character {' or '.join(characters)}, or "
    else:
        names, choose = ", ".join(repr(scene.nodes[i].name) for i in movable), ""
    return (
        f"several nodes could be the {semantic} ({names}; the file may hold several characters): {choose}name "
        f"the node with --map {semantic}=NAME"
    )


def frame_of(scene: Scene, eyes: dict[str, int]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(frame, centres): the character's left, up, forward (columns) and each eye's rest position (world
    metres), from the eyes' rest positions (the module docstring); InputError when they give no frame."""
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
