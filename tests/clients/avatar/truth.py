"""The ground truth written beside each test avatar (glTF axes, metres, +Y up): see truth()."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .families import VRM_EXTENSIONS, Family
from .geometry import EYE_RADIUS, FORWARD, LEFT, LOOK_DEG, SIDES, UP, eye_centre, look_rotation, rotate, to_gltf
from .gltf_json import node_index, world_matrices


def rounded(values, digits: int = 6) -> list[float]:
    return [round(float(v), digits) + 0.0 for v in values]


def truth(family_name: str, family: Family, path: Path, document: dict, objects: dict) -> dict:
    """The ground truth, glTF axes (metres, +Y up).

    forward / left / up: the character's unit vectors. head: joint names of head, neck, hips.
    eyes[side]: centre (rest world position of the eyeball centre), radius, pupil_material, joint (eye
    bone node name or null), mesh_node (node whose mesh holds that eyeball), gaze_local (the rest gaze,
    forward, in the joint's local axes, or null).
    morph_targets: glTF mesh name -> its targetNames. look_morphs: eyeLook* name -> {side, direction,
    degrees} for the morphs that turn an eyeball (weight 1 turns it by exactly that; vertices move
    linearly with the weight, so weight w turns it by atan2(w sin a, 1 - w + w cos a)).
    skin: the head skin's glTF mesh and node names. blink_targets: the skin morph closing both / the
    left / the right eye, or null. animations: the
    glTF animations in file order; animation_targets: the nodes each one's channels target (Blender's
    exporter writes every bone of the armature, at rest where the action leaves it alone).
    """
    worlds = world_matrices(document)
    forward, left, up = (to_gltf(np.array([v]), family)[0] for v in (FORWARD, LEFT, UP))
    eyes = {}
    for side in SIDES:
        joint = family.bones[f"{side}_eye"]
        gaze_local = None
        if joint is not None:
            rotation = worlds[node_index(document, joint)][:3, :3]
            gaze_local = rounded(np.linalg.solve(rotation, forward))
        holder = objects.get(f"eye_{side}") or objects.get("eyes") or objects["skin"]
        eyes[side] = {
            "centre": rounded(to_gltf(eye_centre(side), family)[0]),
            "radius": EYE_RADIUS,
            "pupil_material": "PupilLeft" if side == "left" else "PupilRight",
            "joint": joint,
            "mesh_node": holder.name,
            "gaze_local": gaze_local,
        }
    look = {}
    if family.eye_keys:
        for name in [f"eyeLook{d}{s}" for d in LOOK_DEG for s in ("Left", "Right")]:
            side, axis, degrees = look_rotation(name)
            direction = rotate(FORWARD[None], np.zeros(3), axis, degrees)[0]
            look[name] = {
                "side": "left" if side == "left" else "right",
                "degrees": degrees,
                "direction": rounded(to_gltf(direction, family)[0]),
            }
    return {
        "family": family_name,
        "file": path.name,
        "vrm": VRM_EXTENSIONS.get(family.vrm),
        "forward": rounded(forward),
        "left": rounded(left),
        "up": rounded(up),
        "head": {"joint": family.bones["head"], "neck": family.bones["neck"], "hips": family.bones["hips"]},
        "bones": [b for b in family.bones.values() if b],
        "eyes": eyes,
        "skin": {"mesh": family.skin, "node": objects["skin"].name},
        "pupil_materials": {"left": "PupilLeft", "right": "PupilRight"},
        "morph_targets": {
            m["name"]: m.get("extras", {}).get("targetNames", [])
            for m in document["meshes"]
            if m.get("extras", {}).get("targetNames")
        },
        "look_morphs": look,
        "blink_targets": {
            which: ({"mesh": family.skin, "node": objects["skin"].name, "target": key} if key else None)
            for which, key in zip(("both", "left", "right"), family.blinks)
        },
        "animations": [a.get("name") for a in document.get("animations", [])],
        "animation_targets": {
            a.get("name"): sorted({document["nodes"][c["target"]["node"]].get("name", "") for c in a["channels"]})
            for a in document.get("animations", [])
        },
        "traps": list(family.traps),
    }
