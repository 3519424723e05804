"""Scene: the parts of a user's character that retargeting reads, whatever the file format.

Nodes are glTF nodes or UsdSkel joints and meshes, parents before or after children, each
with its rest transform relative to its parent (translation in the file's units, rotation
unit quaternion x, y, z, w, scale) in the file's space (glTF: metres, +Y up).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from gazeexport.core.errors import InputError
from gazeexport.core.rotation import transform_matrices


@dataclass(frozen=True)
class SceneNode:
    """One node. ``targets``: morph target names of the mesh it holds (empty when none) and
    ``weights`` their rest weights;
    ``skinned``: it holds a skinned mesh (glTF ignores such a node's own transform);
    ``mesh``: the file's mesh index (glTF) or None; ``joint``: a joint of a skin or skeleton;
    ``skin_joints``: for a skinned mesh, the nodes (indices) its skin's joints are;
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
    skin_joints: tuple[int, ...] = ()
    key: object = None


@dataclass(frozen=True)
class Scene:
    """A character file's nodes, its document-level extensions (VRM's live there), its up
    axis (unit vector; glTF: +Y), its length unit (metres per unit; glTF: 1) and, when the file
    holds several characters and one was chosen, the indices of that one's nodes (``members``;
    None: every node). Mapping looks for eyes and morph targets among the members only.
    ``shapes``: what can read the file's morph-target geometry (glTF: shapes.GltfShapes, whose
    ``look_verdict`` says whether look targets move the eyeballs), None when the reader cannot."""

    nodes: tuple[SceneNode, ...]
    extensions: dict = field(default_factory=dict)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    meters_per_unit: float = 1.0
    members: frozenset[int] | None = None
    shapes: object | None = field(default=None, compare=False, repr=False)

    def world_matrices(self) -> np.ndarray:
        """(N, 4, 4) rest-pose node-to-world transforms (column vectors), computed once per scene."""
        return self._world

    @cached_property
    def _world(self) -> np.ndarray:
        count = len(self.nodes)
        if not count:
            return np.zeros((0, 4, 4))
        local = transform_matrices(
            [n.translation for n in self.nodes], [n.rotation for n in self.nodes], [n.scale for n in self.nodes]
        )
        world = np.empty_like(local)
        placed = np.zeros(count, bool)
        for start in range(count):  # a loop, not recursion: a chain of nodes may be thousands deep
            chain = [start]
            while not placed[chain[-1]] and self.nodes[chain[-1]].parent is not None:
                chain.append(self.nodes[chain[-1]].parent)
            above = None  # the top of the chain is a root or already placed (then it sets above)
            for index in reversed(chain):
                if not placed[index]:
                    world[index] = local[index] if above is None else above @ local[index]
                    placed[index] = True
                above = world[index]
        return world

    def is_candidate(self, index: int) -> bool:
        """Whether mapping may use node ``index``: one of the chosen character's, or any when none was chosen."""
        return 0 <= index < len(self.nodes) and (self.members is None or index in self.members)

    def candidates(self) -> list[tuple[int, SceneNode]]:
        """(index, node) of the nodes mapping may use."""
        return [(i, node) for i, node in enumerate(self.nodes) if self.is_candidate(i)]

    def find(self, name: str) -> list[int]:
        """Indices of the candidate nodes called ``name``."""
        return self._by_name.get(name, [])

    @cached_property
    def _by_name(self) -> dict[str, list[int]]:
        named: dict[str, list[int]] = {}
        for i, node in self.candidates():
            named.setdefault(node.name, []).append(i)
        return named

    def ancestors(self, index: int) -> list[int]:
        """The node and its ancestors, nearest first."""
        chain = [index]
        while self.nodes[chain[-1]].parent is not None:
            chain.append(self.nodes[chain[-1]].parent)
        return chain

    def character(self, name: str) -> Scene:
        """This scene with ``members`` the character under the node called ``name``: that node,
        its descendants, and the skinned meshes whose skin joints are among them (exporters
        often put a character's meshes beside its skeleton, not under it)."""
        hits = [i for i, node in enumerate(self.nodes) if node.name == name]
        if len(hits) != 1:
            roots = ", ".join(sorted({repr(n.name) for n in self.nodes if n.parent is None})) or "none"
            raise InputError(
                f"--character {name}: {'no node' if not hits else f'{len(hits)} nodes'} of that name (top-level "
                f"nodes: {roots})"
            )
        children: dict[int, list[int]] = {}
        for i, node in enumerate(self.nodes):
            children.setdefault(node.parent, []).append(i)
        inside, todo = set(), [hits[0]]
        while todo:  # hits[0] and its descendants
            inside.add(todo[-1])
            todo.extend(children.get(todo.pop(), ()))
        inside |= {i for i, node in enumerate(self.nodes) if node.skin_joints and set(node.skin_joints) <= inside}
        return replace(self, members=frozenset(inside))

    def character_names(self, indices: list[int]) -> list[str]:
        """For nodes of different characters, the name of each one's character: its ancestor
        just below the deepest node all of them share (its root when they share none)."""
        chains = [self.ancestors(i)[::-1] for i in indices]  # root first
        depth = 0
        while all(len(c) > depth + 1 for c in chains) and len({c[depth] for c in chains}) == 1:
            depth += 1
        return [self.nodes[c[depth]].name for c in chains]
