"""The VRM 1.0 strategy (the ``VRMC_vrm`` extension; VRoid Studio, UniVRM 0.100+).

Eyes: the humanoid's ``humanBones`` object (bone name -> node). Morph targets: the expressions
(``preset``, then ``custom``) and their ``morphTargetBinds``, weights 0..1. The gaze: ``lookAt.type``
"bone" or "expression", its ``rangeMap*`` maps (vrm.py).
"""

from __future__ import annotations

from functools import cached_property

from msgspec import UNSET

from gazeexport.formats.gltf_schema import Expressions, Humanoid

from .types import MorphDrive, has_target
from .vrm import LookAtLayout, Vrm

LOOK_AT = LookAtLayout(
    "lookAt",
    "type",
    "expression",
    {
        "inward": "rangeMapHorizontalInner",
        "outward": "rangeMapHorizontalOuter",
        "down": "rangeMapVerticalDown",
        "up": "rangeMapVerticalUp",
    },
    "inputMaxValue",
    "outputScale",
)


class Vrm1(Vrm):
    """A VRM 1.0 profile (the module docstring)."""

    EXTENSION = "VRMC_vrm"
    LOOK_AT = LOOK_AT

    @cached_property
    def humanoid(self) -> Humanoid:
        return self.part("humanoid", Humanoid)

    @cached_property
    def expressions(self) -> Expressions:
        return self.part("expressions", Expressions)

    def joint_hits(self, semantic: str) -> tuple[list[int], str]:
        wanted = self.profile.joints.get(semantic, ())
        bones = self.humanoid.human_bones or {}
        named = [(name, bone.node) for name in wanted if (bone := bones.get(name)) is not None]
        return self.humanoid_nodes(named), f"humanoid {' / '.join(wanted)}"

    def binds(self, channel: str, preset: str) -> list[MorphDrive]:
        """The preset expression's binds (the custom one's when the file has no such preset), weights 0..1."""
        expression = (self.expressions.preset or {}).get(preset) or (self.expressions.custom or {}).get(preset)
        binds = (expression.morph_target_binds or []) if expression is not None else []
        return [
            MorphDrive(channel, bind.node, bind.index, 1.0 if bind.weight is UNSET else bind.weight)
            for bind in binds
            if has_target(self.scene, bind.node, bind.index)
        ]
