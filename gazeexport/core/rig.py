"""Rig: a character's skeleton, meshes and morph targets, as plain arrays in glTF space.

Space: metres, +Y up, the character faces +Z, +X is the character's left.
Rotations: unit quaternions (x, y, z, w). Each mesh is skinned to the rig's skeleton with
one joint per vertex (rigid skinning), so eyeballs turn with their eye joints.
Morph targets carry semantic names, the channels every writer and profile uses:
``eyeBlinkLeft``, ``pupilDilateRight`` ...
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .rotation import transform_matrix

EYE_SIDES = {"LeftEye": "Left", "RightEye": "Right"}  # every rig's eye joints, and the side each one is
EYE_JOINTS = tuple(EYE_SIDES)
HEAD_JOINT = "Head"  # the joint a turning head (a track's head columns) rotates, the eyes' parent


@dataclass(frozen=True)
class Joint:
    """A joint of the skeleton; transform relative to its parent's (rest pose)."""

    name: str
    parent: int | None
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Material:
    """A simple PBR material: linear RGBA base colour, roughness, no metal."""

    name: str
    base_color: tuple[float, float, float, float]
    roughness: float = 0.6


@dataclass(frozen=True)
class Primitive:
    """Triangles of one material. ``joint`` holds the skinning joint index of each vertex."""

    positions: np.ndarray  # (V, 3) float32, metres, bind pose
    normals: np.ndarray  # (V, 3) float32, unit length
    indices: np.ndarray  # (F * 3,) uint32
    material: int
    joint: np.ndarray  # (V,) int, index into Rig.joints
    targets: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (V, 3) position deltas


@dataclass(frozen=True)
class Mesh:
    """Primitives sharing one set of morph targets (every primitive has every target)."""

    name: str
    primitives: tuple[Primitive, ...]

    @property
    def target_names(self) -> tuple[str, ...]:
        return tuple(self.primitives[0].targets) if self.primitives else ()


@dataclass(frozen=True)
class Rig:
    """A character: joints (parents before children), meshes and materials.

    ``pupil_range_mm``: pupil diameters at pupilDilate weight 0 and 1 (linear between).
    ``look_pitch_deg``: eye pitch at which eyeLookUp / eyeLookDown reach weight 1.
    """

    name: str
    joints: tuple[Joint, ...]
    meshes: tuple[Mesh, ...]
    materials: tuple[Material, ...]
    pupil_range_mm: tuple[float, float] = (2.0, 8.0)
    look_pitch_deg: float = 25.0

    def joint_index(self, name: str) -> int:
        for index, joint in enumerate(self.joints):
            if joint.name == name:
                return index
        raise KeyError(f"rig {self.name!r} has no joint {name!r}")

    def rest_world_matrices(self) -> np.ndarray:
        """(J, 4, 4) rest-pose joint-to-rig transforms (column vectors: p_rig = M @ p_joint)."""
        matrices = np.zeros((len(self.joints), 4, 4))
        for index, joint in enumerate(self.joints):
            local = transform_matrix(joint.translation, joint.rotation)
            matrices[index] = local if joint.parent is None else matrices[joint.parent] @ local
        return matrices

    def joint_position(self, name: str) -> np.ndarray:
        """Rest position of a joint in rig space, metres."""
        return self.rest_world_matrices()[self.joint_index(name)][:3, 3]

    @property
    def target_names(self) -> tuple[str, ...]:
        """All morph target names of the rig, in mesh order."""
        return tuple(name for mesh in self.meshes for name in mesh.target_names)
