"""The reference head's skin, lips and brows: made with trimesh, shipped baked.

trimesh (and the networkx it imports) takes about 0.25 s to import, most of what a short
`gazeexport sample` spends, so the three skinned surfaces are built once with trimesh and
stored in ``reference_skin.npz`` (positions, area-weighted vertex normals and triangles of
each, float64 and int64, read with ``allow_pickle=False``). ``python -m rigs.reference_skin``
rebuilds the file; tests/rigs/test_rig.py checks that it still equals what trimesh builds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

BAKED = Path(__file__).with_name("reference_skin.npz")
PARTS = ("skin", "lips", "brows")


def build_surfaces() -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """part -> (positions (N, 3) m, vertex normals (N, 3) unnormalised, triangles (M, 3)), with trimesh."""
    import trimesh

    def ellipsoid(radii, centre, count=3) -> trimesh.Trimesh:
        sphere = trimesh.creation.icosphere(subdivisions=count)
        sphere.apply_scale(radii)
        sphere.apply_translation(centre)
        return sphere

    neck = trimesh.creation.cylinder(radius=0.045, height=0.1, sections=32)
    neck.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    neck.apply_translation((0.0, -0.01, -0.012))
    parts = {
        "skin": [
            ellipsoid((0.075, 0.105, 0.09), (0.0, 0.10, 0.0), 4),
            neck,
            ellipsoid((0.011, 0.022, 0.016), (0.0, 0.098, 0.087)),
            *[ellipsoid((0.008, 0.024, 0.014), (s * 0.074, 0.108, -0.004)) for s in (1, -1)],
        ],
        "lips": [ellipsoid((0.021, 0.0055, 0.009), (0.0, 0.058, 0.080))],
        "brows": [ellipsoid((0.015, 0.0028, 0.005), (s * 0.032, 0.150, 0.083)) for s in (1, -1)],
    }
    surfaces = {}
    for name, meshes in parts.items():
        merged = trimesh.util.concatenate(meshes)
        normals = np.zeros_like(merged.vertices)
        for corner in range(3):  # area-weighted face normals summed at each vertex
            np.add.at(normals, merged.faces[:, corner], merged.face_normals * merged.area_faces[:, None])
        surfaces[name] = (np.asarray(merged.vertices, np.float64), normals, np.asarray(merged.faces, np.int64))
    return surfaces


def baked_surfaces() -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The shipped surfaces, the same arrays build_surfaces() returns."""
    with np.load(BAKED, allow_pickle=False) as stored:
        return {name: tuple(stored[f"{name}_{key}"] for key in ("positions", "normals", "faces")) for name in PARTS}


def bake() -> None:
    """Write reference_skin.npz from trimesh."""
    arrays = {
        f"{name}_{key}": value
        for name, surface in build_surfaces().items()
        for key, value in zip(("positions", "normals", "faces"), surface)
    }
    np.savez_compressed(BAKED, **arrays)


if __name__ == "__main__":
    bake()
    print(f"wrote {BAKED}")
