"""Gaze geometry, blink profile, filter and the animate step."""

import numpy as np
import pytest

from gazeexport.animation.animate import animate, frame_times
from gazeexport.core.blink import CLOSE_S, LEAD_S, OPEN_S, PUPIL_COVERED, blink_runs, eyelid_weights
from gazeexport.core.filter import PEAK_VELOCITY_DEG_S, filter_gaze
from gazeexport.core.gaze import converge, device_to_angles, device_to_directions, look_rotations
from gazeexport.core.rotation import quaternion_matrix
from gazeexport.core.track import GazeTrack
from helpers.tracks import synthetic_track
from rigs import load_rig


def test_device_space_to_head_space():
    d = device_to_directions(np.array([0.5, 0.0, 1.0, 0.5, 0.5]), np.array([0.5, 0.5, 0.5, 0.0, 1.0]))
    t30, t23 = np.tan(np.radians(30)), np.tan(np.radians(23))
    expected = np.array([[0, 0, 1], [t30, 0, 1], [-t30, 0, 1], [0, t23, 1], [0, -t23, 1]], float)
    np.testing.assert_allclose(d, expected / np.linalg.norm(expected, axis=1, keepdims=True), atol=1e-12)
    yaw, pitch = device_to_angles(np.array([0.0]), np.array([0.0]))  # image top-left: up and to the character's left
    assert yaw[0] == pytest.approx(30.0) and pitch[0] > 0


def test_look_rotation_turns_plus_z_onto_direction_without_roll():
    rng = np.random.default_rng(1)
    d = device_to_directions(rng.uniform(0, 1, 200), rng.uniform(0, 1, 200))
    q = look_rotations(d)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    for qi, di in zip(q, d):
        rotation = quaternion_matrix(qi)
        np.testing.assert_allclose(rotation @ [0, 0, 1], di, atol=1e-12)
        assert abs((rotation @ [1, 0, 0])[1]) < 1e-12  # the eye's x axis stays level: no roll
    assert np.all(np.einsum("ij,ij->i", q[1:], q[:-1]) >= 0)


def test_eyes_converge_at_focus_distance():
    rig = load_rig("reference")
    centres = {name: rig.joint_position(name) for name in ("LeftEye", "RightEye")}
    eyes = converge(np.array([[0.0, 0.0, 1.0]]), centres, 1.5)
    assert eyes["LeftEye"][0, 0] < 0 < eyes["RightEye"][0, 0]  # both turn inward
    vergence = np.degrees(np.arccos(eyes["LeftEye"][0] @ eyes["RightEye"][0]))
    assert vergence == pytest.approx(2 * np.degrees(np.arctan(0.031 / 1.5)), abs=1e-9)


def test_blink_profile_is_physiological():
    times = frame_times(2.0, 1000.0)
    weights = eyelid_weights(blink_runs(np.array([0.0, 0.5, 0.6, 2.0]), np.array([0, 1, 0, 0])), times)
    moving = np.flatnonzero(weights > 0)
    assert times[moving[0]] == pytest.approx(0.5 - LEAD_S, abs=0.002)  # closing starts before the flag
    assert weights[np.searchsorted(times, 0.5)] >= PUPIL_COVERED  # the pupil is covered once flagged
    closed = np.flatnonzero(weights == 1.0)
    assert times[closed[0]] == pytest.approx(0.5 - LEAD_S + CLOSE_S, abs=0.002)  # fully closed after 80 ms
    assert times[closed[-1]] == pytest.approx(0.6, abs=0.002)  # held until the flag drops
    assert times[moving[-1]] == pytest.approx(0.6 + OPEN_S, abs=0.002)  # open over 150 ms
    assert 1.5 <= OPEN_S / CLOSE_S <= 2.0  # reopening 1.5-2 x slower than closing
    assert np.abs(np.diff(weights)).max() < 1.6 / (CLOSE_S * 1000)  # a smooth ramp, never a jump


@pytest.mark.parametrize("frames", [3, 4, 6, 9, 30])
def test_lids_cover_the_pupil_on_every_flagged_frame(frames):
    times = frame_times(2.0, 60.0)
    flags = np.zeros(len(times), np.uint8)
    flags[40 : 40 + frames] = 1
    weights = eyelid_weights(blink_runs(times, flags), times)
    assert weights[flags == 1].min() >= PUPIL_COVERED
    assert weights[39] > 0  # already closing on the frame before the flag
    if frames >= 6:  # 100 ms or more: fully closed in the middle
        assert weights[40 + frames // 2] == 1.0


def test_short_blink_still_closes_fully():
    weights = eyelid_weights(np.array([[0.1, 0.13]]), frame_times(1.0, 60.0))
    assert weights.max() > 0.95 and np.abs(np.diff(weights)).max() < 0.4


def test_filter_removes_spikes_and_jitter_and_keeps_saccades():
    fps, rng = 60.0, np.random.default_rng(3)
    clean = np.where(np.arange(240) < 120, -5.0, 10.0)  # a 15 degree saccade at frame 120
    yaw = clean + rng.normal(0, 0.3, 240)
    yaw[60] += 25.0  # a one-frame tracker spike
    filtered, _ = filter_gaze(yaw, np.zeros(240), fps)
    assert np.abs(filtered[50:70] - clean[50:70]).max() < 0.6
    assert np.std(filtered[20:100] - clean[20:100]) < 0.5 * np.std(yaw[20:100] - clean[20:100]) - 0.02
    assert filtered[118] < -4 and filtered[122] > 9  # the saccade stays within a couple of frames
    assert np.abs(np.diff(filtered)).max() <= PEAK_VELOCITY_DEG_S / fps + 1e-9


def test_unfiltered_animation_follows_the_track_exactly():
    rig, track = load_rig("reference"), synthetic_track()
    curves = animate(track, rig, fps=60.0, smooth=False)
    centres = {name: rig.joint_position(name) for name in ("LeftEye", "RightEye")}
    expected = converge(device_to_directions(track.x, track.y), centres, 1.5)
    for joint, q in curves.rotations.items():
        looked = np.array([quaternion_matrix(qi) @ [0, 0, 1] for qi in q])
        np.testing.assert_allclose(looked, expected[joint], atol=1e-9)
    low, high = rig.pupil_range_mm
    np.testing.assert_allclose(curves.weights["pupilDilateLeft"], (track.pupil_mm - low) / (high - low), atol=1e-12)
    assert len(curves) == len(track) and curves.times[1] == pytest.approx(1 / 60)


def test_lids_follow_vertical_gaze_and_give_way_to_blinks():
    time = np.arange(0, 1, 1 / 60)
    down = GazeTrack(time, np.full(60, 0.5), np.full(60, 0.95), np.full(60, 4.0), (time > 0.5).astype(int))
    curves = animate(down, load_rig("reference"), smooth=False)
    assert curves.weights["eyeLookDownLeft"][0] > 0.7 and curves.weights["eyeLookUpLeft"].max() == 0.0
    closed = curves.weights["eyeBlinkLeft"] == 1.0
    assert closed.any() and np.all(curves.weights["eyeLookDownLeft"][closed] == 0.0)


def test_frames_cover_the_duration():
    assert frame_times(1.0, 60.0)[-1] == 1.0 and len(frame_times(1.0, 60.0)) == 61
    assert len(frame_times(0.99, 30.0)) == 30
