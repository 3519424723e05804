"""Every avatar family round-trips: Blender-exported characters get the gaze added, and real
clients play it.

For each family built by tests/clients/build_avatar.py (Blender's glTF exporter; VRM
extensions added as a VRM exporter would), ``gazeexport export --rig`` writes a copy with one
animation. Checked: the mapping (profile, driven targets, the character's frame against the
builder's ground truth), every original byte and JSON object still there, the Khronos
validator (no errors, no warning the original did not have), and Blender's importer and
three.js: with only our animation playing, the deformed pupils point where the gaze says
within 0.05 deg (ARKit morph eyes: also where the blended shapes put them) and the morph
weights are the written ones.
"""

from __future__ import annotations

import json
import re
import subprocess

import numpy as np
import pytest

from gazeexport.animation.animate import bake
from gazeexport.cli import main
from gazeexport.core.errors import InputError
from gazeexport.core.gaze import angles_to_directions
from gazeexport.retarget import gltf_asset
from gazeexport.retarget.avatar import load_avatar
from gazeexport.retarget.motion import mapped_angles
from gazeexport.validate import khronos
from helpers.avatars import FAMILY, angle_deg, gltfpacked, map_options, maps_for, truth_of
from helpers.glb_files import glb_of, read_glb
from helpers.probes import ANGLE_TOLERANCE_DEG, WEIGHT_TOLERANCE, client_errors, nodding_errors, probe, to_usd
from helpers.tools import require
from helpers.tracks import synthetic_track, write_track_csv

DRIVEN = {  # the morph targets each family's gaze animation drives
    "readyplayerme": {"eyeBlinkLeft", "eyeBlinkRight"},  # never its eyeLook* (they also move the eyeballs)
    "vrm1": {"Fcl_EYE_Close_L", "Fcl_EYE_Close_R"},  # blinkLeft / blinkRight binds; look expressions left alone
    "vrm0": {"Fcl_EYE_Close"},  # blink_r binds nothing, so both eyes use "blink"
    "arkit": {f"eyeLook{d}{s}" for d in ("Up", "Down", "In", "Out") for s in ("Left", "Right")}
    | {"eyeBlinkLeft", "eyeBlinkRight"},
    "mixamo": set(),
    "generic": {"blink.L", "blink.R"},
    "custom": {"Close_Both"},
}


@pytest.fixture(scope="module")
def retargeted(avatar_files, tmp_path_factory):
    """family -> (character file, output file), with the synthetic track exported unfiltered."""
    folder = tmp_path_factory.mktemp("retargeted")
    track_csv = write_track_csv(folder)
    result = {}
    for family in FAMILY:
        source = avatar_files[family]
        output = folder / f"{family}_gaze{source.suffix}"
        command = [
            "export",
            str(track_csv),
            "--rig",
            str(source),
            "-o",
            str(output),
            "--no-filter",
            *map_options(family),
        ]
        assert main(command) == 0
        result[family] = source, output
    return result


@pytest.mark.parametrize("family", FAMILY)
def test_each_family_maps_to_its_own_channels_and_frame(family, retargeted):
    source, _ = retargeted[family]
    avatar, truth = load_avatar(source, maps=maps_for(family)), truth_of(source)
    character = avatar.character
    assert character.family == FAMILY[family]
    assert {avatar.scene.nodes[d.node].targets[d.target] for d in character.morphs} == DRIVEN[family]
    np.testing.assert_allclose(
        character.frame, np.stack([truth["left"], truth["up"], truth["forward"]], axis=1), atol=1e-4
    )
    if character.eyes:
        for side in ("Left", "Right"):
            assert avatar.scene.nodes[character.eyes[side]].name == truth["eyes"][side.lower()]["joint"]
            np.testing.assert_allclose(character.centres[side], truth["eyes"][side.lower()]["centre"], atol=5e-4)


@pytest.mark.parametrize("family", FAMILY)
def test_the_copy_keeps_every_original_byte_and_object(family, retargeted):
    source, output = retargeted[family]
    before, after = gltf_asset.read_asset(source), gltf_asset.read_asset(output)
    assert after.bin_chunk[: len(before.bin_chunk)] == before.bin_chunk
    for key, value in before.document.items():
        if key in ("bufferViews", "accessors", "animations"):
            assert after.document[key][: len(value)] == value
        elif key == "buffers":
            assert [{k: v for k, v in b.items() if k != "byteLength"} for b in after.document[key]] == [
                {k: v for k, v in b.items() if k != "byteLength"} for b in value
            ]
        else:
            assert after.document[key] == value, (
                key
            )  # nodes, meshes, skins, materials, textures, extensions (VRM's) ...
    assert [a["name"] for a in after.document["animations"]] == [*truth_of(source)["animations"], output.stem]


@pytest.mark.parametrize("family", FAMILY)
def test_the_copy_passes_the_khronos_validator_as_the_original_did(family, retargeted):
    reason = khronos.unavailable_reason()
    require(reason is None, f"the Khronos glTF-Validator ({reason})")
    source, output = retargeted[family]
    ours, theirs = khronos.run(output)["issues"], khronos.run(source)["issues"]
    assert ours["numErrors"] == 0
    warnings = lambda issues: {m["code"] for m in issues["messages"] if m["severity"] == 1}  # noqa: E731
    assert warnings(ours) <= warnings(theirs), warnings(ours) - warnings(theirs)


def _probe_frames(behaviour) -> list[int]:
    """First, last, a third in, both sides of the largest saccade, and up to three mid-blink frames."""
    blinking = np.flatnonzero((behaviour.closure > 0.05) & (behaviour.closure < 0.95))
    saccade = int(np.argmax(np.abs(np.diff(behaviour.yaw)) + np.abs(np.diff(behaviour.pitch))))
    count = len(behaviour.times)
    return sorted(
        {0, count - 1, count // 3, saccade, saccade + 1, *blinking[:: max(1, len(blinking) // 3)][:3].tolist()}
    )


@pytest.mark.parametrize("client", ["blender", "threejs"])
@pytest.mark.parametrize("family", FAMILY)
def test_clients_play_the_gaze_on_each_family(client, family, retargeted):
    source, output = retargeted[family]
    avatar, truth = load_avatar(source, maps=maps_for(family)), truth_of(source)
    behaviour = bake(synthetic_track(), 60.0, smooth=False)
    frames = _probe_frames(behaviour)
    assert any(0.3 < behaviour.closure[f] < 0.95 for f in frames)  # lids are moving in some probed frames
    worst = client_errors(client, output, avatar, truth, synthetic_track(), frames)
    assert worst["gaze"] < ANGLE_TOLERANCE_DEG and worst["blend"] < ANGLE_TOLERANCE_DEG, (client, family, worst)
    assert worst["weight"] < WEIGHT_TOLERANCE, (client, family, worst)


@pytest.mark.parametrize(
    "family, message",
    [
        ("noeyes", "found no eyes to animate"),
        ("skinned_eyes", "holds a skinned mesh"),
        ("custom", "--map LeftEye=NODE"),
    ],
)
def test_families_without_turnable_eyes_are_refused_with_one_line(family, message, avatar_files, tmp_path, capsys):
    track_csv = write_track_csv(tmp_path)
    code = main(["export", str(track_csv), "--rig", str(avatar_files[family]), "-o", str(tmp_path / "out.glb")])
    err = capsys.readouterr().err
    assert code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "out.glb").exists()


def lids_only(document: dict, blob: bytes) -> bytes:
    """The ARKit avatar's BIN chunk with the eyeLook* deltas of its eyeball primitives (materials
    Pupil*, Iris, Sclera) zeroed: the look shapes then move only the skin round the eyes."""
    blob = bytearray(blob)
    for mesh in document["meshes"]:
        names = mesh.get("extras", {}).get("targetNames", [])
        for primitive in mesh["primitives"]:
            if document["materials"][primitive["material"]]["name"] == "Skin" or not primitive.get("targets"):
                continue
            for name, target in zip(names, primitive["targets"]):
                if name.startswith("eyeLook"):
                    accessor = document["accessors"][target["POSITION"]]
                    runs = [(accessor.get("bufferView"), accessor.get("byteOffset", 0), accessor["count"])]
                    if "sparse" in accessor:  # Blender writes plain, sparse or (all zero) view-less deltas
                        values = accessor["sparse"]["values"]
                        runs.append((values["bufferView"], values.get("byteOffset", 0), accessor["sparse"]["count"]))
                    for view_index, offset, count in runs:  # float32 VEC3, tightly packed
                        if view_index is not None:
                            start = document["bufferViews"][view_index].get("byteOffset", 0) + offset
                            blob[start : start + 12 * count] = bytes(12 * count)
    return bytes(blob)


def test_look_shapes_that_move_no_eyeball_are_refused_with_one_line(avatar_files, tmp_path, capsys):
    document, blob = read_glb(avatar_files["arkit"])
    (tmp_path / "lids.glb").write_bytes(glb_of(document, lids_only(document, blob)))
    track_csv = write_track_csv(tmp_path)
    code = main(["export", str(track_csv), "--rig", str(tmp_path / "lids.glb"), "-o", str(tmp_path / "out.glb")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "eyeLook* morph targets move no vertex of the eyeballs" in err and "--map LeftEye=NODE" in err
    assert "HeadMesh:PupilLeft" in err and "--lids-only" in err  # the refusal says what else can be done
    assert not (tmp_path / "out.glb").exists()
    # asked for, the lids alone are animated: blinks and the look shapes' follow of the gaze
    code = main(
        ["export", str(track_csv), "--rig", str(tmp_path / "lids.glb"), "--lids-only", "-o", str(tmp_path / "out.glb")]
    )
    out = capsys.readouterr().out
    assert code == 0 and "lids only (--lids-only)" in out, out
    written, _ = read_glb(tmp_path / "out.glb")
    animation = written["animations"][-1]
    paths = {channel["target"]["path"] for channel in animation["channels"]}
    assert paths == {"weights"}  # no eye turns: only morph weights
    names = [t for mesh in written["meshes"] for t in mesh.get("extras", {}).get("targetNames", [])]
    assert any(n.startswith("eyeBlink") for n in names) and any(n.startswith("eyeLook") for n in names)
    # the untouched file maps, and says what its look shapes move
    report = load_avatar(avatar_files["arkit"]).character.report
    assert "look shapes inspected: they move 420 of the 420 eyeball vertices" in report


def as_draco(document: dict, targets_inside: bool = False) -> dict:
    """The ARKit avatar's document with its eyeball primitives marked KHR_draco_mesh_compression
    (their POSITION accessors lose their data, as a Draco primitive's have none outside the
    stream); ``targets_inside``: their look deltas lose theirs too. Mapping never decodes either."""
    document = json.loads(json.dumps(document))
    document.setdefault("extensionsUsed", []).append("KHR_draco_mesh_compression")
    for mesh in document["meshes"]:
        names = mesh.get("extras", {}).get("targetNames", [])
        for primitive in mesh["primitives"]:
            if document["materials"][primitive["material"]]["name"] in ("Skin", "Cloth"):
                continue
            draco = {"bufferView": 0, "attributes": {"POSITION": 0}}
            primitive.setdefault("extensions", {})["KHR_draco_mesh_compression"] = draco
            document["accessors"][primitive["attributes"]["POSITION"]].pop("bufferView")
            for name, target in zip(names, primitive["targets"]):
                if targets_inside and name.startswith("eyeLook"):
                    document["accessors"][target["POSITION"]].pop("bufferView", None)
                    document["accessors"][target["POSITION"]].pop("sparse", None)
    return document


@pytest.mark.parametrize(
    "case, expected",
    [
        ("plain targets", "look shapes inspected: they move 420 of the 420 eyeball vertices"),
        ("lids only", "move no vertex of the eyeballs"),
        ("targets inside", "look shapes not inspected: the eyeballs' look deltas are inside KHR_draco"),
    ],
)
def test_draco_primitives_look_targets_are_read_without_decoding(case, expected, avatar_files, tmp_path):
    document, blob = read_glb(avatar_files["arkit"])
    if case == "lids only":
        blob = lids_only(document, blob)
    (tmp_path / "draco.glb").write_bytes(glb_of(as_draco(document, case == "targets inside"), blob))
    if case == "lids only":
        with pytest.raises(InputError, match=re.escape(expected)):
            load_avatar(tmp_path / "draco.glb")
    else:
        assert expected in "\n".join(load_avatar(tmp_path / "draco.glb").character.report)


def test_meshopt_compressed_look_shapes_are_decoded_and_inspected(avatar_files, tmp_path, capsys):
    # gltfpack merges the two identical pupil materials (PupilRight's primitive joins PupilLeft's) and drops
    # the node names, but keeps every morph target and vertex: the same 420 eyeball vertices
    document = gltfpacked(avatar_files["arkit"], tmp_path / "packed.glb")
    views = {
        document["accessors"][target["POSITION"]]["bufferView"]
        for mesh in document["meshes"]
        for primitive in mesh["primitives"]
        for target in primitive.get("targets", [])
    }
    assert all("EXT_meshopt_compression" in document["bufferViews"][view]["extensions"] for view in views)
    report = "\n".join(load_avatar(tmp_path / "packed.glb").character.report)
    assert "look shapes inspected: they move 420 of the 420 eyeball vertices" in report
    # validate knows the fallback buffer holds no bytes by design: its views are not "past their buffer"
    main(["validate", str(tmp_path / "packed.glb")])
    assert "past its buffer" not in capsys.readouterr().out
    # a stream we cannot decode (here: its header says codec version 1) leaves the shapes trusted, and says why
    blob = bytearray(read_glb(tmp_path / "packed.glb")[1])
    for view in document["bufferViews"]:
        if view.get("extensions", {}).get("EXT_meshopt_compression", {}).get("mode") == "ATTRIBUTES":
            blob[view["extensions"]["EXT_meshopt_compression"].get("byteOffset", 0)] = 0xA1
    (tmp_path / "v1.glb").write_bytes(glb_of(document, bytes(blob)))
    report = "\n".join(load_avatar(tmp_path / "v1.glb").character.report)
    assert "look shapes not inspected: EXT_meshopt_compression bufferView" in report
    assert "attribute codec version 1; EXT_meshopt_compression uses version 0" in report
    # lids-only look shapes, made before compressing, are refused with the same one line
    original, blob = read_glb(avatar_files["arkit"])
    (tmp_path / "lids.glb").write_bytes(glb_of(original, lids_only(original, blob)))
    gltfpacked(tmp_path / "lids.glb", tmp_path / "lids_packed.glb")
    track_csv = write_track_csv(tmp_path)
    code = main(["export", str(track_csv), "--rig", str(tmp_path / "lids_packed.glb"), "-o", str(tmp_path / "o.glb")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    assert "eyeLook* morph targets move no vertex of the eyeballs" in err and "--map LeftEye=NODE" in err
    assert ":PupilLeft" in err and ":Iris" in err and ":Sclera" in err
    assert not (tmp_path / "o.glb").exists()


def test_vrm_extension_blinks_are_plain_gltf_weights(retargeted):
    """VRM blinks play in any glTF engine: our animation drives the morph targets the expressions bind."""
    for family in ("vrm0", "vrm1"):
        _, output = retargeted[family]
        document = gltf_asset.read_asset(output).document
        animation = document["animations"][-1]
        paths = {(document["nodes"][c["target"]["node"]]["name"], c["target"]["path"]) for c in animation["channels"]}
        assert ("Face", "weights") in paths and "extensionsRequired" not in document
        assert json.dumps(document["extensions"]) == json.dumps(
            gltf_asset.read_asset(retargeted[family][0]).document["extensions"]
        )


USD_FAMILIES = {
    "readyplayerme": {"eyeBlinkLeft", "eyeBlinkRight"},
    "mixamo": set(),
    "vrm0": {"Fcl_EYE_Close_L", "Fcl_EYE_Close_R"},
}  # as USD it has no VRM extension: the generic profile knows VRoid's names
# Through Blender's USD exporter and importer the pupils of the character alone, at rest, already point
# 0.077 deg off its forward (measured on readyplayerme.usda; the glTF at rest: 0.000003 deg), and our
# gaze on it is off by 0.08-0.09 deg at every probed frame: the USD round trip is held to 0.15 deg.
USD_TOLERANCE_DEG = 0.15


@pytest.fixture(scope="module")
def usd_characters(avatar_files, tmp_path_factory):
    """family -> a UsdSkel character written by Blender's USD exporter (Z-up) from the family's glTF."""
    folder = tmp_path_factory.mktemp("usd_characters")
    return {family: to_usd(avatar_files[family], folder / f"{family}.usda") for family in USD_FAMILIES}


@pytest.mark.parametrize("family", USD_FAMILIES)
def test_blender_plays_our_layer_over_a_blender_usd_character(family, usd_characters, avatar_files, tmp_path):
    import hashlib

    from gazeexport.validate import validate_file

    character_file = usd_characters[family]
    digest = hashlib.sha256(character_file.read_bytes()).hexdigest()
    track_csv = write_track_csv(tmp_path)
    layer = character_file.with_name(f"{family}_gaze.usda")
    command = ["export", str(track_csv), "--rig", str(character_file), "-o", str(layer), "--no-filter", "--force"]
    assert main(command) == 0
    assert hashlib.sha256(character_file.read_bytes()).hexdigest() == digest  # the character's file is not edited
    report = validate_file(layer)
    assert report.ok and report.count("warning") == 0, report.text()
    avatar, truth = load_avatar(character_file), truth_of(avatar_files[family])
    behaviour = bake(synthetic_track(), 60.0, smooth=False)
    frames = _probe_frames(behaviour)
    samples = probe("blender", layer, [float(behaviour.times[f]) for f in frames])
    angles = mapped_angles(behaviour, avatar.character, 1.5)
    frame_matrix = np.stack([truth["left"], truth["up"], truth["forward"]], axis=1)  # glTF axes, as the probe reports
    for frame, sample in zip(frames, samples):
        for side in ("Left", "Right"):
            gaze = frame_matrix @ angles_to_directions(*(np.array([a[frame]]) for a in angles[side]))[0]
            seen = np.array(sample["pupils"][side.lower()]) - np.array(sample["eye_centres"][side.lower()])
            assert angle_deg(seen, gaze) < USD_TOLERANCE_DEG, (
                f"{family}: {side} eye off by {angle_deg(seen, gaze):.3f} deg at frame {frame}"
            )
        for name in USD_FAMILIES[family]:
            assert sample["weights"][name] == pytest.approx(behaviour.closure[frame], abs=WEIGHT_TOLERANCE)


def test_blender_plays_a_usd_characters_own_animation_beside_ours(avatar_files, tmp_path):
    """Over a USD character nodding (its Nod clip pitches the head 10 deg), our one animation carries
    the nod too: in Blender the eyeballs move with the head exactly as without us, and each eye
    turns from where the nodding head points it by the gaze's angle."""
    worst = nodding_errors(avatar_files["readyplayerme"], tmp_path, [0, 15, 30, 45, 60])  # the nod peaks at 0.5 s
    assert worst["nod"] > 0.005  # the nod carries the eyes along
    assert worst["centre"] < 1e-4 and worst["turn"] < USD_TOLERANCE_DEG, worst


TWO_CHARACTERS = """
import sys, bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
for name, x in (("Alice", 0.0), ("Bob", 1.0)):
    before = set(bpy.data.objects)
    bpy.ops.import_scene.gltf(filepath=sys.argv[1])
    imported = set(bpy.data.objects) - before
    holder = bpy.data.objects.new(name, None)
    bpy.context.scene.collection.objects.link(holder)
    holder.location.x = x
    for obj in imported:
        if obj.parent is None:
            obj.parent = holder
bpy.ops.export_scene.gltf(filepath=sys.argv[2], export_format="GLB")
"""


def test_one_of_two_characters_in_a_blender_scene(avatar_files, tmp_path, capsys):
    """Two Ready Player Me characters in one scene, as Blender exports it (bone names repeat, so --map
    cannot tell them apart): we ask which; --character Bob turns Bob's eyes and blinks Bob's face only."""
    import sys

    scene_file = tmp_path / "two.glb"
    done = subprocess.run(
        [sys.executable, "-c", TWO_CHARACTERS, str(avatar_files["readyplayerme"]), str(scene_file)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    track_csv = write_track_csv(tmp_path)
    command = ["export", str(track_csv), "--rig", str(scene_file), "-o", str(tmp_path / "bob.glb")]
    assert main(command) == 2
    assert "--character Alice or Bob" in capsys.readouterr().err and not (tmp_path / "bob.glb").exists()
    assert main([*command, "--character", "Bob"]) == 0
    document = gltf_asset.read_asset(tmp_path / "bob.glb").document
    nodes, parents = document["nodes"], {c: i for i, n in enumerate(document["nodes"]) for c in n.get("children", [])}

    def owner(index):
        while index in parents:
            index = parents[index]
        return nodes[index]["name"]

    channels = document["animations"][-1]["channels"]
    targets = {(nodes[c["target"]["node"]]["name"], c["target"]["path"], owner(c["target"]["node"])) for c in channels}
    assert {(name.split(".")[0], path) for name, path, _ in targets} == {
        ("LeftEye", "rotation"),
        ("RightEye", "rotation"),
        ("Wolf3D_Head", "weights"),
    }
    assert {who for _, _, who in targets} == {"Bob"}
    reason = khronos.unavailable_reason()
    require(reason is None, f"the Khronos glTF-Validator ({reason})")
    assert khronos.run(tmp_path / "bob.glb")["issues"]["numErrors"] == 0


@pytest.mark.parametrize("compression", ["draco", "meshopt"])
def test_validate_tells_what_a_compressed_character_had_from_what_the_export_wrote(
    compression, avatar_files, tmp_path, capsys
):
    source = tmp_path / f"{compression}.glb"
    if compression == "draco":
        document, blob = read_glb(avatar_files["arkit"])
        document = as_draco(document)
        document["extensionsRequired"] = ["KHR_draco_mesh_compression"]
        source.write_bytes(glb_of(document, blob))
    else:  # the Ready Player Me avatar has an animation of its own: gltfpack stores its keys in meshopt views
        gltfpacked(avatar_files["readyplayerme"], source)
    out = tmp_path / "out.glb"
    assert main(["export", str(write_track_csv(tmp_path)), "--rig", str(source), "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["validate", str(out)]) == 1  # alone, the character's required extension fails the file
    alone = capsys.readouterr().out
    assert "error: [gazeexport glTF checks] requires extensions" in alone
    assert "past its" not in alone and "could not be decoded" not in alone  # its compressed keys are read
    assert main(["validate", str(out), "--character", str(source)]) == 0
    compared = capsys.readouterr().out
    assert "OK (0 errors" in compared and "inherited from" in compared and "requires extensions" in compared
    assert "error:" not in compared
