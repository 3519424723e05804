"""Scene: the parts of a user's character that retargeting reads, whatever the file format.

Nodes are glTF nodes or UsdSkel joints and meshes, parents before or after children, each
with its rest transform relative to its parent (translation in the file's units, rotation
unit quaternion x, y, z, w, scale) in the file's space (glTF: metres, +Y up).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..rotation import transform_matrix


@dataclass(frozen=True)
class SceneNode:
    """One node. ``targets``: morph target names of the mesh it holds (empty when none) and
    ``weights`` their rest weights;
    ``skinned``: it holds a skinned mesh (glTF ignores such a node's own transform);
    ``mesh``: the file's mesh index (glTF) or None; ``joint``: a joint of a skin or skeleton;
    ``key``: how the writer finds it again."""

    name: str
    parent: int | None
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    targets: tuple[str, ...] = ()
    weights: tuple[float, ...] = ()
    skinned: bool = False
    mesh: int | None = None
    joint: bool = False
    key: object = None


@dataclass(frozen=True)
class Scene:
    """A character file's nodes, its document-level extensions (VRM's live there), its up
    axis (unit vector; glTF: +Y) and its length unit (metres per unit; glTF: 1)."""

    nodes: tuple[SceneNode, ...]
    extensions: dict = field(default_factory=dict)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    meters_per_unit: float = 1.0

    def world_matrices(self) -> np.ndarray:
        """(N, 4, 4) rest-pose node-to-world transforms (column vectors)."""
        count = len(self.nodes)
        local = [transform_matrix(n.translation, n.rotation, n.scale) for n in self.nodes]
        world: list[np.ndarray | None] = [None] * count

        def resolve(index: int) -> np.ndarray:
            if world[index] is None:
                parent = self.nodes[index].parent
                world[index] = local[index] if parent is None else resolve(parent) @ local[index]
            return world[index]

        return np.array([resolve(i) for i in range(count)]) if count else np.zeros((0, 4, 4))

    def find(self, name: str) -> list[int]:
        """Indices of the nodes called ``name``."""
        return [i for i, node in enumerate(self.nodes) if node.name == name]
