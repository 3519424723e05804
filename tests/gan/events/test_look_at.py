"""Directed gaze (`sample --look-at`): the targets file, holding targets as the exported file plays them,
latencies at target changes, glances at the asked share, and bad input."""

import numpy as np
import pytest

from gan.events.directed import LATENCY_BOUNDS_S, glance_odds
from gazeexport.animation.clip import read_clip
from gazeexport.cli import main
from gazeexport.core.errors import InputError
from gazeexport.core.gaze import device_to_angles
from gazeexport.core.targets import read_look_at_csv
from helpers.tools import REPO

TARGETS = [(0.0, 0.5, 0.5), (3.0, 0.2, 0.4), (6.0, 0.8, 0.6), (9.0, 0.45, 0.3), (12.0, 0.6, 0.55)]
SETTLE_S = 0.6  # after a change: latency, primary and corrective saccades


def write_targets(path, rows=TARGETS):
    path.write_text("time,x,y\n" + "".join(f"{t},{x},{y}\n" for t, x, y in rows))
    return path


def played(tmp_path, capsys, *options, seed=3, duration="15s"):
    """The gaze error (deg) of every frame the .glb plays against its target, and the played clip."""
    targets = write_targets(tmp_path / "targets.csv")
    out = tmp_path / f"directed_{seed}.glb"
    status = main(
        [
            "sample",
            "--ocean",
            "HMLHL",
            "--duration",
            duration,
            "--seed",
            str(seed),
            "--look-at",
            str(targets),
            "-o",
            str(out),
            *options,
        ]
    )
    capsys.readouterr()
    assert status == 0
    clip = read_clip(out)
    rows = read_look_at_csv(targets)
    index = np.searchsorted(rows.time, clip.time, side="right") - 1
    yaw, pitch = device_to_angles(clip.x, clip.y)
    target_yaw, target_pitch = device_to_angles(rows.x[index], rows.y[index])
    return np.hypot(yaw - target_yaw, pitch - target_pitch), clip, rows


def settled(clip, rows) -> np.ndarray:
    """Frames at least SETTLE_S after the latest target change and clear of blinks by 0.1 s."""
    since = clip.time - rows.time[np.searchsorted(rows.time, clip.time, side="right") - 1]
    near_blink = np.convolve(clip.blink > 0, np.ones(13), "same") > 0
    return (since >= SETTLE_S) & ~near_blink


def test_full_attention_holds_each_target_within_a_degree(tmp_path, capsys):
    for seed in (1, 2, 3):
        error, clip, rows = played(tmp_path, capsys, "--attention", "1", seed=seed)
        kept = settled(clip, rows)
        assert kept.mean() > 0.6
        assert np.percentile(error[kept], 95) <= 1.0, seed
        assert np.std(np.diff(clip.x[kept])) > 0  # held, never frozen


def test_the_eyes_leave_for_a_new_target_after_a_saccadic_latency(tmp_path, capsys):
    error, clip, rows = played(tmp_path, capsys, "--attention", "1")
    yaw, pitch = device_to_angles(clip.x, clip.y)
    for change in rows.time[1:]:
        at = int(np.searchsorted(clip.time, change))
        moved = np.hypot(yaw[at:] - yaw[at], pitch[at:] - pitch[at]) > 1.0
        left_s = clip.time[at + int(np.argmax(moved))] - change
        assert LATENCY_BOUNDS_S[0] - 0.02 <= left_s <= LATENCY_BOUNDS_S[1] + 0.05
        arrived = clip.time[at + int(np.argmax(error[at:] < 2.0))] - change
        assert arrived <= SETTLE_S


def test_glances_take_the_share_attention_leaves(tmp_path, capsys):
    shares = []
    for seed in (1, 2, 3, 4):
        error, clip, rows = played(tmp_path, capsys, "--attention", "0.75", seed=seed, duration="15s")
        kept = settled(clip, rows)
        shares.append(np.mean(error[kept] < 2.0))
    assert 0.55 <= np.mean(shares) <= 0.9
    assert glance_odds(0.75) == (pytest.approx(1 / 3), 0.0) and glance_odds(0.25) == (1.0, pytest.approx(2 / 3))


def test_same_seed_same_bytes(tmp_path, capsys):
    _, first, _ = played(tmp_path, capsys, seed=5)
    _, second, _ = played(tmp_path, capsys, "--force", seed=5)
    assert np.array_equal(first.x, second.x) and np.array_equal(first.blink, second.blink)


@pytest.mark.parametrize(
    "text, message",
    [
        ("time,x\n0,0.5\n", "needs columns time,x,y or time,yaw_deg,pitch_deg"),
        ("time,x,y\n0,0.5,0.5\n0,0.2,0.2\n", "must increase strictly; row 2"),
        ("time,yaw_deg,pitch_deg\n0,85,0\n", "row 1's target has a yaw of 85 deg; head and eyes reach 80"),
        ("time,x,y\n-1,0.5,0.5\n", "outside 0 to"),
        ("time,x,y\n0,nan,0.5\n", "non-finite"),
        ("time,x,y\n", "empty"),
        ("time,x,y\n0,0.5,zz\n", "line 2 is not 3 numbers"),
        ("time,x_m,y_m,z_m\n0,0,0,0.01\n", "row 1's point is 0.01 m from the eyes; allowed is 0.05 to 1000 m"),
        ("time,x_m,y_m,z_m\n0,0,0,-1\n", "row 1's target has a yaw of 180 deg"),
    ],
)
def test_bad_targets_file_is_one_line_and_status_2(tmp_path, capsys, text, message):
    (tmp_path / "t.csv").write_text(text)
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        read_look_at_csv(tmp_path / "t.csv")
    status = main(
        [
            "sample",
            "--ocean",
            "HMLHL",
            "--duration",
            "4s",
            "--look-at",
            str(tmp_path / "t.csv"),
            "-o",
            str(tmp_path / "o.glb"),
        ]
    )
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1 and not (tmp_path / "o.glb").exists()


@pytest.mark.parametrize(
    "options, message",
    [
        (["--model", "paper"], "needs the event model"),
        (["--loop"], "do not go together"),
        (["--attention", "0"], "above 0 and at most 1"),
        (["--duration", "2s"], "after the clip's end"),
    ],
)
def test_options_that_cannot_direct_a_clip(tmp_path, capsys, options, message):
    targets = write_targets(tmp_path / "t.csv", [(3.0, 0.5, 0.5)])
    args = ["sample", "--ocean", "HMLHL", "--duration", "4s", "--look-at", str(targets), "-o", str(tmp_path / "o.glb")]
    status = main([*args, *options])
    err = capsys.readouterr().err
    assert status == 2 and message in err and not (tmp_path / "o.glb").exists()


def test_attention_without_targets_is_refused(tmp_path, capsys):
    status = main(["sample", "--ocean", "HMLHL", "--attention", "0.5", "-o", str(tmp_path / "o.glb")])
    assert status == 2 and "give --look-at too" in capsys.readouterr().err


def test_the_example_targets_make_valid_files(tmp_path, capsys):
    from gazeexport.validate import validate_file

    example = REPO / "examples" / "look_at.csv"
    out = tmp_path / "directed.glb"
    args = ["sample", "--ocean", "HMLHL", "--duration", "10s", "--look-at", str(example), "-o", str(out)]
    assert main([*args, "--format", "glb,usda,vrma"]) == 0
    capsys.readouterr()
    for name in ("directed.glb", "directed.usda", "directed.vrma"):
        assert validate_file(tmp_path / name).count("error") == 0


def test_a_target_beyond_the_eyes_field_asks_for_the_head(tmp_path, capsys):
    write_targets(tmp_path / "t.csv", [(0.0, 1.5, 0.5)])  # 49 deg to the side: beyond the eyes' 30
    status = main(
        [
            "sample",
            "--ocean",
            "HMLHL",
            "--duration",
            "3s",
            "--look-at",
            str(tmp_path / "t.csv"),
            "-o",
            str(tmp_path / "o.glb"),
        ]
    )
    assert status == 2 and "add --head" in capsys.readouterr().err


def test_point_targets_converge_the_eyes_at_each_points_distance(tmp_path, capsys):
    """Targets given as points (examples/look_at_points.csv, metres in the head's rest frame): the eyes hold
    their directions as other targets', and the track's focus_m reaches each point's distance within the
    vergence's 0.4 s of the shift to it and holds it until the next shift."""
    from gan.events.vergence import VERGENCE_S
    from gazeexport.core.track import read_track_csv

    example = REPO / "examples" / "look_at_points.csv"
    out = tmp_path / "points.glb"
    args = ["sample", "--ocean", "HMLHL", "--duration", "10s", "--look-at", str(example), "-o", str(out)]
    assert main([*args, "--format", "glb,csv"]) == 0
    capsys.readouterr()
    track, rows = read_track_csv(tmp_path / "points.csv"), read_look_at_csv(example)
    points = np.loadtxt(example, delimiter=",", skiprows=1)[:, 1:]
    np.testing.assert_allclose(rows.distance_m, np.linalg.norm(points, axis=1))
    for k in range(1, len(rows)):
        settled = (track.time >= rows.time[k] + 0.5 + VERGENCE_S) & (
            track.time < (rows.time[k + 1] if k + 1 < len(rows) else np.inf)
        )
        np.testing.assert_allclose(track.focus_m[settled], rows.distance_m[k], rtol=1e-9)
    assert np.all(np.diff(track.focus_m[track.time < rows.time[1]]) == 0)  # held at the first point's
    clip = read_clip(out)  # the played gaze (both eyes' mean) points at the targets as direction targets do
    index = np.searchsorted(rows.time, clip.time, side="right") - 1
    late = clip.time >= rows.time[index] + SETTLE_S
    yaw, pitch = device_to_angles(clip.x, clip.y)
    target_yaw, target_pitch = device_to_angles(rows.x[index], rows.y[index])
    assert np.median(np.hypot(yaw - target_yaw, pitch - target_pitch)[late]) < 1.0
