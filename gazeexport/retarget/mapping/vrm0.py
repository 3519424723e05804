"""The VRM 0.x strategy (the ``VRM`` extension; UniVRM before 0.100, older VRoid exports).

Eyes: the humanoid's ``humanBones`` list of {bone, node}. Morph targets: ``blendShapeMaster``'s
groups by ``presetName`` (any case), whose binds name a mesh (every candidate node holding it is
driven) and a morph target, weights 0..100 (driven as 0..1). The gaze: ``firstPerson.lookAtTypeName``
"Bone" or "BlendShape", its ``lookAt*`` degree maps (xRange degrees in, yRange out; the curve is
taken as linear; vrm.py).
"""

from __future__ import annotations

from functools import cached_property

from msgspec import UNSET

from gazeexport.formats.gltf_schema import BlendShapeMaster, Vrm0Humanoid

from .types import MorphDrive, has_target
from .vrm import LookAtLayout, Vrm

LOOK_AT = LookAtLayout(
    "firstPerson",
    "lookAtTypeName",
    "BlendShape",
    {
        "inward": "lookAtHorizontalInner",
        "outward": "lookAtHorizontalOuter",
        "down": "lookAtVerticalDown",
        "up": "lookAtVerticalUp",
    },
    "xRange",
    "yRange",
)


class Vrm0(Vrm):
    """A VRM 0.x profile (the module docstring)."""

    EXTENSION = "VRM"
    LOOK_AT = LOOK_AT

    @cached_property
    def humanoid(self) -> Vrm0Humanoid:
        return self.part("humanoid", Vrm0Humanoid)

    @cached_property
    def blend_shape_master(self) -> BlendShapeMaster:
        return self.part("blendShapeMaster", BlendShapeMaster)

    def joint_hits(self, semantic: str) -> tuple[list[int], str]:
        wanted = self.profile.joints.get(semantic, ())
        named = [(b.bone, b.node) for b in self.humanoid.human_bones or () if b.bone in wanted]
        return self.humanoid_nodes(named), f"humanoid {' / '.join(wanted)}"

    def binds(self, channel: str, preset: str) -> list[MorphDrive]:
        """Every bind of the groups whose presetName is ``preset`` (any case), on each node holding its mesh."""
        groups = self.blend_shape_master.blend_shape_groups or ()
        binds = [b for g in groups if (g.preset_name or "").lower() == preset for b in g.binds or ()]
        return [
            MorphDrive(channel, node_index, bind.index, (100.0 if bind.weight is UNSET else bind.weight) / 100.0)
            for bind in binds
            for node_index, node in self.scene.candidates()
            if node.mesh == bind.mesh and has_target(self.scene, node_index, bind.index)
        ]
