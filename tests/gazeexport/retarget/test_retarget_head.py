"""A turning head on a user's character (``--head``, or a track's head columns): each family's head joint is
found, turned from its rest pose, and carries the eyes, which keep the gaze asked for in the turned head.

Checked in Blender's importer and three.js on every family whose eyes turn, on Draco- and
meshopt-compressed copies of the Ready Player Me avatar, and on a UsdSkel character: with only our
animation playing, each eyeball's centre sits where the head's turn about its joint carries it
(within 0.1 mm, 1 mm on the compressed copies; the turn moves it by centimetres) and the pupils
point where the turned head's gaze says (within the retarget tests' 0.05 deg).
"""

from __future__ import annotations

import numpy as np
import pytest

from gan.sampling import sample_code
from gazeexport.animation.animate import bake
from gazeexport.cli import main
from gazeexport.core.direction import Direction
from gazeexport.core.gaze import angles_to_directions, look_rotations
from gazeexport.core.rotation import multiply
from gazeexport.core.targets import LookAt, read_look_at_csv
from gazeexport.core.track import track_csv_bytes
from gazeexport.formats.accessors import read_accessor
from gazeexport.retarget import gltf_asset
from gazeexport.retarget.avatar import load_avatar
from helpers.avatars import FAMILY, MAPS, draco_compressed, gltfpacked, truth_of
from helpers.probes import ANGLE_TOLERANCE_DEG, client_errors, to_usd
from helpers.tools import REPO
from helpers.tracks import head_track, write_track_csv

HEAD_MAPS = {**MAPS, "custom": [*MAPS["custom"], "Head=Bone_003"]}  # no profile knows the custom rig's head either
COMPRESSED = {"draco": "readyplayerme", "meshopt": "readyplayerme"}  # a compressed copy -> the family it copies
CENTRE_TOLERANCE_M = {"draco": 1e-3, "meshopt": 1e-3}
"""How far an eyeball's centre may be from where the head carries it (m; 0.1 mm where not listed). The
compressed copies quantise the eyeball's vertices: the probes' centroid of them then sits about 1.4 mm
from the eye joint (Draco), so it also moves by a fraction of a millimetre with the eye's own turn."""


def _maps(family: str) -> dict[str, str]:
    return dict(item.split("=") for item in HEAD_MAPS.get(family, []))


def _options(family: str) -> list[str]:
    return [arg for item in HEAD_MAPS.get(family, []) for arg in ("--map", item)]


@pytest.fixture(scope="module")
def characters(avatar_files, tmp_path_factory) -> dict[str, object]:
    """family -> the character file: each family's avatar, and the compressed copies."""
    folder = tmp_path_factory.mktemp("head_characters")
    files = {family: avatar_files[family] for family in FAMILY}
    draco_compressed(avatar_files["readyplayerme"], folder / "draco.glb")
    gltfpacked(avatar_files["readyplayerme"], folder / "meshopt.glb", "-km")
    return {**files, "draco": folder / "draco.glb", "meshopt": folder / "meshopt.glb"}


@pytest.fixture(scope="module")
def turned(characters, tmp_path_factory):
    """family -> (character file, output file): head_track() exported unfiltered onto each character."""
    folder = tmp_path_factory.mktemp("turned")
    track_csv = folder / "head.csv"
    track_csv.write_bytes(track_csv_bytes(head_track()))
    result = {}
    for family, source in characters.items():
        output = folder / f"{family}_head{source.suffix}"
        assert (
            main(["export", str(track_csv), "--rig", str(source), "-o", str(output), "--no-filter", *_options(family)])
            == 0
        )
        result[family] = source, output
    return result


@pytest.mark.parametrize("family", [*FAMILY, *COMPRESSED])
def test_each_family_finds_its_head_joint_and_turns_only_it_and_the_eyes(family, turned, avatar_files):
    source, output = turned[family]
    truth = truth_of(avatar_files[COMPRESSED.get(family, family)])
    avatar = load_avatar(source, maps=_maps(family))
    head = avatar.character.head
    assert head is not None and avatar.scene.nodes[head].name == truth["head"]["joint"]
    document = gltf_asset.read_asset(output).document
    channels = document["animations"][-1]["channels"]
    turned_nodes = {
        document["nodes"][c["target"]["node"]].get("name") for c in channels if c["target"]["path"] == "rotation"
    }
    eyes = {avatar.scene.nodes[n].name for n in avatar.character.eyes.values()}
    assert turned_nodes == {truth["head"]["joint"], *eyes}


CLIENT_CASES = [
    (client, family) for family in [*FAMILY, *COMPRESSED] for client in ("blender", "threejs") if family != "meshopt"
] + [("threejs", "meshopt")]  # Blender's glTF importer has no EXT_meshopt_compression


@pytest.mark.parametrize("client, family", CLIENT_CASES)
def test_clients_turn_the_head_with_the_eyes_in_it(client, family, turned, avatar_files):
    source, output = turned[family]
    avatar, truth = load_avatar(source, maps=_maps(family)), truth_of(avatar_files[COMPRESSED.get(family, family)])
    behaviour = bake(head_track(), 60.0, smooth=False)
    peak = int(np.argmax(behaviour.head_yaw))
    frames = sorted({0, len(behaviour.times) // 4, peak, peak + 7, len(behaviour.times) * 3 // 4})
    worst = client_errors(client, output, avatar, truth, head_track(), frames)
    assert worst["carried"] > 0.02, worst  # the head's turn carries the eyes by centimetres
    assert worst["centre"] < CENTRE_TOLERANCE_M.get(family, 1e-4), (client, family, worst)
    assert worst["gaze"] < ANGLE_TOLERANCE_DEG and worst["blend"] < ANGLE_TOLERANCE_DEG, (client, family, worst)


def test_blender_turns_the_head_of_a_usd_character(avatar_files, tmp_path):
    character = to_usd(avatar_files["readyplayerme"], tmp_path / "readyplayerme.usda")
    track_csv = tmp_path / "head.csv"
    track_csv.write_bytes(track_csv_bytes(head_track()))
    layer = tmp_path / "readyplayerme_head.usda"
    assert main(["export", str(track_csv), "--rig", str(character), "-o", str(layer), "--no-filter"]) == 0
    avatar, truth = load_avatar(character), truth_of(avatar_files["readyplayerme"])
    behaviour = bake(head_track(), 60.0, smooth=False)
    frames = [0, int(np.argmax(behaviour.head_yaw)), len(behaviour.times) // 4]
    worst = client_errors("blender", layer, avatar, truth, head_track(), frames, only_ours=False)
    # Blender's USD round trip puts the pupils 0.08-0.09 deg off at rest already (test_retarget_clients)
    assert worst["carried"] > 0.02 and worst["centre"] < 1e-4 and worst["gaze"] < 0.15, worst


def test_a_character_without_a_head_joint_is_refused_in_one_line(avatar_files, tmp_path, capsys):
    track_csv = tmp_path / "head.csv"
    track_csv.write_bytes(track_csv_bytes(head_track()))
    output = tmp_path / "out.glb"
    custom = [arg for item in MAPS["custom"] for arg in ("--map", item)]
    command = ["export", str(track_csv), "--rig", str(avatar_files["custom"]), "-o", str(output), *custom]
    assert main(command) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs a head joint" in err and "--map Head=NODE" in err, err
    assert not output.exists()
    # a joint that does not carry both eyes (here the left eye itself) is not a head
    assert main([*command, "--map", "Head=Bone_017"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'Bone_017' (--map Head=Bone_017) is no joint above the eyes" in err, err
    assert not output.exists()
    # without a head turn the same character exports as before
    assert (
        main(
            ["export", str(write_track_csv(tmp_path)), "--rig", str(avatar_files["custom"]), "-o", str(output), *custom]
        )
        == 0
    )


def test_sample_turns_a_characters_head_toward_its_targets(avatar_files, tmp_path):
    """``sample --look-at --head --rig``: the character's head joint turns from its rest pose as far as the sampled
    head does, at every key."""
    targets = REPO / "examples" / "look_at_wide.csv"  # shifts of 40 and 85 deg: the head turns 18 deg
    output = tmp_path / "rpm.glb"
    command = ["sample", "--ocean", "HMLHL", "--duration", "8s", "--look-at", str(targets), "--head"]
    assert main([*command, "--rig", str(avatar_files["readyplayerme"]), "-o", str(output)]) == 0
    asset = gltf_asset.read_asset(output)
    document = asset.document
    head = next(i for i, n in enumerate(document["nodes"]) if n.get("name") == "Head")
    animation = document["animations"][-1]
    channel = next(c for c in animation["channels"] if c["target"] == {"node": head, "path": "rotation"})
    sampler = animation["samplers"][channel["sampler"]]
    times = read_accessor(document, [asset.bin_chunk], sampler["input"]).astype(float).ravel()
    keys = read_accessor(document, [asset.bin_chunk], sampler["output"]).astype(float)
    # key by key, the joint's turn from its rest pose against the sampled head's at that time; the test avatar's
    # head sits in a frame that faces the character's +Z, so the turn is the sampled head's own look rotation
    rest = np.asarray(document["nodes"][head].get("rotation", [0.0, 0.0, 0.0, 1.0]), float)
    from_rest = multiply(keys, rest * [-1, -1, -1, 1])
    sampled = sample_code("HMLHL", 8.0, 0, direction=Direction(LookAt(read_look_at_csv(targets)), head=True)).track
    yaw, pitch = (np.interp(times, sampled.time, angles) for angles in (sampled.head_yaw_deg, sampled.head_pitch_deg))
    expected = look_rotations(angles_to_directions(yaw, pitch))
    assert np.degrees(2 * np.arccos(np.abs(expected[:, 3]).min())) > 15  # the head turns by more than 15 deg
    same_sign = np.sign(np.sum(from_rest * expected, axis=1))[:, None]
    np.testing.assert_allclose(from_rest * same_sign, expected, atol=1e-4)  # as far, that way and then
