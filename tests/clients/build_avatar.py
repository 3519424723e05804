"""Build a small test avatar of one rig family in Blender and export it with Blender's glTF exporter.

Usage: python build_avatar.py FAMILY OUT_PATH    (the venv's Python, which has the bpy module)
       python build_avatar.py --families           (prints the family names as a JSON list)
       --blender-only after OUT_PATH skips the VRM step: the file as Blender's exporter wrote it.

FAMILY is one of avatar/families.py's FAMILIES; OUT_PATH ends in .glb, .vrm (GLB bytes) or .gltf (a .gltf
with its .bin and textures beside it, Blender's "glTF Separate"). The avatar is modelled in
Blender (Z up, character facing -Y, so +Z in glTF; VRM 0.x faces +Y, so -Z in glTF), rigged
with an armature whose bones keep Blender's +Y-along-the-bone axes, skinned, given shape keys,
a packed PNG texture and actions, then written by bpy.ops.export_scene.gltf (Y up, skins,
morph targets with mesh.extras.targetNames, every action as a glTF animation). For the VRM
families the exported GLB's JSON chunk is then given the VRM extension by hand (BIN chunk kept
byte for byte), as a VRM exporter would write it.

Every family has: a head skin mesh with an image texture, two eyeballs (UV spheres whose poles
look forward; the polygons within 30 deg of the front pole carry the material "PupilLeft" or
"PupilRight", after the CHARACTER's side), an armature Hips > Spine > Neck > Head (> eyes when the
family has eye bones; the VRM families add the unweighted limbs VRM requires, VRM_LIMBS) and the
actions "Idle" (Hips/Spine/Neck sway) and "Nod" (Neck pitch 10 deg at 0.5 s), plus "Talk" (a
mouth shape key, 0.8 at 0.5 s) where the family has one; all 2 s long, at rest at t = 0, none
touching the eyes (but Blender's exporter writes rest keys for every bone).

Beside OUT_PATH it writes OUT_PATH + ".truth.json", the ground truth in glTF axes (metres,
+Y up); see avatar/truth.py for its fields. Stdout holds one JSON line {"path": ..., "truth": ...};
Blender's chatter goes to stderr. The same arguments give the same bytes.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

import bpy
from avatar.blender import add_actions, build, export, make_materials
from avatar.families import FAMILIES
from avatar.gltf_json import read_gltf, write_gltf
from avatar.truth import truth
from avatar.vrm import add_vrm


def main(argv: list[str]) -> int:
    if argv[1:] == ["--families"]:
        print(json.dumps(list(FAMILIES)))
        return 0
    argv = list(argv)
    blender_only = argv[3:] == ["--blender-only"]
    if blender_only:
        del argv[3]
    if len(argv) != 3 or argv[1] not in FAMILIES or Path(argv[2]).suffix.lower() not in (".glb", ".vrm", ".gltf"):
        print(__doc__ + f"\nfamilies: {', '.join(FAMILIES)}", file=sys.stderr)
        return 2
    family_name, path = argv[1], Path(argv[2]).resolve()
    family = FAMILIES[family_name]
    stdout = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        materials = make_materials(Path(tmp))
        arm, objects = build(family, materials)
        add_actions(arm, family, objects["skin"])
        bpy.context.scene.frame_set(0)
        export(path)
    document, rest = read_gltf(path)
    if family.vrm and not blender_only:
        add_vrm(document, family)
        write_gltf(path, document, rest)
    facts = truth(family_name, family, path, document, objects)
    truth_path = path.with_name(path.name + ".truth.json")
    truth_path.write_text(json.dumps(facts, indent=1) + "\n")
    json.dump({"path": str(path), "truth": str(truth_path)}, stdout)
    stdout.write("\n")
    stdout.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
