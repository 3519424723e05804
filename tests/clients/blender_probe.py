"""Blender client probe: import an asset with Blender's own importer and sample its animation.

Usage: python blender_probe.py FILE TIMES_JSON    (the venv's Python, which has the bpy module)

FILE is .glb/.gltf (bpy.ops.import_scene.gltf) or .usd/.usda/.usdc/.usdz (bpy.ops.wm.usd_import,
so far tried only on a Blender-exported .usda); the importer is picked by extension and run
with default options into an empty scene. TIMES_JSON is a JSON array of animation times in
seconds, e.g. "[0.5, 1.0, 2.25]"; each is evaluated exactly (subframes between frames).

Stdout holds exactly one JSON object (Blender's own chatter is sent to stderr):
    {"client": "Blender 4.5.x LTS",
     "samples": [{"time": t,
                  "pupils": {"left": [x, y, z], "right": [x, y, z]},
                  "weights": {shapeKeyName: value, ...}}, ...]}
- pupils: mean of the evaluated (armature + shape keys) world positions, in metres, of the
  vertices of polygons whose material is "Pupil" (or "Pupil.001" ...), split by the sign of
  each vertex's rest x: x > 0 is "left" (the character's left). Axes are glTF's (Y up,
  +Z forward): Blender's importers turn a Y-up file's (x, y, z) into Blender's Z-up
  (x, -z, y), and the probe turns that back, glTF = (bx, bz, -by).
- weights: every shape key but the basis, of every mesh, as animated at time t.
An import failure prints a message to stderr and exits with status 1 (bad usage: status 2).
"""

from __future__ import annotations

import json
import os
import re
import sys
from pathlib import Path

import bpy
import numpy as np

PUPIL_MATERIAL = re.compile(r"Pupil(\.\d+)?")

# glTF time -> frame, found empirically and in io_scene_gltf2/blender/imp/animation_node.py:
# the importer keys glTF time t at frame t * scene.render.fps * fps_base, reading the scene's
# fps when it imports (fps 24/30/60 put the reference's second key, t = 1/60 s, at frames
# 0.4/0.5/1.0). There is no offset: t = 0 is frame 0 whatever scene.frame_start is (1), and
# the importer changes neither fps nor the frame range. (fps_base multiplies there although
# Blender plays at fps / fps_base, so it is kept at 1.) 60 fps puts a 60 fps bake's keys on
# integer frames; other times are reached through subframes.
GLTF_FPS = 60


def import_gltf(path: str) -> float:
    """Import a glTF file; returns the frames per second of its animation time."""
    bpy.context.scene.render.fps, bpy.context.scene.render.fps_base = GLTF_FPS, 1.0
    bpy.ops.import_scene.gltf(filepath=path)
    return GLTF_FPS


def import_usd(path: str) -> float:
    """Import a USD stage; returns the frames per second of its animation time.

    Blender's USD importer keys time code c at frame c (checked on a round trip through
    bpy.ops.wm.usd_export) and leaves the scene fps alone, so a frame is 1 / timeCodesPerSecond s.
    """
    from pxr import Usd

    bpy.ops.wm.usd_import(filepath=path)
    return Usd.Stage.Open(path).GetTimeCodesPerSecond()


IMPORTERS = {".glb": import_gltf, ".gltf": import_gltf,
             ".usd": import_usd, ".usda": import_usd, ".usdc": import_usd, ".usdz": import_usd}


def to_gltf_axes(points: np.ndarray) -> np.ndarray:
    """Blender world (x, y, z), Z up -> glTF (x, z, -y), Y up."""
    return np.stack([points[:, 0], points[:, 2], -points[:, 1]], axis=1)


def world_positions(obj: bpy.types.Object, mesh: bpy.types.Mesh) -> np.ndarray:
    """(V, 3) world positions of mesh's vertices, placed by obj's world matrix."""
    co = np.empty(len(mesh.vertices) * 3)
    mesh.vertices.foreach_get("co", co)
    matrix = np.array(obj.matrix_world)
    return co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]


def pupil_sides(obj: bpy.types.Object) -> dict[str, np.ndarray]:
    """Indices of obj's pupil vertices, by side, split by their rest x."""
    slots = [i for i, slot in enumerate(obj.material_slots) if slot.material and PUPIL_MATERIAL.fullmatch(slot.material.name)]
    mesh = obj.data
    vertices = {v for poly in mesh.polygons if poly.material_index in slots for v in poly.vertices}
    indices = np.array(sorted(vertices), dtype=int)
    rest_x = world_positions(obj, mesh)[indices, 0]
    return {"left": indices[rest_x > 0], "right": indices[rest_x < 0]}


def sample(pupil_meshes: dict[str, dict[str, np.ndarray]], keyed_meshes: list[bpy.types.Object]) -> dict:
    """Pupil centroids and shape key weights at the current frame."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    points: dict[str, list[np.ndarray]] = {"left": [], "right": []}
    for name, sides in pupil_meshes.items():
        evaluated = bpy.data.objects[name].evaluated_get(depsgraph)
        positions = world_positions(evaluated, evaluated.to_mesh())
        evaluated.to_mesh_clear()
        for side, indices in sides.items():
            points[side].append(positions[indices])
    pupils = {side: to_gltf_axes(np.concatenate(p)).mean(axis=0).tolist() for side, p in points.items()}
    weights = {key.name: key.value for obj in keyed_meshes for key in obj.data.shape_keys.key_blocks
               if key != obj.data.shape_keys.reference_key}
    return {"pupils": pupils, "weights": weights}


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    path, times = argv[1], [float(t) for t in json.loads(argv[2])]
    # Blender and its importers print to file descriptor 1 (from C and Python alike): keep a
    # handle on the real stdout for the JSON and point descriptor 1 at stderr.
    stdout = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    importer = IMPORTERS.get(Path(path).suffix.lower())
    if importer is None:
        print(f"blender_probe: no importer for {path!r}; known: {', '.join(IMPORTERS)}", file=sys.stderr)
        return 1
    if not Path(path).is_file():
        print(f"blender_probe: no such file {path!r}", file=sys.stderr)
        return 1
    try:
        fps = importer(path)
    except Exception as error:  # bpy.ops raises RuntimeError; pxr its own errors
        print(f"blender_probe: cannot import {path!r}: {error}", file=sys.stderr)
        return 1

    meshes = [obj for obj in bpy.context.scene.objects if obj.type == "MESH"]
    pupil_meshes = {obj.name: pupil_sides(obj) for obj in meshes}
    pupil_meshes = {name: sides for name, sides in pupil_meshes.items() if any(map(len, sides.values()))}
    if not pupil_meshes:
        print(f"blender_probe: {path!r} has no polygons with a Pupil material", file=sys.stderr)
        return 1
    keyed_meshes = [obj for obj in meshes if obj.data.shape_keys]

    samples = []
    for time in times:
        frame = time * fps
        whole = int(np.floor(frame))
        bpy.context.scene.frame_set(whole, subframe=frame - whole)
        samples.append({"time": time, **sample(pupil_meshes, keyed_meshes)})
    json.dump({"client": f"Blender {bpy.app.version_string}", "samples": samples}, stdout)
    stdout.write("\n")
    stdout.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
