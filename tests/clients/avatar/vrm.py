"""The VRM step of the VRM families: the exported GLB's JSON given the VRM 0.x or 1.0 extension by hand, as a VRM
exporter would write it."""

from __future__ import annotations

from .families import VRM_EXTENSIONS, VRM_LIMBS, Family
from .gltf_json import mesh_node, node_index


def add_vrm(document: dict, family: Family) -> None:
    human = {
        "hips": "hips",
        "spine": "spine",
        "neck": "neck",
        "head": "head",
        "leftEye": "left_eye",
        "rightEye": "right_eye",
    }
    nodes = {vrm: node_index(document, family.bones[role]) for vrm, role in human.items()}
    for side, sign in (("left", "L"), ("right", "R")):
        for bone, name, _, _ in VRM_LIMBS:
            nodes[bone.format(side=side)] = node_index(document, name.format(side=sign))
    face_node, face_mesh = mesh_node(document, family.skin)
    targets = document["meshes"][face_mesh]["extras"]["targetNames"]
    name = "gazeexport test avatar"
    if family.vrm == "1":

        def bind(key, weight=1.0):
            return {
                "morphTargetBinds": [{"node": face_node, "index": targets.index(key), "weight": weight}],
                "isBinary": False,
                "overrideBlink": "none",
                "overrideLookAt": "none",
                "overrideMouth": "none",
            }

        extension = {
            "specVersion": "1.0",
            "meta": {
                "name": name,
                "version": "1.0",
                "authors": ["gazeexport tests"],
                "licenseUrl": "https://vrm.dev/licenses/1.0/",
                "avatarPermission": "everyone",
                "commercialUsage": "personalNonProfit",
                "allowRedistribution": True,
                "modification": "allowModification",
            },
            "humanoid": {"humanBones": {bone: {"node": index} for bone, index in nodes.items()}},
            "expressions": {
                "preset": {
                    "blink": bind("Fcl_EYE_Close"),
                    "blinkLeft": bind("Fcl_EYE_Close_L"),
                    "blinkRight": bind("Fcl_EYE_Close_R"),
                    "happy": bind("Fcl_EYE_Joy"),
                    "aa": bind("Fcl_MTH_A"),
                    # bound to morphs although lookAt is of type bone: driving these as well turns nothing but the lids
                    "lookUp": bind("Fcl_EYE_Joy", 0.5),
                    "lookDown": bind("Fcl_EYE_Close", 0.3),
                    "lookLeft": bind("Fcl_EYE_Close_L", 0.2),
                    "lookRight": bind("Fcl_EYE_Close_R", 0.2),
                }
            },
            "lookAt": {
                "type": "bone",
                "offsetFromHeadBone": [0, 0.06, 0],
                **{
                    f"rangeMap{k}": {"inputMaxValue": 90.0, "outputScale": 10.0 if "Horizontal" in k else 8.0}
                    for k in ("HorizontalInner", "HorizontalOuter", "VerticalDown", "VerticalUp")
                },
            },
        }
        document["extensions"] = {**document.get("extensions", {}), "VRMC_vrm": extension}
    else:

        def group(label, preset, binds):
            return {
                "name": label,
                "presetName": preset,
                "isBinary": False,
                "materialValues": [],
                "binds": [{"mesh": face_mesh, "index": targets.index(k), "weight": 100} for k in binds],
            }

        degree_map = {"curve": [0, 0, 0, 1, 1, 1, 1, 0], "xRange": 90, "yRange": 10}
        extension = {
            "exporterVersion": "gazeexport-tests-build_avatar",
            "specVersion": "0.0",
            "meta": {
                "title": name,
                "version": "1.0",
                "author": "gazeexport tests",
                "allowedUserName": "Everyone",
                "licenseName": "CC0",
            },
            "humanoid": {
                "humanBones": [{"bone": bone, "node": index, "useDefaultValues": True} for bone, index in nodes.items()]
            },
            "blendShapeMaster": {
                "blendShapeGroups": [
                    group("Blink", "blink", ["Fcl_EYE_Close"]),
                    group("Blink_L", "blink_l", ["Fcl_EYE_Close_L"]),
                    group("Blink_R", "blink_r", []),  # deliberately empty, as in many real files
                    group("Joy", "joy", ["Fcl_EYE_Joy"]),
                    group("A", "a", ["Fcl_MTH_A"]),
                    *[group(f"Look{d.capitalize()}", f"look{d}", []) for d in ("up", "down", "left", "right")],
                ]
            },
            "firstPerson": {
                "firstPersonBone": nodes["head"],
                "firstPersonBoneOffset": {"x": 0, "y": 0.06, "z": 0},
                "meshAnnotations": [],
                "lookAtTypeName": "Bone",
                **{
                    k: dict(degree_map)
                    for k in (
                        "lookAtHorizontalInner",
                        "lookAtHorizontalOuter",
                        "lookAtVerticalDown",
                        "lookAtVerticalUp",
                    )
                },
            },
            "materialProperties": [
                {
                    "name": m["name"],
                    "shader": "VRM_USE_GLTFSHADER",
                    "renderQueue": 2000,
                    "floatProperties": {},
                    "vectorProperties": {},
                    "textureProperties": {},
                    "keywordMap": {},
                    "tagMap": {},
                }
                for m in document.get("materials", [])
            ],
        }
        document["extensions"] = {**document.get("extensions", {}), "VRM": extension}
    used = document.setdefault("extensionsUsed", [])
    if VRM_EXTENSIONS[family.vrm] not in used:
        used.append(VRM_EXTENSIONS[family.vrm])
