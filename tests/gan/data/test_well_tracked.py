"""The default model's data rules on small data made here: a loss ends a segment, unseen codes stay inside
the trained codes, and the pupil does not pulse."""

from __future__ import annotations

import msgspec
import numpy as np
import pytest

from gan.common import blinks
from gan.data import stats
from gan.data.labels import JOINT, JOINT_CLASSES, class_bins, joint_class
from gan.data.windows import WELL_TRACKED, Recording, load_recordings, make_windows
from gan.events import render, scanpath
from gan.events.fits import PupilFit
from gan.events.sampling import pupil_offset
from gan.sampling import load_named, sample, unseen_note
from gazeexport.core.rates import RATE_HZ
from helpers.tracks import make_hoppe


def recording_with_losses(frames: int, losses: list[tuple[int, int]], seed: int = 0) -> Recording:
    """A fixating recording (a new point every 30 frames) whose ``losses`` (first, stop) frames were bridged."""
    rng = np.random.default_rng(seed)
    features = np.zeros((frames, 4))
    features[:, :2] = np.repeat(rng.uniform(0.3, 0.7, (frames // 30 + 1, 2)), 30, axis=0)[:frames]
    features[:, 2] = 3.0
    lost = np.zeros(frames, bool)
    for first, stop in losses:
        lost[first:stop] = True
    excluded = lost.copy()  # not read by the rules under test
    return Recording(0, (1, 1, 1, 1, 1), features, excluded, np.zeros(frames, bool), lost)


def test_a_loss_of_any_length_ends_a_segment():
    second = int(RATE_HZ)
    recording = recording_with_losses(30 * second, [(12 * second, 12 * second + 2)])  # a 33 ms loss at 12 s
    parts = scanpath.segments([recording])
    assert [len(part.frames) for part in parts] == [12 * second, 30 * second - 12 * second - 2]
    bridged = scanpath.segments([recording], max_bridged_s=0.2)  # the bridging rule keeps it whole
    assert [len(part.frames) for part in bridged] == [30 * second]


def test_a_stretch_shorter_than_a_segment_is_dropped():
    second = int(RATE_HZ)
    recording = recording_with_losses(20 * second, [(3 * second, 3 * second + 1), (16 * second, 16 * second + 1)])
    lengths = [len(part.frames) for part in scanpath.segments([recording])]
    assert lengths == [16 * second - 3 * second - 1]  # 0-3 s and 16-20 s are under MIN_SEGMENT_S


def test_well_tracked_windows_hold_no_lost_sample():
    recording = recording_with_losses(3000, [(700, 703), (2000, 2005)])
    windows, _, _ = make_windows([recording], 300, 300, max_bridged_s=WELL_TRACKED)
    bridged, _, _ = make_windows([recording], 300, 300)
    assert len(bridged) == 10 and len(windows) == 8  # windows 2 (600-900) and 6 (1800-2100) hold a loss


def test_blink_durations_come_from_blinks_clear_of_losses(tmp_path):
    root = make_hoppe(tmp_path / "hoppe", {1: (1, 1, 1, 1, 1), 2: (3, 3, 3, 3, 3)}, samples=3000)
    recordings, _ = load_recordings(root)
    windows, bins, _ = make_windows(recordings)
    fitted = blinks.fit(recordings, windows, bins, JOINT)
    histogram = np.array(fitted["durations_frames"])
    assert np.flatnonzero(histogram).tolist() == [6]  # the data's 100 ms blinks; none next to the 1 s loss
    # the blink inside the 1 s loss (600-660) is not counted; the others are more than CLEAR_OF_LOSS_S from it
    assert histogram.sum() == 2 * (len(range(90, 2990, 180)) - 1)


def test_a_joint_blink_rate_is_held_to_the_trained_codes_range():
    log_rate = [np.log(30.0)] + [0.0] * 15
    log_rate[1 + 3 * 4 + 2] = np.log(4.0)  # N high quadruples the rate
    model = blinks.BlinkFit(interval_shape=1.0, durations_frames=[0, 1], log_rate=log_rate)
    high_n = joint_class((1, 1, 1, 1, 2))
    assert blinks.rate(model, high_n) == pytest.approx(120.0)  # no bound recorded: the additive rate
    model = msgspec.structs.replace(model, rate_range_per_min=[10.0, 60.0])
    assert blinks.rate(model, high_n) == pytest.approx(60.0)
    assert blinks.rate(model, joint_class((1, 1, 1, 1, 1))) == pytest.approx(30.0)


def test_the_fit_records_the_trained_codes_rate_range():
    rng = np.random.default_rng(0)
    windows = np.zeros((400, 300, 4))
    bins = np.array([(0, 0, 0, 0, 0)] * 200 + [(2, 2, 2, 2, 2)] * 200)
    for k in range(400):  # code 0 blinks once per window (12/min), code 242 three times (36/min)
        for onset in rng.choice(np.arange(10, 290, 20), 1 if k < 200 else 3, replace=False):
            windows[k, onset : onset + 6, 3] = 1
    recording = Recording(0, (1, 1, 1, 1, 1), windows[:2].reshape(-1, 4), *(np.zeros(600, bool),) * 3)
    fitted = blinks.fit([recording], windows, bins, JOINT)
    low, high = fitted["rate_range_per_min"]
    assert low == pytest.approx(12.0, rel=0.02) and high == pytest.approx(36.0, rel=0.02)
    assert blinks.rate(msgspec.convert(fitted, blinks.BlinkFit), joint_class((2, 2, 2, 2, 0))) <= high  # unseen: within


def test_a_pupil_level_is_held_to_the_trained_codes_range():
    offset = [3.0] + [0.0] * 15
    offset[1 + 0 * 3 + 2] = 0.5  # O high: +0.5 mm
    offset[1 + 2 * 3 + 2] = 0.5  # E high: +0.5 mm
    pupil = PupilFit(offset, 5, [2.0, 4.0], wander_sd_mm=0.1, wander_tau_s=8.0, code_level_range_mm=[2.8, 3.4])
    assert pupil_offset(pupil, joint_class((2, 1, 2, 1, 1))) == pytest.approx(3.4)
    assert pupil_offset(pupil, joint_class((2, 1, 1, 1, 1))) == pytest.approx(3.4)
    assert pupil_offset(pupil, joint_class((1, 1, 1, 1, 1))) == pytest.approx(3.0)


def test_the_shipped_default_keeps_every_code_inside_its_data():
    model = load_named(None, JOINT, "HMLHL")
    fit = model.checkpoint
    low, high = fit.blinks.rate_range_per_min
    trained = [blinks.rate(fit.blinks, label) for label in model.class_windows]
    assert min(trained) == pytest.approx(low, abs=1e-3) and max(trained) == pytest.approx(high, abs=1e-3)
    rates = [blinks.rate(fit.blinks, label) for label in range(JOINT_CLASSES)]
    assert low - 1e-9 <= min(rates) and max(rates) <= high + 1e-9
    levels = [pupil_offset(fit.pupil, label) for label in range(JOINT_CLASSES)]
    level_low, level_high = fit.pupil.code_level_range_mm
    assert level_low - 1e-9 <= min(levels) and max(levels) <= level_high + 1e-9
    unseen = next(label for label in range(JOINT_CLASSES) if label not in model.class_windows)
    note = unseen_note(model, unseen, "".join("LMH"[b] for b in class_bins(unseen)))
    assert note is not None and "none of the" in note and "blinks/min" in note
    assert unseen_note(model, next(iter(model.class_windows)), "code") is None


def test_pulses_counts_a_swell_and_return_but_not_a_slow_drift():
    time = np.arange(600) / RATE_HZ
    drift = 3.0 + 0.8 * np.sin(2 * np.pi * time / 8.0)  # 1.6 mm over 4 s: slow
    assert stats.pulses(drift) == 0
    pulse = drift + 0.7 * np.exp(-(((time - 5.0) / 0.1) ** 2))  # 0.7 mm up and down within 0.3 s
    assert stats.pulses(pulse) == 1
    dip = drift - 0.7 * np.exp(-(((time - 3.0) / 0.1) ** 2))
    assert stats.pulses(dip) == 1
    assert stats.pulses(pulse, usable=np.abs(time - 5.0) > 1.0) == 0


def test_the_default_pupil_does_not_pulse():
    """Over 4 codes x 2 min the shipped default's pupil, as its file plays it, pulses no more often than twice
    the recordings' well-tracked segments do (0.65 per minute, measured by gan.events.scanpath.fit_motion's data)."""
    model = load_named(None, JOINT, "LHHLH")
    count, minutes = 0, 0.0
    for seed, code in enumerate(((0, 2, 2, 0, 2), (2, 1, 0, 2, 0), (1, 1, 1, 1, 1), (2, 2, 2, 2, 2))):
        track = sample(model, joint_class(code), 120.0, seed)
        view = track.frames()
        away = ~scanpath.near_blink(view[:, 3] > 0.5, int(stats.PULSE_S * RATE_HZ))
        count += stats.pulses(view[:, 2], away)
        minutes += away.sum() / RATE_HZ / 60
    assert count / minutes <= 2 * 0.65
    assert render.PUPIL_MAX_STEP_MM == 0.1


def test_the_default_pupil_moves_as_slowly_as_the_recordings_when_played():
    """Over 4 codes x 2 min the shipped default's pupil, as its file plays it, changes no faster than the
    recordings' well-tracked windows in the animation view, within the realism target's 20 %: per 5 s window
    the speed over 0.1 s (gan.evaluation.rich_features) has a median p50 / p90 of 0.29 / 0.77 mm/s there
    (benchmarks/strong_realism.py). A renderer whose output the file plays without that view's smoothing
    rippled at 0.52 / 1.61 mm/s."""
    from gan.evaluation import rich_features

    model = load_named(None, JOINT, "LHHLH")
    windows = []
    for seed, code in enumerate(((0, 2, 2, 0, 2), (2, 1, 0, 2, 0), (1, 1, 1, 1, 1), (2, 2, 2, 2, 2))):
        track = sample(model, joint_class(code), 120.0, seed)
        frames = track.frames()
        windows.append(frames[:7200].reshape(-1, 300, 4))
    features = rich_features.features(np.concatenate(windows))
    speed = {q: np.median(features[:, rich_features.NAMES.index(f"pupil_speed_p{q}")]) for q in (50, 90)}
    assert speed[50] <= 1.2 * 0.29 and speed[90] <= 1.2 * 0.77


def test_the_default_pupil_does_not_shimmer():
    """The shipped default's pupil keeps under 1 % of its power above gan.events.scanpath.PUPIL_SIGNAL_HZ's 8 Hz,
    where the recordings' pupil is the tracker's measurement noise (a hippus copying that noise put 5-7 %
    there, and moved the pupil by the renderer's 0.1 mm bound on 1 % of frames)."""
    model = load_named(None, JOINT, "LHHLH")
    frequency = np.fft.rfftfreq(scanpath.SPECTRUM_FRAMES, 1 / RATE_HZ)
    for seed, code in enumerate(((0, 2, 2, 0, 2), (2, 1, 0, 2, 0), (1, 1, 1, 1, 1), (2, 2, 2, 2, 2))):
        pupil = np.asarray(sample(model, joint_class(code), 120.0, seed).pupil_mm)
        chunks = pupil[: len(pupil) // scanpath.SPECTRUM_FRAMES * scanpath.SPECTRUM_FRAMES].reshape(
            -1, scanpath.SPECTRUM_FRAMES
        )
        chunks = (chunks - chunks.mean(axis=1, keepdims=True)) * np.hanning(scanpath.SPECTRUM_FRAMES)
        power = np.abs(np.fft.rfft(chunks, axis=1)) ** 2
        assert power[:, frequency >= scanpath.PUPIL_SIGNAL_HZ[1]].sum() < 0.01 * power.sum()


def test_an_earlier_versions_pupil_fit_still_loads(tmp_path):
    """A checkpoint written before the pupil's offset and wander were parted (one AR(1): level_sd_mm,
    level_tau_s) loads as that AR(1) wander with no offset, and samples as its converted form does."""
    import json
    import shutil

    from gan.sampling import SHIPPED, load_model

    meta = json.loads((SHIPPED / "joint.json").read_text())
    common = {k: v for k, v in meta["pupil"].items() if k not in ("clip_offset_sd_mm", "wander_sd_mm", "wander_tau_s")}
    fits = {
        "earlier": common | {"level_sd_mm": 0.7, "level_tau_s": 20.0},
        "converted": common | {"clip_offset_sd_mm": 0.0, "wander_sd_mm": 0.7, "wander_tau_s": 20.0},
    }
    for name, fit in fits.items():
        (tmp_path / name).mkdir()
        shutil.copy(SHIPPED / "joint.safetensors", tmp_path / name / "joint.safetensors")
        (tmp_path / name / "joint.json").write_text(json.dumps(meta | {"pupil": fit}))
    old, new = (load_model(tmp_path / name / "joint") for name in ("earlier", "converted"))
    assert old.checkpoint.pupil == new.checkpoint.pupil
    np.testing.assert_array_equal(sample(old, 100, 5.0, 3).pupil_mm, sample(new, 100, 5.0, 3).pupil_mm)
