"""The test avatar in Blender: materials with a packed PNG texture, the armature, skinned meshes with shape keys,
the actions, and the export by Blender's glTF exporter (bpy)."""

from __future__ import annotations

import math
import struct
import zlib
from pathlib import Path

import bpy
import numpy as np

from .families import VRM_LIMBS, Family
from .geometry import (
    BONE_HEIGHTS,
    FORWARD,
    LOOK_DEG,
    SIDES,
    UP,
    Part,
    body,
    eye_centre,
    eye_look_delta,
    eyeball,
    head_skin,
    key_delta,
    to_blender,
)

FPS = 24


def png_bytes(width: int = 16, height: int = 16) -> bytes:
    """A small skin-coloured RGB PNG with a darker checker, encoded deterministically."""
    rows = []
    for y in range(height):
        row = bytearray([0])
        for x in range(width):
            shade = 0 if (x // 4 + y // 4) % 2 else 18
            row += bytes((205 - shade, 150 - shade, 125 - shade))
        rows.append(bytes(row))

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(b"".join(rows), 9))
        + chunk(b"IEND", b"")
    )


def material(name: str, colour, texture: bpy.types.Image | None = None) -> bpy.types.Material:
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*colour, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.6
    if texture is not None:
        node = mat.node_tree.nodes.new("ShaderNodeTexImage")
        node.image = texture
        mat.node_tree.links.new(node.outputs["Color"], bsdf.inputs["Base Color"])
    return mat


def make_materials(tmp: Path) -> dict[str, bpy.types.Material]:
    png = tmp / "SkinTexture.png"
    png.write_bytes(png_bytes())
    image = bpy.data.images.load(str(png))
    image.name = "SkinTexture"
    image.pack()
    return {
        "Skin": material("Skin", (0.8, 0.58, 0.47), image),
        "Cloth": material("Cloth", (0.2, 0.25, 0.4)),
        "Sclera": material("Sclera", (0.92, 0.91, 0.88)),
        "Iris": material("Iris", (0.18, 0.38, 0.55)),
        "PupilLeft": material("PupilLeft", (0.01, 0.01, 0.01)),
        "PupilRight": material("PupilRight", (0.01, 0.01, 0.01)),
    }


def make_armature(family: Family) -> bpy.types.Object:
    data = bpy.data.armatures.new(family.armature_name)
    arm = bpy.data.objects.new(family.armature_name, data)
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    parent = None
    for role in ("hips", "spine", "neck", "head"):
        bone = data.edit_bones.new(family.bones[role])
        low, high = BONE_HEIGHTS[role]
        direction = UP
        if role == "head":
            tilt = math.radians(family.head_tilt_roll_deg[0])
            direction = UP * math.cos(tilt) + FORWARD * math.sin(tilt)
        bone.head = to_blender(np.array([0, 0, low]), family)[0]
        bone.tail = to_blender(np.array([0, 0, low]) + (high - low) * direction, family)[0]
        bone.roll = math.radians(family.head_tilt_roll_deg[1]) if role == "head" else 0.0
        bone.parent = parent
        bone.use_connect = parent is not None
        parent = bone
    direction, roll = family.eye_bone
    for side in SIDES:
        name = family.bones[f"{side}_eye"]
        if name is None:
            continue
        bone = data.edit_bones.new(name)
        d = np.array(direction, float) * ([1, 1, 1] if side == "left" else [-1, 1, 1])
        bone.head = to_blender(eye_centre(side), family)[0]
        bone.tail = to_blender(eye_centre(side) + 0.02 * d / np.linalg.norm(d), family)[0]
        bone.roll = math.radians(roll if side == "left" else -roll)
        bone.parent = parent
    if family.vrm:  # the limbs VRM requires: unweighted, upright (identity rest in glTF), T-pose positions
        for side, sign in (("L", 1), ("R", -1)):
            for _, name, parent_name, (left, forward, up) in VRM_LIMBS:
                bone = data.edit_bones.new(name.format(side=side))
                bone.head = to_blender(np.array([sign * left, forward, up]), family)[0]
                bone.tail = to_blender(np.array([sign * left, forward, up + 0.05]), family)[0]
                bone.parent = data.edit_bones[family.bones.get(parent_name) or parent_name.format(side=side)]
    bpy.ops.object.mode_set(mode="OBJECT")
    return arm


def make_mesh(
    name: str,
    parts: list[Part],
    family: Family,
    materials: dict,
    arm: bpy.types.Object,
    keys: dict[str, np.ndarray],
    bone_parent: str | None = None,
) -> bpy.types.Object:
    """One mesh object of the parts, skinned to arm (or, with bone_parent, parented to that bone).

    The glTF mesh is called name; so is its node, except where a bone has that name (node name + "Mesh").
    """
    verts = np.concatenate([p.verts for p in parts])
    offsets = np.cumsum([0] + [len(p.verts) for p in parts])
    faces = [tuple(int(i) + int(offsets[k]) for i in face) for k, p in enumerate(parts) for face in p.faces]
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(to_blender(verts, family).tolist(), [], faces)
    used = list(dict.fromkeys(m for p in parts for m in p.materials))
    for m in used:
        mesh.materials.append(materials[m])
    mesh.polygons.foreach_set("material_index", [used.index(m) for p in parts for m in p.materials])
    mesh.polygons.foreach_set("use_smooth", [True] * len(faces))
    if any(p.uvs is not None for p in parts):
        layer = mesh.uv_layers.new(name="UVMap")
        corner_uvs = [
            uv for p in parts for face_uvs in (p.uvs or [[(0.5, 0.5)] * len(f) for f in p.faces]) for uv in face_uvs
        ]
        layer.data.foreach_set("uv", np.array(corner_uvs, float).ravel())
    mesh.update()
    # the object (the glTF node) is named like its mesh, unless a bone has that name ("Head")
    obj = bpy.data.objects.new(f"{name}Mesh" if name in family.bones.values() else name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.parent = arm
    if bone_parent is None:
        for k, part in enumerate(parts):
            for bone, weights in part.groups.items():
                group = obj.vertex_groups.get(bone) or obj.vertex_groups.new(name=bone)
                for i in np.flatnonzero(weights > 0):
                    group.add([int(i + offsets[k])], float(weights[i]), "REPLACE")
        obj.modifiers.new("Armature", "ARMATURE").object = arm
    else:
        obj.parent_type, obj.parent_bone = "BONE", bone_parent
        bpy.context.view_layer.update()
        obj.matrix_world = obj.matrix_world.Identity(4)
    if keys:
        obj.shape_key_add(name="Basis", from_mix=False)
        for key_name, delta in keys.items():
            block = obj.shape_key_add(name=key_name, from_mix=False)
            block.data.foreach_set("co", to_blender(verts + delta, family).ravel())
    return obj


def build(family: Family, materials: dict) -> tuple[bpy.types.Object, dict[str, bpy.types.Object]]:
    """The armature and the mesh objects, by role ("skin", "body", "eye_left", ...)."""
    arm = make_armature(family)
    bones = family.bones
    eye_bone = {side: bones[f"{side}_eye"] or bones["head"] for side in SIDES}
    eyes = [eyeball(side, eye_bone[side]) for side in SIDES]
    skin = head_skin(bones)
    objects = {}

    def keys_for(parts: list[Part], names) -> dict[str, np.ndarray]:
        verts = np.concatenate([p.verts for p in parts])
        tags = np.concatenate([[p.tag] * len(p.verts) for p in parts])
        out = {}
        for key in names:
            delta = np.zeros_like(verts)
            if key in family.skin_keys:
                delta[tags == "skin"] = key_delta(key, verts[tags == "skin"])
            if family.eye_keys:
                turn = eye_look_delta(key, verts, tags)
                if turn is not None:
                    delta += turn
            out[key] = delta
        return out

    skin_parts = [skin, *eyes] if family.eyes == "in_skin" else [skin]
    objects["skin"] = make_mesh(family.skin, skin_parts, family, materials, arm, keys_for(skin_parts, family.skin_keys))
    objects["body"] = make_mesh(family.body, [body(bones)], family, materials, arm, {})
    if family.eyes == "combined":
        objects["eyes"] = make_mesh(family.eye_meshes[0], eyes, family, materials, arm, {})
    elif family.eyes in ("separate", "bone_child"):
        for side, part, name in zip(SIDES, eyes, family.eye_meshes):
            suffix = "Left" if side == "left" else "Right"
            names = [f"eyeLook{d}{suffix}" for d in LOOK_DEG] if family.eye_keys else []
            parent = bones[f"{side}_eye"] if family.eyes == "bone_child" else None
            objects[f"eye_{side}"] = make_mesh(name, [part], family, materials, arm, keys_for([part], names), parent)
    return arm, objects


def add_actions(arm: bpy.types.Object, family: Family, skin: bpy.types.Object) -> None:
    """Idle (Hips yaw, Spine lean, Neck pitch sway) and Nod (Neck pitch), 2 s at 24 fps, rest at t = 0;
    Talk (a shape key of the skin) where the family names one. Each action is left on an NLA track."""
    from mathutils import Quaternion

    bpy.context.scene.render.fps = FPS
    bpy.context.scene.frame_start, bpy.context.scene.frame_end = 0, 2 * FPS
    arm.animation_data_create()
    curve = [0.0, 1.0, 0.0, -1.0, 0.0]
    frames = [0, 12, 24, 36, 48]
    motions = {
        # pose rotations are in bone axes: +Y along the (upright) bone, +X the character's left (its right for
        # VRM 0.x, built turned round), +Z its forward (backward): yaw about Y, pitch about X, lean about Z
        "Idle": {"hips": ((0, 1, 0), 3.0), "spine": ((0, 0, 1), 2.0), "neck": ((1, 0, 0), 2.5)},
        "Nod": {"neck": ((1, 0, 0), 10.0)},
    }
    for action_name, bones in motions.items():
        action = bpy.data.actions.new(action_name)
        arm.animation_data.action = action
        for role, (axis, degrees) in bones.items():
            pose = arm.pose.bones[family.bones[role]]
            pose.rotation_mode = "QUATERNION"
            for frame, value in zip(frames, curve):
                pose.rotation_quaternion = Quaternion(axis, math.radians(degrees * value))
                pose.keyframe_insert("rotation_quaternion", frame=frame, group=pose.name)
            pose.rotation_quaternion = Quaternion()
        stash(arm.animation_data, action)
    if family.talk_key:
        keys = skin.data.shape_keys
        keys.animation_data_create()
        action = bpy.data.actions.new("Talk")
        keys.animation_data.action = action
        block = keys.key_blocks[family.talk_key]
        for frame, value in zip(frames, [0.0, 0.8, 0.0, 0.6, 0.0]):
            block.value = value
            block.keyframe_insert("value", frame=frame)
        block.value = 0.0
        stash(keys.animation_data, action)


def stash(animation_data, action) -> None:
    """Put the action on its own NLA track (as Blender's "Stash" does) and unassign it."""
    slot = animation_data.action_slot
    track = animation_data.nla_tracks.new()
    track.name = action.name
    strip = track.strips.new(action.name, int(action.frame_range[0]), action)
    strip.action_slot = slot
    animation_data.action = None


def export(path: Path) -> None:
    suffix = path.suffix.lower()
    bpy.ops.export_scene.gltf(
        filepath=str(path),
        export_format="GLTF_SEPARATE" if suffix == ".gltf" else "GLB",
        export_yup=True,
        export_skins=True,
        export_morph=True,
        export_apply=False,
        export_animations=True,
        export_animation_mode="ACTIONS",
        export_nla_strips=True,
        export_image_format="AUTO",
        export_materials="EXPORT",
        export_cameras=False,
        export_lights=False,
    )
    if suffix == ".vrm":  # the exporter appends .glb to a name that does not end in it
        written = path.with_name(path.name + ".glb")
        if written.exists():
            written.replace(path)
