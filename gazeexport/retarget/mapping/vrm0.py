"""The VRM 0.x strategy (the ``VRM`` extension; UniVRM before 0.100, older VRoid exports).

Eyes: the humanoid's ``humanBones`` list of {bone, node}. Morph targets: ``blendShapeMaster``'s
groups by ``presetName`` (any case), whose binds name a mesh (every candidate node holding it is
driven) and a morph target, weights 0..100 (driven as 0..1). The gaze: ``firstPerson.lookAtTypeName``
"Bone" or "BlendShape", its ``lookAt*`` degree maps (xRange degrees in, yRange out; the curve is
taken as linear; vrm.py).
"""

from __future__ import annotations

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

    def joint_hits(self, semantic: str) -> tuple[list[int], str]:
        wanted = self.profile.joints.get(semantic, ())
        bones = (self.extension.get("humanoid") or {}).get("humanBones") or []
        nodes = [b.get("node") for b in bones if isinstance(b, dict) and b.get("bone") in wanted]
        return self.humanoid_nodes(nodes), f"humanoid {' / '.join(wanted)}"

    def binds(self, channel: str, preset: str) -> list[MorphDrive]:
        groups = (self.extension.get("blendShapeMaster") or {}).get("blendShapeGroups") or []
        drives = []
        for group in groups:
            if isinstance(group, dict) and str(group.get("presetName", "")).lower() == preset:
                for bind in group.get("binds") or []:
                    for node_index, node in self.scene.candidates():
                        if node.mesh == bind.get("mesh") and has_target(self.scene, node_index, bind.get("index")):
                            weight = float(bind.get("weight", 100.0)) / 100.0
                            drives.append(MorphDrive(channel, node_index, bind["index"], weight))
        return drives
