"""The test avatars: one character of each rig family, built by Blender (tests/clients/build_avatar.py),
with the ground truth the builder writes beside it, and the options each family is exported with."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from .glb_files import read_glb
from .tools import CLIENTS, REPO, require

AVATAR_BUILDER = CLIENTS / "build_avatar.py"
AVATAR_FAMILIES = {
    "readyplayerme": "glb",
    "vrm1": "vrm",
    "vrm0": "vrm",
    "arkit": "glb",
    "mixamo": "glb",
    "generic": "glb",
    "custom": "glb",
    "noeyes": "glb",
    "skinned_eyes": "glb",
}
"""The families tests/clients/build_avatar.py builds, and the extension each is written with."""

FAMILY = {
    "readyplayerme": "Ready Player Me",
    "vrm1": "VRM 1.0",
    "vrm0": "VRM 0.x",
    "arkit": "ARKit blendshapes",
    "mixamo": "Mixamo / Adobe Fuse",
    "generic": "generic (name patterns)",
    "custom": "generic (name patterns)",
}
"""The families whose eyes can be turned, and the profile each must be mapped with."""
MAPS = {"custom": ["LeftEye=Bone_017", "RightEye=Bone_018", "eyeBlinkLeft=Close_Both", "eyeBlinkRight=Close_Both"]}
"""The ``--map`` items a family needs (no profile knows the custom rig's names)."""


def maps_for(family: str) -> dict[str, str]:
    """The family's ``--map`` items as load_avatar's ``maps``: channel -> node or target name."""
    return dict(item.split("=") for item in MAPS.get(family, []))


def map_options(family: str) -> list[str]:
    """The family's ``--map`` items as command-line arguments."""
    return [arg for item in MAPS.get(family, []) for arg in ("--map", item)]


def build_avatar(family: str, path: Path) -> Path:
    """Build one avatar with Blender (tests/clients/build_avatar.py); its truth is beside it, path + '.truth.json'."""
    result = subprocess.run(
        [sys.executable, str(AVATAR_BUILDER), family, str(path)], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, f"building {family} failed:\n{result.stderr[-3000:]}"
    return path


def truth_of(path: Path) -> dict:
    """The ground truth build_avatar.py wrote beside the avatar at ``path`` (see its truth())."""
    return json.loads(Path(f"{path}.truth.json").read_text())


def angle_deg(a, b) -> float:
    """The angle between two vectors, in degrees."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))


GLTFPACK = REPO / "node_modules" / "gltfpack" / "cli.js"
DRACO_EXPORT = """
import sys, bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=sys.argv[-2])
bpy.ops.export_scene.gltf(filepath=sys.argv[-1], export_format="GLB", export_draco_mesh_compression_enable=True,
                          export_morph=True, export_animations=False)
"""


def gltfpacked(source: Path, target: Path, *options: str) -> dict:
    """``source`` compressed by gltfpack -cc (EXT_meshopt_compression, quantized) and ``options`` (``-km``
    keeps the named materials, so the two pupils stay apart); the new document."""
    require(bool(shutil.which("node")) and GLTFPACK.exists(), "node and the npm package gltfpack (npm ci)")
    run = subprocess.run(
        ["node", str(GLTFPACK), "-i", str(source), "-o", str(target), "-cc", *options], capture_output=True
    )
    assert run.returncode == 0, run.stderr.decode(errors="replace")
    document, _ = read_glb(target)
    assert "EXT_meshopt_compression" in document["extensionsRequired"]
    assert any("EXT_meshopt_compression" in view.get("extensions", {}) for view in document["bufferViews"])
    return document


def draco_compressed(source: Path, target: Path) -> dict:
    """``source`` imported into Blender and exported with Draco mesh compression (its own animations left
    out), as a Blender user compresses a character; the new document."""
    command = [sys.executable, "-c", DRACO_EXPORT, str(source), str(target)]
    run = subprocess.run(command, capture_output=True, timeout=300)
    assert run.returncode == 0 and target.exists(), run.stderr.decode(errors="replace")[-2000:]
    document, _ = read_glb(target)
    assert "KHR_draco_mesh_compression" in document["extensionsRequired"]
    return document
