"""`sample --look-at ... --head`: the head joins large shifts, the eyes counter-rotate, and the played file's
head and eyes together hold each target, also beyond the eyes' own field."""

import numpy as np
import pytest

from gan.events.head import EYES_REACH_DEG, HEAD_FREE_DEG, head_share_deg, minimum_jerk
from gazeexport.animation.clip import read_clip
from gazeexport.cli import main
from gazeexport.core.gaze import angles_to_directions, device_to_angles
from gazeexport.core.targets import read_look_at_csv
from gazeexport.core.track import read_track_csv

TARGETS = "time,yaw_deg,pitch_deg\n0,0,0\n2,45,5\n4.5,-50,-10\n7,10,0\n"


def world_gaze(clip) -> np.ndarray:
    """(N, 3) where the eyes look in the head's rest frame: the eyes' direction turned by the head (Fick yaw then
    pitch, gazeexport.core.gaze.look_rotations)."""
    x, y, z = angles_to_directions(*device_to_angles(clip.x, clip.y)).T
    yaw, pitch = np.radians(clip.head_yaw_deg), np.radians(clip.head_pitch_deg)
    y, z = np.cos(pitch) * y + np.sin(pitch) * z, -np.sin(pitch) * y + np.cos(pitch) * z
    x, z = np.cos(yaw) * x + np.sin(yaw) * z, -np.sin(yaw) * x + np.cos(yaw) * z
    return np.stack([x, y, z], axis=1)


@pytest.fixture(scope="module")
def played(tmp_path_factory):
    folder = tmp_path_factory.mktemp("head")
    (folder / "targets.csv").write_text(TARGETS)
    out = folder / "head.glb"
    args = ["sample", "--ocean", "HMLHL", "--duration", "9s", "--seed", "1", "--look-at", str(folder / "targets.csv")]
    assert main([*args, "--head", "--attention", "1", "-o", str(out), "--format", "glb,usda,csv"]) == 0
    return folder, read_clip(out), read_look_at_csv(folder / "targets.csv")


def test_head_and_eyes_hold_each_target_while_the_head_turns(played):
    _, clip, targets = played
    row = np.searchsorted(targets.time, clip.time, side="right") - 1
    aim = angles_to_directions(*device_to_angles(targets.x[row], targets.y[row]))
    error = np.degrees(np.arccos(np.clip(np.sum(world_gaze(clip) * aim, axis=1), -1.0, 1.0)))
    clear = np.convolve(clip.blink, np.ones(13), "same") == 0
    for k in range(1, len(targets)):
        mine = row == k
        arrived = clip.time[mine][np.argmax(error[mine] < 2.0)]
        assert arrived - targets.time[k] <= 0.8
        held = mine & clear & (clip.time > arrived + 0.05)  # includes the head still turning: the eyes counter-rotate
        assert np.percentile(error[held], 95) <= 1.0, k
        head_speed = np.abs(np.diff(clip.head_yaw_deg[mine])) * 60
        assert head_speed.max() > 30  # the head moved for these large shifts, and not instantly
        assert head_speed.max() < 400


def test_the_head_takes_a_share_growing_with_the_shift_and_the_eyes_stay_in_range(played):
    _, clip, _ = played
    assert head_share_deg(HEAD_FREE_DEG) == 0 and head_share_deg(40.0) > head_share_deg(30.0) > 0
    assert minimum_jerk(np.array([0.0, 0.5, 1.0])).tolist() == [0.0, 0.5, 1.0]
    eye_yaw, eye_pitch = device_to_angles(clip.x, clip.y)
    assert np.abs(eye_yaw).max() <= 30.0 + 1e-6 and np.abs(eye_pitch).max() <= 23.0 + 1e-6
    end = clip.time >= 6.5  # settled on the -50 deg target: the head carries what the eyes cannot
    assert clip.head_yaw_deg[end][0] == pytest.approx(-50 + EYES_REACH_DEG[0], abs=1.0)


def test_the_head_is_in_the_usd_and_the_track_csv(played):
    folder, clip, _ = played
    track = read_track_csv(folder / "head.csv")
    assert track.has_head and np.abs(track.head_yaw_deg).max() > 15
    from pxr import Usd, UsdSkel

    stage = Usd.Stage.Open(str(folder / "head.usda"))
    animation = next(UsdSkel.Animation(prim) for prim in stage.Traverse() if prim.IsA(UsdSkel.Animation))
    joints = list(animation.GetJointsAttr().Get())
    assert "Head" in joints
    turned = animation.GetRotationsAttr().Get(4.0 * stage.GetTimeCodesPerSecond())[joints.index("Head")]
    assert np.degrees(2 * np.arccos(min(1.0, abs(turned.GetReal())))) > 10  # the head is turned at 4 s


def test_head_needs_targets_and_the_built_in_head(tmp_path, capsys):
    (tmp_path / "t.csv").write_text(TARGETS)
    base = ["sample", "--ocean", "HMLHL", "--duration", "3s"]
    assert main([*base, "--head", "-o", str(tmp_path / "a.glb")]) == 2
    assert "give --look-at too" in capsys.readouterr().err
    assert main([*base, "--look-at", str(tmp_path / "t.csv"), "-o", str(tmp_path / "b.glb")]) == 2
    assert "add --head" in capsys.readouterr().err  # 45 deg is beyond the eyes alone
    assert not any(tmp_path.glob("*.glb"))


def test_the_documented_command_makes_valid_files(tmp_path, capsys):
    from gazeexport.validate import validate_file
    from helpers.tools import REPO

    args = ["sample", "--ocean", "HMLHL", "--duration", "10s", "--look-at", str(REPO / "examples" / "look_at_wide.csv")]
    assert main([*args, "--head", "-o", str(tmp_path / "directed.glb"), "--format", "glb,usda,csv"]) == 0
    capsys.readouterr()
    for name in ("directed.glb", "directed.usda"):
        assert validate_file(tmp_path / name).count("error") == 0
