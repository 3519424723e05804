"""The reference head: deterministic, well-formed, and its morph targets do what they say."""

import numpy as np
import pytest

from rigs import load_rig
from rigs.reference_head import EYE_RADIUS, PUPIL_MM


@pytest.fixture(scope="module")
def rig():
    return load_rig("reference")


def mesh(rig, name):
    return next(m for m in rig.meshes if m.name == name)


def test_rig_is_deterministic(rig):
    again = load_rig("reference")
    for a, b in zip(rig.meshes, again.meshes):
        for pa, pb in zip(a.primitives, b.primitives):
            np.testing.assert_array_equal(pa.positions, pb.positions)
            np.testing.assert_array_equal(pa.indices, pb.indices)


def test_shared_rig_is_built_once_read_only_and_equal_to_a_fresh_one(rig):
    from rigs import shared_rig

    shared = shared_rig("reference")
    assert shared_rig("reference") is shared
    for a, b in zip(rig.meshes, shared.meshes):
        for pa, pb in zip(a.primitives, b.primitives):
            np.testing.assert_array_equal(pa.positions, pb.positions)
            assert not pb.positions.flags.writeable and not pb.indices.flags.writeable
            assert all(not offsets.flags.writeable for offsets in pb.targets.values())
    with pytest.raises(ValueError):
        shared.meshes[0].primitives[0].positions[0] = 0.0


def test_structure(rig):
    assert [j.name for j in rig.joints] == ["Head", "LeftEye", "RightEye"]
    assert rig.joint_position("LeftEye")[0] > 0 > rig.joint_position("RightEye")[0]  # +X is the character's left
    assert set(rig.target_names) == {
        f"{kind}{side}"
        for kind in ("eyeBlink", "eyeLookUp", "eyeLookDown", "pupilDilate")
        for side in ("Left", "Right")
    }
    for m in rig.meshes:
        for p in m.primitives:
            assert tuple(p.targets) == m.target_names
            np.testing.assert_allclose(np.linalg.norm(p.normals, axis=1), 1.0, atol=1e-6)
            assert p.indices.max() < len(p.positions)


def pupil_diameters_mm(rig, side, weight):
    eyes = mesh(rig, "Eyes")
    pupil = next(p for p in eyes.primitives if rig.materials[p.material].name == "Pupil")
    joint = rig.joint_index(f"{side}Eye")
    points = (pupil.positions + weight * pupil.targets[f"pupilDilate{side}"])[pupil.joint == joint]
    centre = rig.joint_position(f"{side}Eye")
    return 2000 * np.linalg.norm((points - centre)[:, :2], axis=1).max()


def test_pupil_dilation_spans_the_documented_range(rig):
    for side in ("Left", "Right"):
        assert pupil_diameters_mm(rig, side, 0.0) == pytest.approx(PUPIL_MM[0], abs=1e-3)
        assert pupil_diameters_mm(rig, side, 0.5) == pytest.approx(np.mean(PUPIL_MM), abs=1e-3)
        assert pupil_diameters_mm(rig, side, 1.0) == pytest.approx(PUPIL_MM[1], abs=1e-3)


def ray_hits(origin, directions, triangles):
    """Which rays from origin hit any triangle (Moller-Trumbore)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    e1, e2 = b - a, c - a
    p = np.cross(directions[:, None], e2[None])
    det = np.einsum("rtk,tk->rt", p, e1)
    inverse = 1.0 / np.where(np.abs(det) < 1e-15, np.inf, det)
    s = origin - a
    u = np.einsum("rtk,tk->rt", p, s) * inverse
    q = np.cross(s, e1)
    v = np.einsum("rk,tk->rt", directions, q) * inverse
    t = np.einsum("tk,tk->t", e2, q)[None] * inverse
    return np.any((u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0), axis=1)


def lid_triangles(rig, weights):
    lids = mesh(rig, "Eyelids").primitives[0]
    positions = lids.positions + sum(w * lids.targets[name] for name, w in weights.items())
    return positions[lids.indices.reshape(-1, 3)]


def test_blink_closes_the_lids_over_the_whole_iris(rig):
    centre = rig.joint_position("LeftEye")
    angle = np.radians(np.linspace(0, 360, 24, endpoint=False))
    cone = np.radians(28.0)  # just inside the iris rim
    rays = np.stack([np.sin(cone) * np.cos(angle), np.sin(cone) * np.sin(angle), np.full(24, np.cos(cone))], 1)
    rays = np.vstack([rays, [0, 0, 1]])
    assert not ray_hits(centre, rays[-1:], lid_triangles(rig, {}))[0]  # open: the pupil is seen
    assert ray_hits(centre, rays, lid_triangles(rig, {"eyeBlinkLeft": 1.0})).all()
    assert not ray_hits(centre, rays[-1:], lid_triangles(rig, {"eyeBlinkRight": 1.0}))[0]  # the other eye's blink


@pytest.mark.parametrize(
    "weights", [{"eyeBlinkLeft": w} for w in np.linspace(0, 1, 11)] + [{"eyeLookDownLeft": 1.0}, {"eyeLookUpLeft": 1.0}]
)
def test_lids_stay_outside_the_eyeball(rig, weights):
    corners = lid_triangles(rig, weights).reshape(-1, 3)
    distance = np.linalg.norm(corners - rig.joint_position("LeftEye"), axis=1)
    distance_right = np.linalg.norm(corners - rig.joint_position("RightEye"), axis=1)
    assert np.minimum(distance, distance_right).min() > EYE_RADIUS


def test_baked_skin_is_what_trimesh_builds():
    from rigs.reference_skin import baked_surfaces, build_surfaces

    built, baked = build_surfaces(), baked_surfaces()
    assert set(built) == set(baked) == {"skin", "lips", "brows"}
    for part, arrays in built.items():
        for made, shipped in zip(arrays, baked[part]):
            assert made.dtype == shipped.dtype
            np.testing.assert_array_equal(made, shipped)  # else: python -m rigs.reference_skin
