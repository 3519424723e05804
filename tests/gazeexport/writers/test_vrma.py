"""VRM Animation (.vrma): the file's layout per VRMC_vrm_animation-1.0, the Khronos validator, the
command line, and three-vrm + three-vrm-animation playing it on the VRM 0.x and 1.0 test avatars."""

import json
import subprocess

import numpy as np
import pytest

from gazeexport.animation.animate import bake
from gazeexport.animation.vrma_clip import read_vrma as read_back
from gazeexport.cli import main
from gazeexport.core.blink import blink_runs
from gazeexport.core.gaze import angles_to_directions
from gazeexport.core.track import track_csv_bytes
from gazeexport.formats import glb
from gazeexport.formats.accessors import read_accessor
from gazeexport.formats.vrm_schema import REQUIRED_BONES
from gazeexport.validate import khronos
from gazeexport.validate.report import FileReport
from helpers.avatars import angle_deg, truth_of
from helpers.tools import CLIENTS, REPO, chromium_available, require
from helpers.tracks import head_track, synthetic_track, write_track_csv

ANGLE_TOLERANCE_DEG = 0.5
"""How far three-vrm may turn an eye from where its own lookAt turns it for the same gaze (the issue's bound)."""
CLOSED, OPEN = 0.9, 0.05
"""The blink expression's weight in the middle of a blink (at least) and away from blinks (at most)."""


def read_vrma(path):
    """(document, buffers) of a .vrma."""
    text, blob, _ = glb.split(path.read_bytes())
    return json.loads(text), [blob]


def channel_values(document, buffers, node_name):
    """(times, values, sampler) of the one channel that animates the node named ``node_name``."""
    animation = document["animations"][0]
    node = next(i for i, n in enumerate(document["nodes"]) if n["name"] == node_name)
    (channel,) = [c for c in animation["channels"] if c["target"]["node"] == node]
    sampler = animation["samplers"][channel["sampler"]]
    times = read_accessor(document, buffers, sampler["input"])[:, 0]
    return times, read_accessor(document, buffers, sampler["output"]), channel, sampler


@pytest.fixture(scope="module")
def clip(tmp_path_factory):
    """synthetic_track() exported to a .vrma with the command line, as the user would."""
    folder = tmp_path_factory.mktemp("vrma")
    assert main(["export", str(write_track_csv(folder)), "-o", str(folder / "clip.vrma")]) == 0
    return folder / "clip.vrma"


def test_vrma_holds_the_gaze_as_lookat_and_the_blink_as_an_expression(clip):
    document, buffers = read_vrma(clip)
    behaviour = bake(synthetic_track(), 60.0)
    extension = document["extensions"]["VRMC_vrm_animation"]
    assert document["extensionsUsed"] == ["VRMC_vrm_animation"] and "extensionsRequired" not in document
    assert extension["specVersion"] == "1.0" and "humanoid" not in extension
    names = [node["name"] for node in document["nodes"]]
    assert names == ["lookAt", "blink", "blinkLeft", "blinkRight"]
    assert extension["lookAt"] == {"node": 0}
    assert extension["expressions"] == {"preset": {name: {"node": i} for i, name in enumerate(names) if i}}
    assert document["scenes"][document["scene"]]["nodes"] == [0, 1, 2, 3]
    # UniVRM drops the expression channels' nodes by channel index: they come last, in node order
    assert [c["target"]["node"] for c in document["animations"][0]["channels"]] == [0, 1, 2, 3]

    times, rotation, channel, sampler = channel_values(document, buffers, "lookAt")
    assert channel["target"]["path"] == "rotation" and sampler["interpolation"] == "LINEAR"
    np.testing.assert_allclose(times, np.arange(len(behaviour.times)) / 60.0, atol=1e-6)
    x, y, z, w = rotation.astype(float).T  # read back as the spec says: extrinsic ZXY Euler angles, no roll
    yaw = np.degrees(np.arctan2(2 * (x * z + w * y), 1 - 2 * (x * x + y * y)))
    about_x = np.degrees(np.arcsin(np.clip(2 * (w * x - y * z), -1, 1)))
    roll = np.degrees(np.arctan2(2 * (x * y + w * z), 1 - 2 * (x * x + z * z)))
    np.testing.assert_allclose(yaw, behaviour.yaw, atol=1e-4)
    np.testing.assert_allclose(about_x, -behaviour.pitch, atol=1e-4)  # a turn about +X by +a looks down by a
    np.testing.assert_allclose(roll, 0.0, atol=1e-4)
    for name, expected in (("blink", behaviour.closure), ("blinkLeft", 0.0), ("blinkRight", 0.0)):
        _, translation, channel, sampler = channel_values(document, buffers, name)
        assert channel["target"]["path"] == "translation" and sampler["interpolation"] == "LINEAR"
        np.testing.assert_allclose(translation[:, 0], expected, atol=1e-6)
        assert not translation[:, 1:].any()
    assert behaviour.closure.max() == pytest.approx(1.0)


@pytest.fixture(scope="module")
def head_clip(tmp_path_factory):
    """head_track() exported to a .vrma with the command line."""
    folder = tmp_path_factory.mktemp("vrma_head")
    (folder / "head.csv").write_bytes(track_csv_bytes(head_track()))
    assert main(["export", str(folder / "head.csv"), "-o", str(folder / "head.vrma")]) == 0
    return folder / "head.vrma"


def test_a_turning_head_is_the_humanoid_head_bone_and_nothing_else_moves(head_clip, clip):
    """The head rides on the VRM humanoid's head bone in a T-pose skeleton of the bones VRM requires; only the
    head is animated, so a body animation beside it keeps every other bone; the lookAt and blinks are as without."""
    document, buffers = read_vrma(head_clip)
    extension = document["extensions"]["VRMC_vrm_animation"]
    bones = {name: ref["node"] for name, ref in extension["humanoid"]["humanBones"].items()}
    assert set(bones) == set(REQUIRED_BONES)
    for node in bones.values():  # the rest pose is the T-pose: no rotation, no scale
        assert not {"rotation", "scale", "matrix"} & set(document["nodes"][node])
    channels = document["animations"][0]["channels"]
    moved = {c["target"]["node"] for c in channels} & set(bones.values())
    assert moved == {bones["head"]}
    assert [c["target"]["path"] for c in channels if c["target"]["node"] == bones["head"]] == ["rotation"]
    # UniVRM's rule stays: the expression nodes come last, in channel order
    names = [node["name"] for node in document["nodes"]]
    assert names[-3:] == ["blink", "blinkLeft", "blinkRight"]
    assert [c["target"]["node"] for c in channels][-3:] == [len(names) - 3, len(names) - 2, len(names) - 1]

    track, behaviour = read_back(head_clip), bake(head_track(), 60.0)
    expected = angles_to_directions(behaviour.head_yaw, behaviour.head_pitch)
    played = angles_to_directions(track.head_yaw_deg, track.head_pitch_deg)
    assert np.degrees(np.arccos(np.clip(np.sum(expected * played, axis=1), -1, 1))).max() < 0.01
    assert track.head_yaw_deg.max() == pytest.approx(25.0, abs=0.1)
    plain = read_back(clip)
    assert plain.head_yaw_deg is None
    np.testing.assert_allclose(track.x, plain.x, atol=1e-6)  # the lookAt is the gaze in the head, as before
    np.testing.assert_array_equal(track.blink, plain.blink)


def test_vrma_passes_the_khronos_validator(clip):
    reason = khronos.unavailable_reason()
    require(reason is None, f"the Khronos glTF-Validator ({reason})")
    report = FileReport(str(clip))
    assert khronos.check(clip, report)
    assert report.count("error") == 0 and report.count("warning") == 0, report.text()


def test_validate_command_takes_a_vrma(clip, head_clip, capsys):
    assert main(["validate", str(clip)]) == 0
    assert "lookAt.rotation" in capsys.readouterr().out
    assert main(["validate", str(head_clip)]) == 0
    said = capsys.readouterr().out
    assert "0 errors, 0 warnings" in said and "15 human bones" in said and "head.rotation" in said


def test_bad_vrma_options_get_one_line_and_nothing_written(tmp_path, capsys):
    track = write_track_csv(tmp_path)
    for options in (["-o", "x.vrma", "--anim-only"], ["-o", "x.usda", "--format", "usda,vrma", "--anim-only"]):
        assert main(["export", str(track), *[str(tmp_path / o) if o.startswith("x.") else o for o in options]]) == 2
        assert capsys.readouterr().err.strip().count("\n") == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["track.csv"]


def test_a_vrm_character_gets_its_vrma_and_the_user_is_told_which_plays_where(avatar_files, tmp_path, capsys):
    track = write_track_csv(tmp_path)
    out = tmp_path / "gaze.vrm"
    assert main(["export", str(track), "--rig", str(avatar_files["vrm1"]), "-o", str(out)]) == 0
    said = capsys.readouterr().out
    assert out.is_file() and out.with_suffix(".vrma").is_file()
    assert f"play {out.with_suffix('.vrma')} in VRM runtimes" in said and "plain glTF players and Blender" in said
    assert out.with_suffix(".vrma").read_bytes() == (tmp_path / "gaze.vrma").read_bytes()
    assert main(["validate", str(out)]) == 0  # the .vrm it wrote is checked as the GLB it is
    assert main(["export", str(track), "--rig", str(avatar_files["vrm1"]), "-o", str(out), "--format", "glb"]) == 2


@pytest.mark.parametrize("rig", ["reference", "vrm1"])
def test_an_export_bakes_the_track_once_for_every_output(rig, avatar_files, tmp_path, monkeypatch, capsys):
    """The .vrma, the .glb/.usda curves or the character's copy play the same frames, baked once."""
    from gazeexport.animation import animate

    baked = []
    monkeypatch.setattr(animate, "bake", lambda *args, **kwargs: baked.append(1) or bake(*args, **kwargs))
    track = write_track_csv(tmp_path)
    if rig == "reference":
        options = ["-o", str(tmp_path / "gaze.glb"), "--format", "glb,usda,vrma,csv"]
    else:
        options = ["--rig", str(avatar_files[rig]), "-o", str(tmp_path / "gaze.vrm")]
    assert main(["export", str(track), *options]) == 0
    assert len(baked) == 1
    assert (tmp_path / "gaze.vrma").is_file()


def play(avatar, vrma, times, looks) -> dict:
    """The three-vrm probe's report (tests/clients/threevrm_probe.mjs)."""
    require(
        chromium_available() and (REPO / "node_modules" / "@pixiv" / "three-vrm-animation").is_dir(),
        "node, Debian's chromium and npm packages three, playwright-core, @pixiv/three-vrm(-animation)",
    )
    command = [
        "node",
        str(CLIENTS / "threevrm_probe.mjs"),
        str(avatar),
        str(vrma),
        json.dumps(times),
        json.dumps(looks),
    ]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=REPO)
    assert result.returncode == 0, result.stderr[-2000:]
    return json.loads(result.stdout)


@pytest.mark.parametrize("family", ["vrm0", "vrm1"])
def test_three_vrm_plays_the_vrma_as_its_own_lookat_and_blinks(family, avatar_files, tmp_path):
    avatar = avatar_files[family]
    out = tmp_path / f"{family}_gaze.vrm"
    assert main(["export", str(write_track_csv(tmp_path)), "--rig", str(avatar), "-o", str(out)]) == 0
    track, behaviour = synthetic_track(), bake(synthetic_track(), 60.0)
    runs = blink_runs(track.time, track.blink)  # (start, end) s; synthetic_track() starts at 0
    middles = [int(round((start + end) / 2 * 60)) for start, end in runs]
    far = np.all((behaviour.times[:, None] < runs[:, 0] - 0.3) | (behaviour.times[:, None] > runs[:, 1] + 0.3), axis=1)
    away = [f for f in range(0, len(behaviour.times), 6) if far[f]]
    frames = sorted(set(middles + away))
    looks = [[float(behaviour.yaw[f]), float(-behaviour.pitch[f])] for f in frames]  # three-vrm's pitch is + down
    report = play(avatar, out.with_suffix(".vrma"), [float(behaviour.times[f]) for f in frames], looks)
    assert report["meta_version"] == family[-1]
    assert not [line for line in report["console"] if line.startswith("console.error")], report["console"]
    assert report["animated_bones"] == []  # no head turn: the clip leaves every bone to the app
    truth = truth_of(avatar)
    head = np.stack([truth["left"], truth["up"], truth["forward"]])  # scene -> the avatar's left, up, forward
    worst, turned, weights = 0.0, 0.0, {"middle": [], "away": []}
    for frame, sample in zip(frames, report["samples"]):
        for side in ("left", "right"):
            seen, own = np.array(sample["eyes"][side]), np.array(sample["reference_eyes"][side])
            worst = max(worst, angle_deg(seen, own))
            turned = max(turned, angle_deg(own, truth["forward"]))
            local = head @ own
            if abs(behaviour.yaw[frame]) > 5 and abs(local[0]) > 1e-3:
                assert np.sign(local[0]) == np.sign(behaviour.yaw[frame])  # + yaw: toward the avatar's left
            if abs(behaviour.pitch[frame]) > 5 and abs(local[1]) > 1e-3:
                assert np.sign(local[1]) == np.sign(behaviour.pitch[frame])  # + pitch: up
        weights["middle" if frame in middles else "away"].append(sample["expressions"]["blink"])
        assert sample["expressions"]["blinkLeft"] == sample["expressions"]["blinkRight"] == 0
    print(
        f"{family}: {report['client']}: worst eye angle {worst:.1e} deg (eyes turned up to {turned:.2f} deg), blink "
        f"mid-blink min {min(weights['middle']):.3f}, away max {max(weights['away']):.3f}, {len(frames)} frames"
    )
    assert worst <= ANGLE_TOLERANCE_DEG
    assert turned > 1.0  # the eyes really moved (the avatars map 90 deg of gaze onto 8-10 deg of eye)
    assert len(weights["middle"]) == 2 and min(weights["middle"]) >= CLOSED
    assert len(weights["away"]) > 10 and max(weights["away"]) <= OPEN


@pytest.mark.parametrize("family", ["vrm0", "vrm1"])
def test_three_vrm_turns_the_avatars_head_with_the_eyes_in_it(family, avatar_files, head_clip):
    """three-vrm plays the .vrma's head bone on the avatar: the head points where the track's head turn says
    (in the avatar's own left, up and forward), and the eyes sit in the turned head as its own lookAt puts them."""
    avatar, behaviour = avatar_files[family], bake(head_track(), 60.0)
    frames = [0, 60, 120, 180, len(behaviour.times) - 1]
    looks = [[float(behaviour.yaw[f]), float(-behaviour.pitch[f])] for f in frames]  # three-vrm's pitch is + down
    report = play(avatar, head_clip, [float(behaviour.times[f]) for f in frames], looks)
    assert not [line for line in report["console"] if line.startswith("console.error")], report["console"]
    assert report["animated_bones"] == ["head"]  # a body animation played beside it keeps every other bone
    truth = truth_of(avatar)
    axes = np.stack([truth["left"], truth["up"], truth["forward"]])  # the avatar's left, up, forward -> scene
    head_error = eye_error = 0.0
    for frame, sample in zip(frames, report["samples"]):
        expected = angles_to_directions(behaviour.head_yaw[[frame]], behaviour.head_pitch[[frame]])[0] @ axes
        head_error = max(head_error, angle_deg(sample["head"], expected))
        for side in ("left", "right"):
            eye_error = max(eye_error, angle_deg(sample["eyes_in_head"][side], sample["reference_eyes"][side]))
    print(f"{family}: {report['client']}: head off by {head_error:.3f} deg, eyes in it by {eye_error:.3f} deg")
    assert head_error <= ANGLE_TOLERANCE_DEG and eye_error <= ANGLE_TOLERANCE_DEG
    turned = report["samples"][2]["head"]  # mid-clip: 25 deg to the avatar's left and 10 deg down
    assert angle_deg(turned, truth["forward"]) > 20 and np.dot(turned, truth["left"]) > 0.3
