"""The test avatar families: how each one's avatar is named and put together (Family), one entry per family in
FAMILIES, with the bone and shape-key names they share."""

from __future__ import annotations

from dataclasses import dataclass

ARKIT_52 = [
    "eyeBlinkLeft",
    "eyeLookDownLeft",
    "eyeLookInLeft",
    "eyeLookOutLeft",
    "eyeLookUpLeft",
    "eyeSquintLeft",
    "eyeWideLeft",
    "eyeBlinkRight",
    "eyeLookDownRight",
    "eyeLookInRight",
    "eyeLookOutRight",
    "eyeLookUpRight",
    "eyeSquintRight",
    "eyeWideRight",
    "jawForward",
    "jawLeft",
    "jawRight",
    "jawOpen",
    "mouthClose",
    "mouthFunnel",
    "mouthPucker",
    "mouthLeft",
    "mouthRight",
    "mouthSmileLeft",
    "mouthSmileRight",
    "mouthFrownLeft",
    "mouthFrownRight",
    "mouthDimpleLeft",
    "mouthDimpleRight",
    "mouthStretchLeft",
    "mouthStretchRight",
    "mouthRollLower",
    "mouthRollUpper",
    "mouthShrugLower",
    "mouthShrugUpper",
    "mouthPressLeft",
    "mouthPressRight",
    "mouthLowerDownLeft",
    "mouthLowerDownRight",
    "mouthUpperUpLeft",
    "mouthUpperUpRight",
    "browDownLeft",
    "browDownRight",
    "browInnerUp",
    "browOuterUpLeft",
    "browOuterUpRight",
    "cheekPuff",
    "cheekSquintLeft",
    "cheekSquintRight",
    "noseSneerLeft",
    "noseSneerRight",
    "tongueOut",
]


RPM_HEAD_KEYS = [
    "eyesClosed",
    "eyeBlinkLeft",
    "eyeBlinkRight",
    *[f"eyeLook{d}{s}" for d in ("Up", "Down", "In", "Out") for s in ("Left", "Right")],
    "mouthSmile",
]


@dataclass(frozen=True)
class Family:
    """How one family's avatar is named and put together.

    eyes: "separate" (one mesh object per eye, names in eye_meshes), "combined" (both eyeballs in
    the mesh object eye_meshes[0]), "in_skin" (eyeballs are part of the skin mesh) or "bone_child"
    (one unskinned object per eye, parented to its eye bone). Eyeballs are skinned to their eye
    bones when the family has them, else to the head bone.
    skin_keys / eye_keys: shape key names on the skin mesh / on each eyeball; eye_keys=True puts
    each eye's eyeLook{Up,Down,In,Out}{Left|Right} on that eye's vertices.
    eye_bone: direction of the eye bones (character left, forward, up) and roll in degrees.
    """

    bones: dict[str, str | None]  # role (hips, spine, neck, head, left_eye, right_eye) -> bone name
    skin: str
    body: str
    eyes: str
    eye_meshes: tuple[str, ...]
    skin_keys: tuple[str, ...] = ()
    eye_keys: bool = False
    eye_bone: tuple[tuple[float, float, float], float] = ((0.0, 0.0, 1.0), 0.0)
    head_tilt_roll_deg: tuple[float, float] = (0.0, 0.0)
    facing: int = 1  # +1: faces +Z in glTF, -1: faces -Z (VRM 0.x)
    vrm: str | None = None  # None, "0" or "1"
    talk_key: str | None = None  # a shape key animated by the action "Talk"
    blinks: tuple[str | None, str | None, str | None] = (None, None, None)  # skin keys closing both, left, right
    traps: tuple[str, ...] = ()  # what this family tests, in words (the truth's "traps")
    armature_name: str = "Armature"


def _bones(prefix_map: dict[str, str | None]) -> dict[str, str | None]:
    return {role: prefix_map.get(role) for role in ("hips", "spine", "neck", "head", "left_eye", "right_eye")}


VROID = _bones(
    {
        "hips": "J_Bip_C_Hips",
        "spine": "J_Bip_C_Spine",
        "neck": "J_Bip_C_Neck",
        "head": "J_Bip_C_Head",
        "left_eye": "J_Adj_L_FaceEye",
        "right_eye": "J_Adj_R_FaceEye",
    }
)


RPM = _bones(
    {"hips": "Hips", "spine": "Spine", "neck": "Neck", "head": "Head", "left_eye": "LeftEye", "right_eye": "RightEye"}
)


NO_EYE_BONES = _bones({"hips": "Hips", "spine": "Spine", "neck": "Neck", "head": "Head"})


VRM_LIMBS = (  # (VRM human bone, VRoid name, parent role or name, character (left, forward, up) of its head)
    ("{side}UpperLeg", "J_Bip_{side}_UpperLeg", "hips", (0.09, 0.0, 0.95)),
    ("{side}LowerLeg", "J_Bip_{side}_LowerLeg", "J_Bip_{side}_UpperLeg", (0.09, 0.0, 0.5)),
    ("{side}Foot", "J_Bip_{side}_Foot", "J_Bip_{side}_LowerLeg", (0.09, 0.0, 0.08)),
    ("{side}UpperArm", "J_Bip_{side}_UpperArm", "spine", (0.18, 0.0, 1.4)),
    ("{side}LowerArm", "J_Bip_{side}_LowerArm", "J_Bip_{side}_UpperArm", (0.45, 0.0, 1.4)),
    ("{side}Hand", "J_Bip_{side}_Hand", "J_Bip_{side}_LowerArm", (0.7, 0.0, 1.4)),
)
"""The limb bones of the VRM families (VRM requires them; the test avatars' skins do not use them)."""


VRM_KEYS = ("Fcl_EYE_Close", "Fcl_EYE_Close_L", "Fcl_EYE_Close_R", "Fcl_EYE_Joy", "Fcl_MTH_A")


FAMILIES: dict[str, Family] = {
    # Ready Player Me: eye bones point up, rolled 180 deg (their local +Z points backward);
    # EyeLeft/EyeRight carry eyeLook* too (driving them and the bones turns the eyes twice).
    "readyplayerme": Family(
        RPM,
        "Wolf3D_Head",
        "Wolf3D_Body",
        "separate",
        ("EyeLeft", "EyeRight"),
        tuple(RPM_HEAD_KEYS),
        eye_keys=True,
        eye_bone=((0.0, 0.0, 1.0), 180.0),
        talk_key="mouthSmile",
        blinks=("eyesClosed", "eyeBlinkLeft", "eyeBlinkRight"),
        traps=("eye_look_morphs_also_turn_the_eye_meshes", "eye_joint_rest_not_identity"),
    ),
    # VRoid-style VRM 1.0: every rest rotation identity (bones up, roll 0), eyes inside the Face mesh.
    "vrm1": Family(
        VROID,
        "Face",
        "Body",
        "in_skin",
        (),
        VRM_KEYS,
        vrm="1",
        talk_key="Fcl_MTH_A",
        blinks=("Fcl_EYE_Close", "Fcl_EYE_Close_L", "Fcl_EYE_Close_R"),
        traps=("look_expressions_bound_to_morphs_with_bone_lookAt",),
    ),
    # VRM 0.x: the same, built turned 180 deg about the up axis (faces -Z in glTF).
    "vrm0": Family(
        VROID,
        "Face",
        "Body",
        "in_skin",
        (),
        VRM_KEYS,
        facing=-1,
        vrm="0",
        talk_key="Fcl_MTH_A",
        blinks=("Fcl_EYE_Close", "Fcl_EYE_Close_L", "Fcl_EYE_Close_R"),
        traps=("faces_minus_z", "blink_r_expression_empty", "vrm_weights_0_to_100"),
    ),
    # ARKit-52 head without eye bones: eyeLook* turn the eyeball vertices by LOOK_DEG.
    "arkit": Family(
        NO_EYE_BONES,
        "Head",
        "Body",
        "in_skin",
        (),
        tuple(ARKIT_52),
        eye_keys=True,
        talk_key="jawOpen",
        blinks=(None, "eyeBlinkLeft", "eyeBlinkRight"),
        traps=("no_eye_joints_gaze_by_morphs",),
    ),
    # Mixamo: eye bones point forward (gaze along their local +Y), head bone tilted and rolled.
    "mixamo": Family(
        _bones({r: f"mixamorig:{n}" for r, n in RPM.items()}),
        "Body_Head",
        "Body",
        "combined",
        ("Eyes",),
        eye_bone=((0.0, 1.0, 0.0), 0.0),
        head_tilt_roll_deg=(12.0, 20.0),
        traps=("gaze_along_eye_joint_local_y", "head_rest_tilted_and_rolled", "no_blink_morphs"),
    ),
    # Blender naming (Rigify-like): eye bones point forward, eyeballs parented (unskinned) to them.
    "generic": Family(
        _bones(
            {
                "hips": "hips",
                "spine": "spine",
                "neck": "neck",
                "head": "head",
                "left_eye": "eye.L",
                "right_eye": "eye.R",
            }
        ),
        "head_mesh",
        "body_mesh",
        "bone_child",
        ("eyeball.L", "eyeball.R"),
        ("blink.L", "blink.R"),
        eye_bone=((0.0, 1.0, 0.0), 0.0),
        blinks=(None, "blink.L", "blink.R"),
        traps=("eyeballs_unskinned_children_of_eye_bones",),
    ),
    # Nothing recognisable: eyes are Bone_017 (left) / Bone_018 (right), pointing out and up, rolled.
    "custom": Family(
        _bones(
            {
                "hips": "Bone_000",
                "spine": "Bone_001",
                "neck": "Bone_002",
                "head": "Bone_003",
                "left_eye": "Bone_017",
                "right_eye": "Bone_018",
            }
        ),
        "Mesh_000",
        "Mesh_001",
        "combined",
        ("Mesh_002",),
        ("Close_Both",),
        eye_bone=((0.6, -0.3, 0.5), 80.0),
        blinks=("Close_Both", None, None),
        traps=("names_need_map",),
    ),
    # No eye bones and no eye morphs: painted-on eyeballs skinned to the head.
    "noeyes": Family(
        NO_EYE_BONES,
        "Head",
        "Body",
        "in_skin",
        (),
        ("mouthOpen",),
        talk_key="mouthOpen",
        traps=("no_eye_joints_no_eye_morphs",),
    ),
    # Eyeballs are skinned (to Head only) meshes on nodes named LeftEye/RightEye: moving those nodes does nothing.
    "skinned_eyes": Family(
        NO_EYE_BONES,
        "Head",
        "Body",
        "separate",
        ("LeftEye", "RightEye"),
        ("eyeBlinkLeft", "eyeBlinkRight"),
        blinks=(None, "eyeBlinkLeft", "eyeBlinkRight"),
        traps=("eye_nodes_hold_meshes_skinned_to_head",),
    ),
}


VRM_EXTENSIONS = {"0": "VRM", "1": "VRMC_vrm"}
