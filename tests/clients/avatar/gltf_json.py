"""Reading and writing the exported file's glTF JSON (a GLB's chunks kept byte for byte), finding its nodes and
meshes, and its nodes' world matrices."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from gazeexport.formats import glb


def read_gltf(path: Path) -> tuple[dict, tuple[bytes, bytes] | None]:
    """The JSON of a .glb/.vrm/.gltf, and of a GLB its BIN chunk and the raw chunks after it (None for a .gltf)."""
    data = path.read_bytes()
    if data[:4] != glb.MAGIC:
        return json.loads(data), None
    text, bin_chunk, extra = glb.split(data)
    return json.loads(text), (bin_chunk, extra)


def write_gltf(path: Path, document: dict, rest: tuple[bytes, bytes] | None) -> None:
    """Rewrite the JSON (chunk), keeping the BIN chunk bytes as they are."""
    text = json.dumps(document, separators=(",", ":"), ensure_ascii=False).encode()
    if rest is None:
        path.write_bytes(text)
        return
    path.write_bytes(glb.join(text, *rest))


def node_index(document: dict, name: str) -> int:
    return next(i for i, node in enumerate(document["nodes"]) if node.get("name") == name)


def mesh_node(document: dict, mesh_name: str) -> tuple[int, int]:
    mesh = next(i for i, m in enumerate(document["meshes"]) if m.get("name") == mesh_name)
    return next(i for i, n in enumerate(document["nodes"]) if n.get("mesh") == mesh), mesh


def quaternion_matrix(q) -> np.ndarray:
    """3x3 rotation matrix of a unit quaternion (x, y, z, w); written apart from gazeexport.core.rotation on
    purpose, so the ground truth shares no code with what it checks."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def world_matrices(document: dict) -> dict[int, np.ndarray]:
    parents = {c: i for i, n in enumerate(document["nodes"]) for c in n.get("children", [])}
    cache: dict[int, np.ndarray] = {}

    def world(i: int) -> np.ndarray:
        if i not in cache:
            node = document["nodes"][i]
            local = np.eye(4)
            if "matrix" in node:
                local = np.array(node["matrix"]).reshape(4, 4).T
            else:
                local[:3, :3] = quaternion_matrix(node.get("rotation", [0, 0, 0, 1])) * node.get("scale", [1, 1, 1])
                local[:3, 3] = node.get("translation", [0, 0, 0])
            cache[i] = (world(parents[i]) @ local) if i in parents else local
        return cache[i]

    return {i: world(i) for i in range(len(document["nodes"]))}
