"""Motion: Behaviour + Character -> Curves, the gaze on the user's own joints and targets.

Both eyes converge on one point ``focus_m`` ahead (the behaviour's own distances where it has them;
gazeexport.core.gaze), in the character's
frame (gazeexport.retarget.mapping). Each eye's yaw (+ toward the character's left) and pitch
(+ up) are mapped through the character's ranges, per direction: outward is the character's
left for the left eye and its right for the right eye.

- Bones: the eye turns by the Fick rotation F (yaw, then pitch, no roll) in the character's
  frame C, about its rest pose: world delta D = C F C^T, local rotation
  q = P^-1 D P q_rest, with P the parent's rest world rotation and q_rest the joint's rest
  local rotation. So joints resting in any orientation (gaze along local +Y, rotated heads)
  turn the right way, and the animation is relative to the rest pose.
- Morphs (ARKit): eyeLookOut/In/Up/Down{Side} weights that put the pupil on the gaze ray
  given how linear blend shapes move it (``look_weights``).
- Expressions (VRM lookAt type expression): lookLeft/Right/Up/Down from the shared
  (cyclopean) gaze, as VRM's lookAt does (horizontal both ways through the outward map).
- Blinks: the lid closure (gazeexport.core.blink) times each bind's weight.
- The head (a behaviour that turns it, ``--head``): the character's head joint (mapping.head)
  turns by the Fick rotation of the head's yaw and pitch, as an eye joint does. The eyes are its
  descendants and their gaze is relative to the head, so their local rotations need no change.
A morph target driven by several channels takes the largest value; targets not driven keep
their rest weights for the clip.
"""

from __future__ import annotations

import numpy as np

from gazeexport.core.curves import Curves
from gazeexport.core.errors import InputError
from gazeexport.core.gaze import (
    angles_to_directions,
    continuous_sign,
    converge,
    directions_to_angles,
    look_rotations,
)
from gazeexport.core.rotation import matrix_quaternion, multiply

from ..animation.animate import Behaviour
from .mapping import Character, GazeBy
from .mapping.scene import Scene


def check_head_joint(character: Character) -> None:
    """InputError (one line, with what to do) when a turning head is asked of a character with no head joint."""
    if character.head is None:
        raise InputError(
            f"a turning head (--head, or a track's head columns) needs a head joint: {character.head_problem}"
        )


def _mapped(angle: np.ndarray, positive: tuple[float, float], negative: tuple[float, float]) -> np.ndarray:
    """Signed angle through the range map of its direction: min(|a|, in) / in * out."""
    (pin, pout), (nin, nout) = positive, negative
    return np.where(angle >= 0, np.minimum(angle, pin) / pin * pout, -np.minimum(-angle, nin) / nin * nout)


def eye_angles(behaviour: Behaviour, character: Character, focus_m: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """side -> (yaw, pitch) degrees of each eye in the character's frame, converged, before the ranges."""
    frame = character.frame
    midpoint = np.mean(list(character.centres.values()), axis=0)
    local_centres = {side: frame.T @ (centre - midpoint) for side, centre in character.centres.items()}
    directions = converge(behaviour.directions(), local_centres, behaviour.focus(focus_m))
    return {side: directions_to_angles(d) for side, d in directions.items()}


def mapped_angles(
    behaviour: Behaviour, character: Character, focus_m: float
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """side -> (yaw, pitch) of each eye after the ranges: degrees (bones) or signed weights (morphs)."""
    ranges, result = character.ranges, {}
    for side, (yaw, pitch) in eye_angles(behaviour, character, focus_m).items():
        # yaw > 0 turns toward the character's left: outward for the left eye, inward for the right.
        toward_left = (ranges["outward"], ranges["inward"]) if side == "Left" else (ranges["inward"], ranges["outward"])
        result[side] = _mapped(yaw, *toward_left), _mapped(pitch, ranges["up"], ranges["down"])
    return result


def retarget(behaviour: Behaviour, character: Character, scene: Scene, focus_m: float = 1.5) -> Curves:
    """Bake the behaviour onto the character's eye joints and morph targets, and its head joint when the
    behaviour turns the head (InputError when the character has none)."""
    ranges = character.ranges
    channels: dict[str, np.ndarray] = {"eyeBlinkLeft": behaviour.closure, "eyeBlinkRight": behaviour.closure}
    rotations: dict[int, np.ndarray] = {}
    for side, (yaw_out, pitch_out) in mapped_angles(behaviour, character, focus_m).items():
        if character.gaze_by is GazeBy.BONES:
            rotations[character.eyes[side]] = _joint_rotations(
                yaw_out, pitch_out, character, scene, character.eyes[side]
            )
        elif character.gaze_by is GazeBy.MORPHS:
            toward_left, up = look_weights(yaw_out, pitch_out, ranges["outward"][0], ranges["up"][0])
            outward = toward_left if side == "Left" else -toward_left
            channels[f"eyeLookOut{side}"] = np.clip(outward, 0.0, 1.0)
            channels[f"eyeLookIn{side}"] = np.clip(-outward, 0.0, 1.0)
            channels[f"eyeLookUp{side}"] = np.clip(up, 0.0, 1.0)
            channels[f"eyeLookDown{side}"] = np.clip(-up, 0.0, 1.0)
    if behaviour.head_yaw is not None:
        check_head_joint(character)
        rotations[character.head] = _joint_rotations(
            behaviour.head_yaw, behaviour.head_pitch, character, scene, character.head
        )
    if character.gaze_by is GazeBy.EXPRESSIONS:
        # VRM's lookAt: one gaze for both eyes; expressions use the outward map both ways (as the VRM runtimes do).
        yaw = _mapped(behaviour.yaw, ranges["outward"], ranges["outward"])
        pitch = _mapped(behaviour.pitch, ranges["up"], ranges["down"])
        channels.update(
            lookLeft=np.clip(yaw, 0, None),
            lookRight=np.clip(-yaw, 0, None),
            lookUp=np.clip(pitch, 0, None),
            lookDown=np.clip(-pitch, 0, None),
        )
    weights: dict[int, np.ndarray] = {}
    driven: set[tuple[int, int]] = set()
    for drive in character.morphs:
        if drive.node not in weights:
            weights[drive.node] = np.tile(rest_weights(scene.nodes[drive.node]), (len(behaviour.times), 1))
        value = np.clip(channels[drive.channel] * drive.weight, 0.0, 1.0)
        column = weights[drive.node][:, drive.target]
        weights[drive.node][:, drive.target] = (
            np.maximum(column, value) if (drive.node, drive.target) in driven else value
        )
        driven.add((drive.node, drive.target))
    return Curves(behaviour.fps, behaviour.times, rotations, weights)


def rest_weights(node) -> np.ndarray:
    """(T,) rest weights of a node's morph targets (0 where the file gives none or a wrong count)."""
    rest = np.asarray(node.weights, dtype=float)
    return rest if rest.shape == (len(node.targets),) else np.zeros(len(node.targets))


def look_weights(
    yaw: np.ndarray, pitch: np.ndarray, horizontal_deg: float, vertical_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Signed weights (+ toward the character's left, + up) of the sideways and vertical look
    shapes that put the pupil on the gaze ray (yaw, pitch degrees), when each shape turns the eye
    by ``horizontal_deg`` / ``vertical_deg`` at weight 1 and shapes blend linearly (vertices move
    on chords, not arcs). With t the gaze direction, h and v the shapes' angles:
    w = t_x / (sin h * d), w_up = t_y / (sin v * d), d = t_z + |t_x| tan(h/2) + |t_y| tan(v/2),
    the solution of rest + w (side shape - rest) + w_up (vertical shape - rest) = lambda t."""
    t = angles_to_directions(yaw, pitch)
    h, v = np.radians(horizontal_deg), np.radians(vertical_deg)
    denominator = t[:, 2] + np.abs(t[:, 0]) * np.tan(h / 2) + np.abs(t[:, 1]) * np.tan(v / 2)
    return t[:, 0] / (np.sin(h) * denominator), t[:, 1] / (np.sin(v) * denominator)


def _joint_rotations(yaw: np.ndarray, pitch: np.ndarray, character: Character, scene: Scene, node: int) -> np.ndarray:
    """(N, 4) local rotations of an eye joint for gaze angles in the character's frame (module docstring)."""
    fick = look_rotations(angles_to_directions(yaw, pitch))
    world = scene.world_matrices()
    parent = scene.nodes[node].parent
    parent_rotation = (
        np.eye(3) if parent is None else world[parent][:3, :3] / np.linalg.norm(world[parent][:3, :3], axis=0)
    )
    q_frame, q_parent = matrix_quaternion(character.frame), matrix_quaternion(parent_rotation)
    inverse = np.array([-1.0, -1.0, -1.0, 1.0])
    delta = multiply(multiply(q_frame, fick), q_frame * inverse)
    local = multiply(
        multiply(q_parent * inverse, delta), multiply(q_parent, np.asarray(scene.nodes[node].rotation, dtype=float))
    )
    return continuous_sign(local / np.linalg.norm(local, axis=1, keepdims=True))
