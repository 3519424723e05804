"""glTF 2.0 writer: Curves + Rig -> .glb bytes, or .gltf JSON plus its .bin buffer.

What it writes: one scene with the rig's joints as nodes (``Head`` > ``LeftEye``,
``RightEye``), one skinned mesh node per rig mesh (at the scene root, identity transform,
as glTF asks of skinned meshes), one skin over all joints, simple metallic-roughness
materials, ``mesh.extras.targetNames`` for the morph targets, and one animation: a LINEAR
``rotation`` channel per animated joint and one LINEAR ``weights`` channel per mesh node
with targets (every target of the mesh in each key). No extension is used.
"""

from __future__ import annotations

import json

import numpy as np
import pygltflib as g

from gazeexport.core.curves import Curves
from gazeexport.core.rig import Rig
from gazeexport.formats import glb
from gazeexport.formats.accessors import ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, BufferBuilder
from gazeexport.formats.gltf_animation import AnimationBuilder


def build_gltf(curves: Curves, rig: Rig, name: str = "Gaze") -> tuple[g.GLTF2, bytes]:
    """The glTF document and its binary buffer (the buffer's uri is left for the caller)."""
    gltf = g.GLTF2(asset=g.Asset(version="2.0", generator="gazeexport"), scene=0)
    views, accessors = [], []
    buffer = BufferBuilder(views, accessors)
    gltf.materials = [
        g.Material(
            name=m.name,
            pbrMetallicRoughness=g.PbrMetallicRoughness(
                baseColorFactor=list(m.base_color), metallicFactor=0.0, roughnessFactor=m.roughness
            ),
        )
        for m in rig.materials
    ]
    for joint in rig.joints:
        gltf.nodes.append(
            g.Node(
                name=joint.name,
                translation=_or_none(joint.translation, (0, 0, 0)),
                rotation=_or_none(joint.rotation, (0, 0, 0, 1)),
            )
        )
    for index, joint in enumerate(rig.joints):
        if joint.parent is not None:
            gltf.nodes[joint.parent].children.append(index)
    inverse_binds = np.linalg.inv(rig.rest_world_matrices()).transpose(0, 2, 1).astype(np.float32)  # column-major
    gltf.skins.append(
        g.Skin(
            name=rig.name,
            joints=list(range(len(rig.joints))),
            skeleton=0,
            inverseBindMatrices=buffer.add(inverse_binds),
        )
    )
    roots = [index for index, joint in enumerate(rig.joints) if joint.parent is None]
    mesh_nodes = {}
    for mesh in rig.meshes:
        gltf.meshes.append(_mesh(buffer, mesh))
        gltf.nodes.append(g.Node(name=mesh.name, mesh=len(gltf.meshes) - 1, skin=0))
        mesh_nodes[mesh.name] = len(gltf.nodes) - 1
    gltf.scenes.append(g.Scene(name=rig.name, nodes=roots + list(mesh_nodes.values())))
    gltf.animations.append(_animation(buffer, curves, rig, mesh_nodes, name))
    gltf.bufferViews = [g.BufferView(**view) for view in views]
    gltf.accessors = [g.Accessor(normalized=None, **accessor) for accessor in accessors]  # not pygltflib's False
    blob = bytes(buffer.data)
    gltf.buffers.append(g.Buffer(byteLength=len(blob)))
    return gltf, blob


def _or_none(value, identity):
    return None if np.allclose(value, identity) else [float(v) for v in value]


def _mesh(buffer: BufferBuilder, mesh) -> g.Mesh:
    primitives = []
    for primitive in mesh.primitives:
        count = len(primitive.positions)
        joints = np.zeros((count, 4), np.uint8)
        joints[:, 0] = primitive.joint
        skin_weights = np.zeros((count, 4), np.float32)
        skin_weights[:, 0] = 1.0
        attributes = g.Attributes(
            POSITION=buffer.add(primitive.positions, ARRAY_BUFFER, bounds=True),
            NORMAL=buffer.add(primitive.normals, ARRAY_BUFFER),
            JOINTS_0=buffer.add(joints, ARRAY_BUFFER),
            WEIGHTS_0=buffer.add(skin_weights, ARRAY_BUFFER),
        )
        targets = [
            g.Attributes(POSITION=buffer.add(delta, ARRAY_BUFFER, bounds=True)) for delta in primitive.targets.values()
        ]
        primitives.append(
            g.Primitive(
                attributes=attributes,
                indices=buffer.add(primitive.indices, ELEMENT_ARRAY_BUFFER),
                material=primitive.material,
                targets=targets or None,
            )
        )
    names = list(mesh.target_names)
    return g.Mesh(
        name=mesh.name,
        primitives=primitives,
        weights=[0.0] * len(names) if names else None,
        extras={"targetNames": names} if names else {},
    )


def _animation(buffer: BufferBuilder, curves: Curves, rig: Rig, mesh_nodes: dict[str, int], name: str) -> g.Animation:
    clip = AnimationBuilder(buffer, curves.times)
    for joint, quaternions in curves.rotations.items():
        q = quaternions.astype(np.float32)
        clip.add(rig.joint_index(joint), "rotation", q / np.linalg.norm(q, axis=1, keepdims=True))
    zeros = np.zeros(len(curves), np.float32)
    for mesh in rig.meshes:
        if mesh.target_names:
            per_key = np.stack([curves.weights.get(t, zeros).astype(np.float32) for t in mesh.target_names], axis=1)
            clip.add(mesh_nodes[mesh.name], "weights", per_key.ravel())
    samplers = [g.AnimationSampler(**sampler) for sampler in clip.samplers]
    channels = [
        g.AnimationChannel(sampler=c["sampler"], target=g.AnimationChannelTarget(**c["target"])) for c in clip.channels
    ]
    return g.Animation(name=name, samplers=samplers, channels=channels)


def glb_bytes(curves: Curves, rig: Rig, name: str = "Gaze") -> bytes:
    """A complete .glb file."""
    gltf, blob = build_gltf(curves, rig, name)
    return glb.join(gltf.gltf_to_json(separators=(",", ":"), indent=None).encode("utf-8"), blob)


def gltf_files(curves: Curves, rig: Rig, bin_name: str, name: str = "Gaze") -> tuple[bytes, bytes]:
    """The .gltf JSON (pointing at ``bin_name``) and the .bin buffer bytes."""
    gltf, blob = build_gltf(curves, rig, name)
    gltf.buffers[0].uri = bin_name
    document = json.loads(gltf.to_json())
    return (json.dumps(document, indent=1, sort_keys=False) + "\n").encode("utf-8"), blob
