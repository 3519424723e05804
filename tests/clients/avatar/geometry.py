"""The test avatars' geometry in character coordinates (left, forward, up), metres: the head skin, eyeballs and
body as Parts, shape-key deltas, and the turn to Blender's and glTF's axes. numpy only."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .families import Family

EYE_RADIUS = 0.012

EYE_CENTRE = np.array([0.032, 0.066, 1.66])  # the left eye, character coordinates (left, forward, up)
PUPIL_DEG, IRIS_DEG = 30.0, 45.0  # polar angle of the pupil and iris edges on the eyeball

LOOK_DEG = {"In": 30.0, "Out": 30.0, "Up": 25.0, "Down": 25.0}  # eye turn at weight 1 of eyeLook*
BONE_HEIGHTS = {"hips": (1.00, 1.10), "spine": (1.10, 1.45), "neck": (1.45, 1.55), "head": (1.55, 1.75)}

SIDES = ("left", "right")


@dataclass
class Part:
    """Vertices (N, 3) in character coordinates, polygons, per-corner UVs or None, a material per polygon."""

    verts: np.ndarray
    faces: list[tuple[int, ...]]
    materials: list[str]
    uvs: list[list[tuple[float, float]]] | None = None
    groups: dict[str, np.ndarray] = field(default_factory=dict)  # bone name -> weight per vertex
    tag: str = ""


def frame_for(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An orthonormal (a, b, axis) with a x b = axis."""
    axis = axis / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = np.cross(helper, axis)
    a /= np.linalg.norm(a)
    return a, np.cross(axis, a), axis


def uv_sphere(centre, radii, pole, segments: int, rings: int) -> tuple[np.ndarray, list, list, np.ndarray]:
    """A UV sphere around the pole axis: (verts, faces, per-corner uvs, polar angle of each face's far edge).

    Faces wind counter-clockwise seen from outside; the vertex set is symmetric about the centre.
    """
    a, b, p = frame_for(np.asarray(pole, float))
    radii = np.asarray(radii, float)
    theta = np.pi * np.arange(1, rings) / rings
    phi = 2 * np.pi * np.arange(segments) / segments
    ring = (
        np.sin(theta)[:, None, None] * (np.cos(phi)[None, :, None] * a + np.sin(phi)[None, :, None] * b)
        + np.cos(theta)[:, None, None] * p
    )
    unit = np.concatenate([p[None], ring.reshape(-1, 3), -p[None]])
    verts = np.asarray(centre, float) + unit * radii
    top, bottom = 0, len(unit) - 1

    def index(r, s):
        return 1 + r * segments + s % segments

    faces, uvs, edge = [], [], []
    for s in range(segments):
        u0, u1 = s / segments, (s + 1) / segments
        faces.append((top, index(0, s), index(0, s + 1)))
        uvs.append([((u0 + u1) / 2, 1.0), (u0, 1 - 1 / rings), (u1, 1 - 1 / rings)])
        edge.append(theta[0])
    for r in range(rings - 2):
        for s in range(segments):
            u0, u1, v0, v1 = s / segments, (s + 1) / segments, 1 - (r + 1) / rings, 1 - (r + 2) / rings
            faces.append((index(r, s), index(r + 1, s), index(r + 1, s + 1), index(r, s + 1)))
            uvs.append([(u0, v0), (u0, v1), (u1, v1), (u1, v0)])
            edge.append(theta[r + 1])
    for s in range(segments):
        u0, u1 = s / segments, (s + 1) / segments
        faces.append((index(rings - 2, s), bottom, index(rings - 2, s + 1)))
        uvs.append([(u0, 1 / rings), ((u0 + u1) / 2, 0.0), (u1, 1 / rings)])
        edge.append(np.pi)
    # wind outward: flip a face whose normal points at the centre
    for i, face in enumerate(faces):
        q = verts[list(face)]
        normal = np.cross(q[1] - q[0], q[2] - q[0])
        if normal @ (q.mean(axis=0) - centre) < 0:
            faces[i], uvs[i] = face[::-1], uvs[i][::-1]
    return verts, faces, uvs, np.degrees(np.array(edge))


def eye_centre(side: str) -> np.ndarray:
    return EYE_CENTRE * ([1, 1, 1] if side == "left" else [-1, 1, 1])


def eyeball(side: str, groups_bone: str) -> Part:
    verts, faces, _, edge = uv_sphere(eye_centre(side), [EYE_RADIUS] * 3, (0, 1, 0), 16, 12)
    pupil = "PupilLeft" if side == "left" else "PupilRight"
    materials = [pupil if e <= PUPIL_DEG + 1e-6 else "Iris" if e <= IRIS_DEG + 1e-6 else "Sclera" for e in edge]
    return Part(verts, faces, materials, None, {groups_bone: np.ones(len(verts))}, tag=f"eye_{side}")


def head_skin(bones: dict) -> Part:
    verts, faces, uvs, _ = uv_sphere((0.0, -0.025, 1.65), (0.08, 0.09, 0.11), (0, 0, 1), 24, 16)
    up = verts[:, 2]
    neck_weight = np.clip((1.58 - up) / 0.06, 0, 1)
    groups = {bones["head"]: 1 - neck_weight, bones["neck"]: neck_weight}
    return Part(verts, faces, ["Skin"] * len(faces), uvs, groups, tag="skin")


def body(bones: dict) -> Part:
    verts, faces, uvs, _ = uv_sphere((0.0, -0.02, 1.22), (0.17, 0.11, 0.27), (0, 0, 1), 16, 10)
    up = verts[:, 2]
    hips = np.clip((1.12 - up) / 0.1, 0, 1)
    neck = np.clip((up - 1.40) / 0.08, 0, 1)
    groups = {bones["hips"]: hips, bones["neck"]: neck, bones["spine"]: 1 - hips - neck}
    return Part(verts, faces, ["Cloth"] * len(faces), uvs, groups, tag="body")


def rotate(points: np.ndarray, centre: np.ndarray, axis: np.ndarray, degrees: float) -> np.ndarray:
    """Rodrigues: turn points about centre, right-handed about axis."""
    k = axis / np.linalg.norm(axis)
    t = math.radians(degrees)
    v = points - centre
    return centre + v * math.cos(t) + np.cross(k, v) * math.sin(t) + np.outer(v @ k, k) * (1 - math.cos(t))


FORWARD, LEFT, UP = np.eye(3)[[1, 0, 2]]


def look_rotation(name: str) -> tuple[str, np.ndarray, float] | None:
    """For eyeLook{Up,Down,In,Out}{Left,Right}: (side, axis, degrees) turning that eye's forward as named."""
    for direction in LOOK_DEG:
        for suffix, side in (("Left", "left"), ("Right", "right")):
            if name == f"eyeLook{direction}{suffix}":
                nose = -LEFT if side == "left" else LEFT  # In: toward the nose
                toward = {"Up": UP, "Down": -UP, "In": nose, "Out": -nose}[direction]
                return side, np.cross(FORWARD, toward), LOOK_DEG[direction]
    return None


def region_delta(verts: np.ndarray, centre, radius: float, move) -> np.ndarray:
    """Displacement of the vertices within radius of centre, fading out linearly."""
    weight = np.clip(1 - np.linalg.norm(verts - np.asarray(centre), axis=1) / radius, 0, 1)
    return weight[:, None] * np.asarray(move, float)


def key_delta(name: str, skin: np.ndarray) -> np.ndarray:
    """A plausible small displacement of the skin for a named shape key (never zero)."""
    lower = name.lower()
    eye_l, eye_r = eye_centre("left") + [0, 0.01, 0], eye_centre("right") + [0, 0.01, 0]
    if lower.endswith(("left", "_l", ".l")) or "close_l" in lower:
        sides = [eye_l]
    elif lower.endswith(("right", "_r", ".r")) or "close_r" in lower:
        sides = [eye_r]
    else:
        sides = [eye_l, eye_r]
    if "blink" in lower or "close" in lower or "squint" in lower:
        return sum(region_delta(skin, c, 0.035, (0, 0.002, -0.006)) for c in sides)
    if "look" in lower or "wide" in lower or "joy" in lower:
        return sum(region_delta(skin, c, 0.035, (0, 0.001, 0.003)) for c in sides)
    if "brow" in lower:
        return sum(region_delta(skin, c + [0, 0, 0.03], 0.03, (0, 0, 0.004)) for c in sides)
    if "nose" in lower or "cheek" in lower:
        return sum(region_delta(skin, c + [0, 0, -0.03], 0.03, (0, 0.003, 0.002)) for c in sides)
    return region_delta(skin, (0.0, 0.065, 1.58), 0.05, (0, 0.002, -0.008))  # mouth, jaw, tongue, anything else


def to_blender(points: np.ndarray, family: Family) -> np.ndarray:
    """Character (left, forward, up) -> Blender world: facing -Y (or +Y when facing -Z in glTF)."""
    points = np.atleast_2d(points)
    s = family.facing
    return np.stack([s * points[:, 0], -s * points[:, 1], points[:, 2]], axis=1)


def to_gltf(points: np.ndarray, family: Family) -> np.ndarray:
    """Character coordinates -> glTF (Blender's Y-up export: (bx, by, bz) -> (bx, bz, -by))."""
    b = to_blender(points, family)
    return np.stack([b[:, 0], b[:, 2], -b[:, 1]], axis=1)


def eye_look_delta(name: str, verts: np.ndarray, tags: np.ndarray) -> np.ndarray | None:
    look = look_rotation(name)
    if look is None:
        return None
    side, axis, degrees = look
    mask = tags == f"eye_{side}"
    delta = np.zeros_like(verts)
    delta[mask] = rotate(verts[mask], eye_centre(side), axis, degrees) - verts[mask]
    return delta
