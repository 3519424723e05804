"""The VRM 1.0 strategy (the ``VRMC_vrm`` extension; VRoid Studio, UniVRM 0.100+).

Eyes: the humanoid's ``humanBones`` object (bone name -> node). Morph targets: the expressions
(``preset``, then ``custom``) and their ``morphTargetBinds``, weights 0..1. The gaze: ``lookAt.type``
"bone" or "expression", its ``rangeMap*`` maps (vrm.py).
"""

from __future__ import annotations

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

    def joint_hits(self, semantic: str) -> tuple[list[int], str]:
        wanted = self.profile.joints.get(semantic, ())
        bones = (self.extension.get("humanoid") or {}).get("humanBones") or {}
        nodes = [(bones.get(b) or {}).get("node") for b in wanted]
        return self.humanoid_nodes(nodes), f"humanoid {' / '.join(wanted)}"

    def binds(self, channel: str, preset: str) -> list[MorphDrive]:
        expressions = self.extension.get("expressions") or {}
        expression = (
            (expressions.get("preset") or {}).get(preset) or (expressions.get("custom") or {}).get(preset) or {}
        )
        drives = []
        for bind in expression.get("morphTargetBinds") or []:
            node, index = bind.get("node"), bind.get("index")
            if has_target(self.scene, node, index):
                drives.append(MorphDrive(channel, node, index, float(bind.get("weight", 1.0))))
        return drives
