"""The built-in reference head: a simple, deterministic face made with trimesh and numpy.

The skin, lips and brows come from trimesh, baked into rigs/reference_skin.npz
(rigs.reference_skin); lids and eyeballs are built here with numpy.

Layout (metres, glTF space: +Y up, faces +Z, +X is the character's left):
- joint ``Head`` at the neck pivot (origin); joints ``LeftEye`` / ``RightEye`` at the
  eyeball centres, rest rotation identity, so an eye looks along its local +Z.
- mesh ``Head``: skull, neck, nose, ears (skin), lips, brows; skinned to ``Head``.
- mesh ``Eyelids``: upper and lower lid shells around each eye, skinned to ``Head``;
  targets ``eyeBlink*`` (lids meet) and ``eyeLookUp*`` / ``eyeLookDown*`` (lids follow an eye
  pitch of ``LOOK_PITCH_DEG``).
- mesh ``Eyes``: sclera, iris and pupil of each eye, skinned to its eye joint; targets
  ``pupilDilate*`` take the pupil from ``PUPIL_MM[0]`` (weight 0) to ``PUPIL_MM[1]`` (weight 1)
  in diameter, linearly.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.rig import Joint, Material, Mesh, Primitive, Rig

from .reference_skin import baked_surfaces

EYE_RADIUS = 0.012
EYE_CENTRES = {"LeftEye": (0.031, 0.125, 0.075), "RightEye": (-0.031, 0.125, 0.075)}
IRIS_RADIUS = 0.006
PUPIL_MM = (1.5, 8.0)  # diameters at weight 0 and 1: the recordings' slow pupil (1.70-5.83 mm) plays unclipped
LOOK_PITCH_DEG = 25.0
"""Eye pitch (up or down) at which an eyeLookUp / eyeLookDown target has weight 1."""

LID_RADIUS = 0.0136  # > EYE_RADIUS so lids stay outside the eyeball while they blend
LID_YAW_DEG = 62.0  # half-width of the eye opening, where the lids meet
UPPER_EDGE_DEG, LOWER_EDGE_DEG = 24.0, -28.0  # lid edges at the middle of the opening
CLOSED_EDGE_FRACTION = 0.7  # where the lids meet, as a fraction of the open lower edge
UPPER_FOLLOW, LOWER_FOLLOW = 0.8, 0.3  # lid edge pitch per degree of eye pitch

SKIN, LIPS, BROWS, SCLERA, IRIS, PUPIL = range(6)
MATERIALS = (
    Material("Skin", (0.80, 0.56, 0.45, 1.0), 0.7),
    Material("Lips", (0.62, 0.28, 0.27, 1.0), 0.6),
    Material("Brows", (0.17, 0.10, 0.06, 1.0), 0.9),
    Material("Sclera", (0.92, 0.91, 0.88, 1.0), 0.3),
    Material("Iris", (0.18, 0.38, 0.55, 1.0), 0.4),
    Material("Pupil", (0.01, 0.01, 0.01, 1.0), 0.2),
)


def build_reference_head() -> Rig:
    """The reference head rig; the same arrays on every call."""
    joints = (
        Joint("Head", None),
        Joint("LeftEye", 0, EYE_CENTRES["LeftEye"]),
        Joint("RightEye", 0, EYE_CENTRES["RightEye"]),
    )
    eyes = [
        (name, joints.index(next(j for j in joints if j.name == name)), np.array(centre))
        for name, centre in EYE_CENTRES.items()
    ]
    surfaces = baked_surfaces()
    head = Mesh(
        "Head",
        tuple(
            _primitive(positions, normals, faces, material, np.zeros(len(positions), int))
            for (positions, normals, faces), material in zip(
                (surfaces[part] for part in ("skin", "lips", "brows")), (SKIN, LIPS, BROWS)
            )
        ),
    )
    eyelids = Mesh("Eyelids", (_eyelids(eyes),))
    eyeballs = Mesh("Eyes", _eyeballs(eyes))
    return Rig("reference", joints, (head, eyelids, eyeballs), MATERIALS, PUPIL_MM, LOOK_PITCH_DEG)


def _primitive(positions, normals, faces, material, joint, targets=None) -> Primitive:
    positions = np.asarray(positions, dtype=np.float32)
    normals = np.asarray(normals, dtype=np.float64)
    normals = (normals / np.linalg.norm(normals, axis=1, keepdims=True)).astype(np.float32)
    faces = _outward(positions, normals, np.asarray(faces))
    targets = {name: np.asarray(delta, dtype=np.float32) for name, delta in (targets or {}).items()}
    return Primitive(positions, normals, faces.astype(np.uint32).ravel(), material, np.asarray(joint), targets)


def _outward(positions, normals, faces) -> np.ndarray:
    """Flip triangles whose winding disagrees with their vertex normals (glTF: CCW is front)."""
    a, b, c = (positions[faces[:, k]] for k in range(3))
    facing = np.einsum("ij,ij->i", np.cross(b - a, c - a), normals[faces].sum(axis=1))
    flipped = faces.copy()
    flipped[facing < 0] = faces[facing < 0][:, ::-1]
    return flipped


def _grid_faces(rows: int, columns: int) -> np.ndarray:
    """Two triangles per cell of a rows x columns vertex grid (row-major)."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(columns - 1), indexing="ij")
    v = (r * columns + c).ravel()
    return np.concatenate([np.stack([v, v + 1, v + columns], 1), np.stack([v + 1, v + columns + 1, v + columns], 1)])


def _sphere_points(pitch_deg, yaw_deg, radius) -> np.ndarray:
    """Points on a sphere around the origin; yaw 0, pitch 0 is +Z, +pitch is up, +yaw is +X."""
    pitch, yaw = np.radians(pitch_deg), np.radians(yaw_deg)
    return radius * np.stack([np.sin(yaw) * np.cos(pitch), np.sin(pitch), np.cos(yaw) * np.cos(pitch)], -1)


def _lid_grid(edge_deg, end_deg, rows) -> np.ndarray:
    """Pitch of each vertex row of a lid, from its edge (row 0) to its fixed end."""
    return edge_deg[None, :] + np.linspace(0.0, 1.0, rows)[:, None] * (end_deg - edge_deg[None, :])


def _eyelids(eyes) -> Primitive:
    """Upper and lower lid shells of both eyes with blink and look targets."""
    rows, columns = 10, 33
    yaw = np.linspace(-LID_YAW_DEG, LID_YAW_DEG, columns)
    shape = 1.0 - (yaw / LID_YAW_DEG) ** 2
    upper_edge, lower_edge = UPPER_EDGE_DEG * shape, LOWER_EDGE_DEG * shape
    closed_edge = CLOSED_EDGE_FRACTION * lower_edge
    lids = (  # (open edge, fixed end, edge pitch per degree of eye pitch)
        (upper_edge, 85.0, UPPER_FOLLOW),
        (lower_edge, -80.0, LOWER_FOLLOW),
    )
    sides = [eye_name.removesuffix("Eye") for eye_name, _, _ in eyes]
    names = [f"{kind}{side}" for kind in ("eyeBlink", "eyeLookUp", "eyeLookDown") for side in sides]
    positions, normals, faces, targets = [], [], [], {name: [] for name in names}
    for (_, _, centre), side in zip(eyes, sides):
        for edge, end, follow in lids:
            moved_edges = {
                "eyeBlink": closed_edge,
                "eyeLookUp": np.minimum(edge + follow * LOOK_PITCH_DEG, 80.0),
                "eyeLookDown": edge - follow * LOOK_PITCH_DEG,
            }
            rest = _sphere_points(_lid_grid(edge, end, rows), yaw[None, :], LID_RADIUS).reshape(-1, 3)
            faces.append(_grid_faces(rows, columns) + sum(len(p) for p in positions))
            positions.append(rest + centre)
            normals.append(rest)
            for kind, moved in moved_edges.items():
                for target_side in sides:
                    delta = np.zeros_like(rest)
                    if target_side == side:
                        delta = (
                            _sphere_points(_lid_grid(moved, end, rows), yaw[None, :], LID_RADIUS).reshape(-1, 3) - rest
                        )
                    targets[f"{kind}{target_side}"].append(delta)
    count = sum(len(p) for p in positions)
    return _primitive(
        np.concatenate(positions),
        np.concatenate(normals),
        np.concatenate(faces),
        SKIN,
        np.zeros(count, int),
        {name: np.concatenate(parts) for name, parts in targets.items()},
    )


def _eyeballs(eyes) -> tuple[Primitive, ...]:
    """Sclera (a sphere open at the front), flat iris ring and pupil disc of each eye."""
    iris_depth = np.sqrt(EYE_RADIUS**2 - IRIS_RADIUS**2)
    iris_cut_deg = np.degrees(np.arcsin(IRIS_RADIUS / EYE_RADIUS))
    pupil_radii = np.array(PUPIL_MM) / 2000.0
    rings, segments = 6, 48
    angle = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    circle = np.stack([np.cos(angle), np.sin(angle), np.zeros(segments)], -1)

    def disc(inner, outer, depth):
        """Rings from radius inner to outer (a centre vertex when inner is 0) in plane z = depth."""
        radii = np.linspace(inner, outer, rings)
        points = (radii[:, None, None] * circle[None]).reshape(-1, 3) + (0.0, 0.0, depth)
        return points, _grid_faces_closed(rings, segments)

    primitives = {SCLERA: [], IRIS: [], PUPIL: []}
    for eye_name, joint, _ in eyes:
        # Sclera: polar angle from +Z between the iris cut and the back pole.
        polar = np.linspace(iris_cut_deg, 180.0, 24)
        theta, phi = np.radians(polar)[:, None], angle[None, :]
        unit = np.stack(
            [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta) + 0 * phi], -1
        ).reshape(-1, 3)
        primitives[SCLERA].append((unit * EYE_RADIUS, unit, _grid_faces_closed(len(polar), segments), joint, None))
        iris, iris_faces = disc(pupil_radii[0], IRIS_RADIUS, iris_depth)
        dilated_iris, _ = disc(pupil_radii[1], IRIS_RADIUS, iris_depth)
        primitives[IRIS].append(
            (iris, np.tile((0, 0, 1.0), (len(iris), 1)), iris_faces, joint, (eye_name, dilated_iris - iris))
        )
        pupil, pupil_faces = disc(0.0, pupil_radii[0], iris_depth + 0.00005)
        dilated_pupil, _ = disc(0.0, pupil_radii[1], iris_depth + 0.00005)
        primitives[PUPIL].append(
            (pupil, np.tile((0, 0, 1.0), (len(pupil), 1)), pupil_faces, joint, (eye_name, dilated_pupil - pupil))
        )

    result = []
    for material, parts in primitives.items():
        positions, normals, faces, joints, targets, start = [], [], [], [], {}, 0
        for local, normal, part_faces, joint, target in parts:
            eye_name = next(name for name, index, _ in eyes if index == joint)
            centre = next(c for _, index, c in eyes if index == joint)
            positions.append(local + centre)
            normals.append(normal)
            faces.append(part_faces + start)
            joints.append(np.full(len(local), joint))
            for name, side in (("pupilDilateLeft", "LeftEye"), ("pupilDilateRight", "RightEye")):
                moves = target is not None and target[0] == side == eye_name
                targets.setdefault(name, []).append(target[1] if moves else np.zeros_like(local))
            start += len(local)
        result.append(
            _primitive(
                np.concatenate(positions),
                np.concatenate(normals),
                np.concatenate(faces),
                material,
                np.concatenate(joints),
                {name: np.concatenate(parts) for name, parts in targets.items()},
            )
        )
    return tuple(result)


def _grid_faces_closed(rows: int, columns: int) -> np.ndarray:
    """Like _grid_faces, with each row closed into a loop (last column joins the first)."""
    r, c = np.meshgrid(np.arange(rows - 1), np.arange(columns), indexing="ij")
    v = (r * columns + c).ravel()
    right = (r * columns + (c + 1) % columns).ravel()
    return np.concatenate([np.stack([v, right, v + columns], 1), np.stack([right, right + columns, v + columns], 1)])
