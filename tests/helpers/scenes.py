"""Small retargeting Scenes made in code, a constant gaze to put on them, and where it turns an eye."""

from __future__ import annotations

import numpy as np

from gazeexport.animation.animate import Behaviour
from gazeexport.core.rotation import quaternion_matrix
from gazeexport.retarget.mapping.scene import Scene, SceneNode


def behaviour(yaw: float, pitch: float, frames: int = 3, closure: float = 0.0) -> Behaviour:
    """A constant gaze (degrees, head space) and lid closure."""
    full = np.full(frames, 1.0)
    return Behaviour(60.0, np.arange(frames) / 60, yaw * full, pitch * full, closure * full, 4.0 * full)


def scene_with(names_and_targets) -> Scene:
    """Nodes of (name, parent, x, morph target names): at x on the X axis, skinned meshes where they have targets."""
    nodes = []
    for name, parent, x, targets in names_and_targets:
        nodes.append(
            SceneNode(
                name,
                parent,
                translation=(x, 0.0, 0.0),
                targets=tuple(targets),
                weights=(0.0,) * len(targets),
                skinned=bool(targets),
                mesh=len(nodes) if targets else None,
            )
        )
    return Scene(tuple(nodes))


def world_rotation(scene: Scene, node: int, local: np.ndarray) -> np.ndarray:
    """World rotation of ``node`` with its local rotation replaced by ``local``."""
    parent = scene.nodes[node].parent
    world = scene.world_matrices()
    parent_rotation = (
        np.eye(3) if parent is None else world[parent][:3, :3] / np.linalg.norm(world[parent][:3, :3], axis=0)
    )
    return parent_rotation @ quaternion_matrix(local)


def gaze_after(scene: Scene, character, curves, side: str, frame: int = 0) -> np.ndarray:
    """World direction the eye's rest-forward points to at ``frame``."""
    node = character.eyes[side]
    rest = world_rotation(scene, node, np.asarray(scene.nodes[node].rotation))
    now = world_rotation(scene, node, curves.rotations[node][frame])
    return now @ rest.T @ character.frame[:, 2]
