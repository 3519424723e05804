"""Real clients play our files: Blender 4.5's glTF and USD importers, three.js in headless Chromium.

Each probe (tests/clients/) imports a file, evaluates the animation at given times and
reports the deformed pupil centroids and morph target weights. At every probed frame the
eyes must point where the track says (the issue allows 0.5 degrees; we hold 0.05, which also
catches a one-frame offset) and the weights must be the written ones within 0.02.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gazeexport.animation.animate import animate
from gazeexport.core.gaze import converge, device_to_directions
from gazeexport.core.hoppe import read_participant
from gazeexport.core.rotation import quaternion_matrix
from gazeexport.core.track import track_csv_bytes
from helpers.probes import ANGLE_TOLERANCE_DEG, CLIENT_FORMATS, WEIGHT_TOLERANCE, export, probe
from helpers.tracks import focus_track, head_track, synthetic_track
from rigs import load_rig


def probe_frames(curves) -> list[int]:
    """Frames to check: the first, the last, both sides of a saccade, and mid-blink frames."""
    blinking = np.flatnonzero((curves.weights["eyeBlinkLeft"] > 0.05) & (curves.weights["eyeBlinkLeft"] < 0.95))
    steps = np.linalg.norm(np.diff(curves.rotations["LeftEye"], axis=0), axis=1)
    jump = int(np.argmax(steps))
    return sorted(
        {0, len(curves) - 1, jump, jump + 1, *blinking[:: max(1, len(blinking) // 4)][:4].tolist(), len(curves) // 3}
    )


def check_client(client: str, path: Path, track) -> None:
    rig = load_rig("reference")
    curves = animate(track, rig, smooth=False)
    frames = probe_frames(curves)
    assert any(0.05 < curves.weights["eyeBlinkLeft"][f] < 0.95 for f in frames)  # the probe sees lids moving
    samples = probe(client, path, [float(curves.times[f]) for f in frames])
    centres = {name: rig.joint_position(name) for name in ("LeftEye", "RightEye")}
    at = curves.times[frames] + track.time[0]  # where the track is at the probed frames
    directions = device_to_directions(np.interp(at, track.time, track.x), np.interp(at, track.time, track.y))
    for index, (frame, sample) in enumerate(zip(frames, samples)):
        expected = converge(directions[[index]], centres, 1.5)
        for side, joint in (("left", "LeftEye"), ("right", "RightEye")):
            seen = np.array(sample["pupils"][side]) - centres[joint]
            cosine = seen @ expected[joint][0] / np.linalg.norm(seen)
            angle = np.degrees(np.arccos(np.clip(cosine, -1, 1)))
            assert angle < ANGLE_TOLERANCE_DEG, f"{client}: {joint} off by {angle:.3f} deg at frame {frame}"
        for target, values in curves.weights.items():
            assert sample["weights"][target] == pytest.approx(values[frame], abs=WEIGHT_TOLERANCE), (
                f"{client}: {target} at frame {frame}"
            )


@pytest.fixture(scope="module")
def synthetic_files(tmp_path_factory):
    track, folder = synthetic_track(duration_s=4.0), tmp_path_factory.mktemp("synthetic")
    (folder / "synthetic.csv").write_bytes(track_csv_bytes(track))
    return track, export(folder, "synthetic", str(folder / "synthetic.csv"))


@pytest.fixture(scope="module")
def hoppe_files(tmp_path_factory, hoppe_root):
    track, _ = read_participant(hoppe_root, 12, 60.0, 30.0)
    source = ["--hoppe", str(hoppe_root), "--participant", "12", "--start", "60", "--duration", "30"]
    return track, export(tmp_path_factory.mktemp("hoppe"), "p12", *source)


@pytest.mark.parametrize("client, fmt", CLIENT_FORMATS)
def test_client_plays_synthetic_track(client, fmt, synthetic_files):
    track, files = synthetic_files
    check_client(client, files[fmt], track)


@pytest.mark.parametrize("client, fmt", CLIENT_FORMATS)
def test_client_plays_recorded_participant(client, fmt, hoppe_files):
    track, files = hoppe_files
    check_client(client, files[fmt], track)


@pytest.mark.parametrize("usd", ["usda", "usdc", "usdz"])
def test_gltf_and_usd_agree_frame_by_frame_in_blender(usd, synthetic_files):
    """The same Curves read back through Blender's glTF and USD importers: every frame."""
    track, files = synthetic_files
    times = [k / 60 for k in range(len(track))]
    centres = {
        side: load_rig("reference").joint_position(joint)
        for side, joint in (("left", "LeftEye"), ("right", "RightEye"))
    }
    for frame, (a, b) in enumerate(zip(probe("blender", files["glb"], times), probe("blender", files[usd], times))):
        for side, centre in centres.items():
            da, db = (np.array(s["pupils"][side]) - centre for s in (a, b))
            angle = np.degrees(np.arccos(np.clip(da @ db / np.linalg.norm(da) / np.linalg.norm(db), -1, 1)))
            assert angle < 0.01, f"{side} eye: glTF and {usd} differ by {angle:.4f} deg at frame {frame}"
        assert a["weights"].keys() == b["weights"].keys()
        for name, value in a["weights"].items():
            assert b["weights"][name] == pytest.approx(value, abs=1e-4), f"{name} at frame {frame}"


def exported(tmp_path_factory, name: str, track) -> tuple:
    """(track, format -> file): the track written as a CSV and exported like the others."""
    folder = tmp_path_factory.mktemp(name)
    (folder / f"{name}.csv").write_bytes(track_csv_bytes(track))
    return track, export(folder, name, str(folder / f"{name}.csv"))


def played_quarters(client: str, path: Path, track) -> tuple:
    """(curves, {eye joint: rest centre}, [(frame, probe sample)]) at the start, quarters and end of the track."""
    rig = load_rig("reference")
    curves = animate(track, rig, smooth=False)
    frames = sorted({0, len(curves) // 4, len(curves) // 2, 3 * len(curves) // 4, len(curves) - 1})
    samples = probe(client, path, [float(curves.times[f]) for f in frames])
    return curves, {name: rig.joint_position(name) for name in ("LeftEye", "RightEye")}, list(zip(frames, samples))


@pytest.fixture(scope="module")
def head_files(tmp_path_factory):
    return exported(tmp_path_factory, "head", head_track())


@pytest.mark.parametrize("client, fmt", CLIENT_FORMATS)
def test_client_turns_the_head_with_the_eyes_in_it(client, fmt, head_files):
    """The played pupils sit where the head's rotation carries the eyes' gaze: world = head x eyes."""
    track, files = head_files
    curves, centres, samples = played_quarters(client, files[fmt], track)
    for frame, sample in samples:
        head = quaternion_matrix(curves.rotations["Head"][frame])
        in_head = converge(device_to_directions(track.x[[frame]], track.y[[frame]]), centres, 1.5)
        for side, joint in (("left", "LeftEye"), ("right", "RightEye")):
            seen = np.array(sample["pupils"][side]) - head @ centres[joint]
            expected = head @ in_head[joint][0]
            angle = np.degrees(np.arccos(np.clip(seen @ expected / np.linalg.norm(seen), -1, 1)))
            assert angle < ANGLE_TOLERANCE_DEG, f"{client} {fmt}: {joint} off by {angle:.3f} deg at frame {frame}"
    assert np.degrees(2 * np.arccos(abs(curves.rotations["Head"][len(curves) // 2][3]))) > 20  # it did turn


@pytest.fixture(scope="module")
def focus_files(tmp_path_factory):
    return exported(tmp_path_factory, "focus", focus_track())


@pytest.mark.parametrize("client, fmt", CLIENT_FORMATS)
def test_client_converges_the_eyes_where_the_track_focuses(client, fmt, focus_files):
    """A track's focus_m column moves where both eyes converge: each played eye points at the point that far
    along the gaze, from 0.25 m (the eyes 7 deg inward each) out to 4 m."""
    track, files = focus_files
    _, centres, samples = played_quarters(client, files[fmt], track)
    inward = []
    for frame, sample in samples:
        directions = device_to_directions(track.x[[frame]], track.y[[frame]])
        expected = converge(directions, centres, track.focus_m[frame])
        for side, joint in (("left", "LeftEye"), ("right", "RightEye")):
            seen = np.array(sample["pupils"][side]) - centres[joint]
            angle = np.degrees(np.arccos(np.clip(seen @ expected[joint][0] / np.linalg.norm(seen), -1, 1)))
            assert angle < ANGLE_TOLERANCE_DEG, f"{client} {fmt}: {joint} off by {angle:.3f} deg at frame {frame}"
        left, right = (
            np.array(sample["pupils"][s]) - centres[j] for s, j in (("left", "LeftEye"), ("right", "RightEye"))
        )
        inward.append(np.degrees(np.arccos(left @ right / np.linalg.norm(left) / np.linalg.norm(right))))
    assert inward[0] > 10 and inward[2] < 1.5  # the vergence angle: about 14 deg at 0.25 m, under 1 deg at 4 m
