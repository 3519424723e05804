"""The event models and the physiological renderer, on small data made here (no data set needed)."""

import msgspec
import numpy as np
import pytest
import torch
from msgspec.structs import replace

from gan.common.blinks import BlinkFit
from gan.data.labels import JOINT, Conditioning
from gan.events import calibration, cgan, noise, render, scanpath
from gan.events.cgan import EventGenerator
from gan.events.fits import (
    EventGANArchitecture,
    EventMDNArchitecture,
    EventModelFit,
    EventScale,
    MotionFit,
    PupilFit,
)
from gan.events.mdn import COMPONENTS, HIDDEN, ORDER, EventMDN
from gan.events.sampling import NumpyEventGenerator, NumpyEventMDN, track
from gan.events.scanpath import Segment, fit_toward_next, fixation_spans, toward_next_share
from gazeexport.core.gaze import angles_to_device, device_to_angles
from helpers.tracks import make_hoppe

SCALE = EventScale(log_duration_mean=-1.8, log_duration_std=1.0)
PUPIL = PupilFit(
    offset_mm=[2.0] + [0.1] * 15,
    traits=5,
    range_mm=[1.6, 3.2],
    clip_offset_sd_mm=0.5,
    wander_sd_mm=0.4,
    wander_tau_s=8.0,
)
BLINKS = BlinkFit(interval_shape=2.0, durations_frames=[0, 0, 0, 4, 6, 4, 2], log_rate=[np.log(25.0)] + [0.0] * 15)
ARCHITECTURE = EventMDNArchitecture(condition="joint", classes=243, order=ORDER, components=COMPONENTS, hidden=HIDDEN)


def motion(drift: float = 0.02, coupling: float = 0.5, toward: float = 0.5) -> MotionFit:
    quantiles = np.linspace(-drift, drift, 201).tolist()
    fit = {
        "drift_yaw": {"phi": 0.5, "residual_quantiles": quantiles},
        "drift_activity_log_sd": 0.3,
        "drift_pitch": {"phi": 0.5, "residual_quantiles": quantiles},
        "hippus": {"amplitude": np.exp(-np.arange(65) / 5.0).tolist(), "std_mm": 0.05, "log_scale_sd": 0.5},
        "blink_coupling": {"probability": coupling},
        "toward_next": {"gain": toward, "time_constant_s": 0.8},
    }
    return msgspec.convert(fit, MotionFit)


FIT = EventModelFit(SCALE, motion(), PUPIL, BLINKS)


def tiny_mdn(seed: int = 0) -> NumpyEventMDN:
    torch.manual_seed(seed)
    network = EventMDN(JOINT)
    return NumpyEventMDN({k: v.detach().numpy() for k, v in network.state_dict().items()}, ARCHITECTURE)


def step_frames() -> np.ndarray:
    """300 frames: fixations at x 0.3, 0.6 and 0.4 joined by 3-frame saccades at frames 100 and 200."""
    x = np.full(300, 0.3)
    x[100:103] = [0.4, 0.5, 0.6]
    x[103:200] = 0.6
    x[200:203] = [0.53, 0.47, 0.4]
    x[203:] = 0.4
    return np.stack([x, np.full(300, 0.5), np.full(300, 3.0), np.zeros(300)], axis=1)


def test_fixation_events_from_known_saccades():
    frames = step_frames()
    landing, leaving = fixation_spans(frames)
    assert landing.tolist() == [102] and leaving.tolist() == [199]  # landing frame to the next saccade's first frame
    events = Segment(1, (0,) * 5, frames, landing, leaving).events()
    np.testing.assert_allclose(events, [[97 / 60, 0.6, 0.5]])


def test_numpy_event_models_equal_torch():
    torch.manual_seed(1)
    mdn, gan = EventMDN(JOINT).eval(), EventGenerator(Conditioning("O"))  # eval: no dropout, as a checkpoint is used
    context, labels = torch.randn(7, ORDER, 3), torch.arange(7) * 30
    logits, means, log_std = mdn(context, labels)
    ours = NumpyEventMDN({k: v.numpy() for k, v in mdn.state_dict().items()}, ARCHITECTURE)
    for a, b in zip(ours.mixture(context.numpy().astype(np.float64), labels.numpy()), (logits, means, log_std)):
        np.testing.assert_allclose(a, b.detach().numpy(), atol=1e-5)
    noise, trait_labels, last = torch.randn(7, 32), torch.arange(7) % 3, torch.randn(7, 3)
    architecture = EventGANArchitecture(condition="O", classes=3, latent=32, length=16, hidden=cgan.HIDDEN)
    numpy_gan = NumpyEventGenerator({k: v.numpy() for k, v in gan.state_dict().items()}, architecture)
    np.testing.assert_allclose(
        numpy_gan(noise.numpy(), trait_labels.numpy(), last.numpy()),
        gan(noise, trait_labels, last).detach().numpy(),
        atol=1e-5,
    )


def test_saccades_follow_the_main_sequence_with_an_early_peak():
    w = np.linspace(0, 1, 10001)
    share = render.saccade_profile(w)
    assert share[0] == 0 and share[-1] == pytest.approx(1) and np.all(np.diff(share) >= 0)
    assert w[np.argmax(np.diff(share))] == pytest.approx(1 / 3, abs=1e-3)  # speed peaks at a third
    amplitudes = np.array([4.0, 10.0, 20.0, 30.0])
    for amplitude in amplitudes:  # one saccade from the centre, no drift
        yaw = np.array([0.0, amplitude])
        x, y = angles_to_device(yaw, np.zeros(2))
        events = np.stack([[1.0, 2.0], x, y], axis=1)
        gaze = render.render_gaze(events, motion(drift=0.0, toward=0.0), 180, np.random.default_rng(0))
        moving = np.flatnonzero((np.abs(gaze[:, 0]) > 1e-9) & (np.abs(gaze[:, 0] - amplitude) > 1e-9))
        expected = (render.MS_SLOPE_S_PER_DEG * amplitude + render.MS_INTERCEPT_S) * 60
        assert len(moving) == pytest.approx(expected, abs=1.0) and np.all(np.diff(moving) == 1)


def test_fixations_drift_towards_the_next_landing_and_the_saccade_covers_the_rest():
    yaw = np.array([0.0, 20.0])
    x, y = angles_to_device(yaw, np.zeros(2))
    events = np.stack([[1.0, 2.0], x, y], axis=1)
    fit = motion(drift=0.0, toward=0.5)
    gaze = render.render_gaze(events, fit, 240, np.random.default_rng(0))
    share = float(toward_next_share(0.5, 0.8, 1.0))  # 0.5 (1 - exp(-1 / 0.8)) = 0.36 of the way in 1 s
    fast = np.flatnonzero(np.diff(gaze[:, 0]) > 0.5)  # the saccade's frames (drift moves 0.12 deg a frame)
    before, after = gaze[fast[0], 0], gaze[fast[-1] + 1, 0]
    assert before == pytest.approx(20 * share, abs=0.5) and after == pytest.approx(20.0)  # within a frame
    pace = np.diff(gaze[: fast[0], 0])
    assert np.all(pace > 0) and np.ptp(pace[1:-1]) < 1e-9  # a steady pace, towards the next landing point
    remaining = 20 * (1 - share)
    expected = (render.MS_SLOPE_S_PER_DEG * remaining + render.MS_INTERCEPT_S) * 60
    assert len(fast) + 1 == pytest.approx(expected, abs=1.5)  # the main sequence of what is left to cover
    np.testing.assert_allclose(gaze[-30:, 0], 20.0, atol=1e-9)  # the last fixation has no next one to drift to


def test_the_toward_next_fit_recovers_a_known_drift():
    rng = np.random.default_rng(0)
    jumps, durations = rng.uniform(1, 20, 3000), rng.uniform(0.1, 2.0, 3000)
    along = toward_next_share(0.45, 0.9, durations) * jumps + rng.normal(0, 0.5, 3000)
    fit = fit_toward_next(jumps, durations, along)
    assert fit["gain"] == pytest.approx(0.45, abs=0.03) and fit["time_constant_s"] == pytest.approx(0.9, abs=0.15)
    assert fit_toward_next(np.zeros(0), np.zeros(0), np.zeros(0))["gain"] == 0.0


def test_the_landing_temperature_is_calibrated_to_the_rendered_spread():
    frames = np.zeros((650, 4))
    frames[:300, 0] = np.tile([0.4, 0.6], 150)  # one 5 s piece: x spread 0.1, y 0; the last 50 frames left out
    frames[300:600, 1] = np.tile([0.2, 0.8], 150)  # another: y spread 0.3
    np.testing.assert_allclose(calibration.frame_spread([frames]), [0.05, 0.15])
    assert np.isnan(calibration.frame_spread([frames[:299]])).all()  # no whole piece
    model = tiny_mdn()
    labels = np.arange(20) * 12

    def network(temperature) -> NumpyEventMDN:
        return NumpyEventMDN(model.t, replace(ARCHITECTURE, landing_temperature=temperature))

    wide = calibration.frame_spread(calibration.rendered_tracks(network([1.0, 1.0]), FIT, labels))
    target = wide * np.array([0.9, 0.7])
    temperature = calibration.calibrate(network, FIT, labels, target)
    assert calibration.LOW < temperature[1] < temperature[0] < 1.0
    made = calibration.frame_spread(calibration.rendered_tracks(network(temperature), FIT, labels))
    np.testing.assert_allclose(made, target, rtol=0.1)


def test_landing_levels_are_calibrated_to_the_segments_per_trait_bin():
    from gan.common.embedding_numpy import label_digits

    rows = [np.array([[0.5, 0.2, 0.4], [1.5, 0.6, 0.8]])]  # duration-weighted: x 0.5, y 0.7
    np.testing.assert_allclose(calibration.landing_levels(rows), [[0.5, 0.7]])
    model = tiny_mdn()
    labels = np.arange(60) * 4
    height = 0.35 + 0.15 * label_digits(labels, 5)[:, 0]  # the data: O low, medium, high look at 0.35, 0.5, 0.65
    segments = [np.array([[0.4, 0.5, y], [0.6, 0.5, y]]) for y in height]
    levels = calibration.calibrate_levels(model, SCALE, labels, segments + [np.zeros((0, 3))])
    assert len(levels) == 16 and all(len(row) == 2 for row in levels)
    calibrated = NumpyEventMDN(model.t, replace(ARCHITECTURE, landing_level_offset=levels))
    made = calibration.landing_levels(list(calibrated.scanpaths(SCALE, labels, 60.0, np.random.default_rng(3))))
    for b in range(3):  # each O bin's mean height is the data's, within what one 60 s chain per label varies
        chosen = label_digits(labels, 5)[:, 0] == b
        assert abs(made[chosen, 1].mean() - (0.35 + 0.15 * b)) < 0.04
    assert np.all((made >= 0) & (made <= 1))
    with pytest.raises(ValueError, match="without a landing level offset"):
        calibration.calibrate_levels(calibrated, SCALE, labels, segments)


def test_fixation_durations_are_calibrated_on_what_the_detector_finds_in_rendered_tracks():
    from gan.common.embedding_numpy import label_digits

    frames = np.zeros((120, 4))
    frames[:, :2] = 0.5
    frames[40:, 0], frames[80:, 0] = 0.6, 0.7  # saccades in the steps into frames 40 and 80
    assert calibration.mean_fixation_s(frames) == pytest.approx(39 / 60)  # landing frame 40 to leaving frame 79
    assert np.isnan(calibration.mean_fixation_s(frames[:60]))  # one saccade: no whole fixation
    model = tiny_mdn()
    labels = np.arange(30) * 8
    slow = label_digits(labels, 5)[:, 4] == 2  # the data: N high fixates 1.5 times as long as the rest

    def rendered(offset) -> np.ndarray:
        made = NumpyEventMDN(model.t, replace(ARCHITECTURE, duration_level_offset=offset))
        tracks = [track(made, FIT, int(label), 3600, 40 + k) for k, label in enumerate(labels)]
        return np.array([calibration.mean_fixation_s(frames) for frames in tracks])

    before = rendered(None)
    targets = before.mean() * np.where(slow, 1.8, 1.2)
    offset = calibration.calibrate_durations(
        lambda terms: NumpyEventMDN(model.t, replace(ARCHITECTURE, duration_level_offset=terms)), FIT, labels, targets
    )
    assert len(offset) == 16
    after = rendered(offset)
    for chosen in (slow, ~slow):  # each group's detected fixations last as long as wanted, within 10 %
        assert after[chosen].mean() == pytest.approx(targets[chosen].mean(), rel=0.1)
    with pytest.raises(ValueError, match="duration_level_offset has 4 rows"):
        replace(ARCHITECTURE, duration_level_offset=[0.0] * 4)


def test_blink_coupling_is_calibrated_on_what_the_renderer_makes():
    frames = np.zeros((300, 4))
    frames[:, :2] = 0.5
    frames[100:110, 3] = frames[200:210, 3] = 1
    frames[110:, 0] = 0.7  # the first blink carries a shift of about 12 degrees, the second none
    assert calibration.blink_shift_share([frames]) == 0.5
    model = tiny_mdn()
    fit = replace(FIT, blinks=replace(BLINKS, durations_frames=[0] * 12 + [4, 8, 4]))
    labels = np.arange(6) * 40
    assert calibration.calibrate_coupling(model, fit, labels, 0.0) == 0.0  # no shift wanted: never moved
    assert calibration.calibrate_coupling(model, fit, labels, 1.0) == 1.0  # out of reach: always moved

    def share(probability: float) -> float:
        made = replace(fit, motion=motion(coupling=probability))
        return calibration.blink_shift_share(
            [track(model, made, int(label), 3600, 7 + k) for k, label in enumerate(labels)]
        )

    low, high = share(0.0), share(1.0)
    assert low < high  # coupling moves blinks onto large saccades
    middle = calibration.calibrate_coupling(model, fit, labels, (low + high) / 2)
    assert 0.0 < middle < 1.0 and low < share(middle) < high


def test_renderer_physiological_bounds_and_determinism():
    model = tiny_mdn()
    frames = track(model, FIT, 100, 3601, seed=4)
    assert frames.shape == (3601, 4) and np.isfinite(frames).all()
    assert np.all((frames[:, :2] >= 0) & (frames[:, :2] <= 1))
    assert np.abs(np.diff(frames[:, 2])).max() <= render.PUPIL_MAX_STEP_MM + 1e-12  # the light reflex's top speed
    low, high = PUPIL.range_mm
    assert np.all((frames[:, 2] >= low) & (frames[:, 2] <= high)) and np.all(np.diff(frames[:, 2]) != 0)  # never stuck
    assert set(np.unique(frames[:, 3])) == {0.0, 1.0}
    np.testing.assert_array_equal(frames, track(model, FIT, 100, 3601, seed=4))
    assert not np.array_equal(frames, track(model, FIT, 100, 3601, seed=5))


def test_hippus_has_the_fitted_spread_and_spectrum():
    amplitude = np.where(np.arange(257) < 20, 1.0, 0.0)  # nothing above 20/256 x 30 Hz = 2.3 Hz
    made = noise.spectral_noise(amplitude, 0.05, 60 * 600, np.random.default_rng(0))
    assert made.std() == pytest.approx(0.05, rel=0.03) and abs(made.mean()) < 0.002
    power = np.abs(np.fft.rfft(made)) ** 2
    frequency = np.fft.rfftfreq(len(made), 1 / 60)
    assert power[frequency > 2.5].sum() < 1e-6 * power.sum()
    np.testing.assert_array_equal(made, noise.spectral_noise(amplitude, 0.05, 60 * 600, np.random.default_rng(0)))


def test_the_hippus_leaves_the_trackers_noise_out():
    rng = np.random.default_rng(0)
    slow = np.where(np.arange(257) < 40, 1.0, 0.0)  # the pupil's own motion, below 4.7 Hz
    measured = noise.spectral_noise(slow, 0.08, 36_000, rng) + rng.normal(0, 0.03, 36_000)  # plus white noise
    fit = scanpath.hippus_fit([measured], [np.zeros(36_000, bool)])
    frequency = np.fft.rfftfreq(scanpath.SPECTRUM_FRAMES, 1 / 60)
    amplitude = np.array(fit["amplitude"])
    assert amplitude[frequency >= scanpath.PUPIL_SIGNAL_HZ[1]].max() == 0.0
    assert amplitude[frequency <= 2.0].min() > 0.1  # the pupil's own band is kept
    made = noise.hippus(amplitude, fit["std_mm"], fit["log_scale_sd"], 36_000, rng)
    power = np.abs(np.fft.rfft(made)) ** 2
    assert power[np.fft.rfftfreq(36_000, 1 / 60) >= 9.0].sum() < 1e-3 * power.sum()


def test_blinks_move_onto_large_saccades():
    yaw = np.where(np.arange(600) < 300, -10.0, 10.0)
    yaw[300:303] = [-5.0, 0.0, 5.0]
    flags = np.zeros(600, np.uint8)
    flags[280:289] = 1
    moved = render.couple_blinks(flags, yaw, np.zeros(600), 1.0, np.random.default_rng(0))
    assert np.flatnonzero(moved).tolist() == list(range(298, 307))  # same length, starting with the saccade
    kept = render.couple_blinks(flags, yaw, np.zeros(600), 0.0, np.random.default_rng(0))
    np.testing.assert_array_equal(kept, flags)


def test_pupil_level_follows_the_bins_and_parts_a_clip_offset_from_the_wander_within():
    from gan.events.noise import slow_noise
    from gan.events.sampling import pupil_offset
    from gan.events.training_data import fit_pupil

    rng = np.random.default_rng(0)
    parts = []
    for number, b in enumerate([0, 1, 2] * 16):  # a trait model's bins: levels 2.5, 3.0, 3.5 mm
        offset = rng.normal(0, 0.4)  # this person's offset from the bin's level
        frames = np.zeros((3600, 4))
        frames[:, 2] = 2.5 + 0.5 * b + offset + slow_noise(4.0, 0.2, 3600, rng)  # wandering 0.2 mm, 4 s
        parts.append(Segment(number, (b, 0, 0, 0, 0), frames, np.zeros(0, int), np.zeros(0, int)))
    fit = fit_pupil(parts, Conditioning("O"))
    typed = msgspec.convert(fit, PupilFit)
    np.testing.assert_allclose([pupil_offset(typed, b) for b in range(3)], [2.5, 3.0, 3.5], atol=0.25)
    assert 2.5 < fit["wander_tau_s"] < 6.5 and 0.15 < fit["wander_sd_mm"] < 0.25
    assert 0.28 < fit["clip_offset_sd_mm"] < 0.52


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_loops_lead_back_into_their_first_frame(seed):
    frames = track(tiny_mdn(), FIT, 40, 601, seed=seed, loop=True)
    np.testing.assert_array_equal(frames[-1], frames[0])
    yaw, pitch = device_to_angles(frames[:, 0], frames[:, 1])
    steps = np.hypot(np.diff(yaw), np.diff(pitch))
    assert steps[-1] <= np.percentile(steps, 99)  # the wrap is a step like any other
    assert np.abs(frames[-2, 2] - frames[-1, 2]) <= render.PUPIL_MAX_STEP_MM + 1e-12
    blink = frames[:, 3]
    assert blink[:5].max() == 0 and blink[-11:].max() == 0  # no blink cut in two by the wrap


def test_rendered_frames_are_seen_as_the_fits_saw_the_recordings_and_a_loop_round_its_seam():
    from gan.data.animation_view import animation_view

    rng = np.random.default_rng(0)
    frames = np.column_stack([rng.random((61, 3)), rng.random(61) > 0.8])
    np.testing.assert_array_equal(render.seen(frames), animation_view(frames))
    period = frames[:60]
    looped = render.seen(np.vstack([period, period[:1]]), loop=True)
    np.testing.assert_array_equal(looped[-1], looped[0])
    for shift in (1, 7, 59):  # a looping clip has no first frame: viewed from any frame on, the same frames
        turned = np.roll(period, -shift, axis=0)
        seen = render.seen(np.vstack([turned, turned[:1]]), loop=True)[:-1]
        np.testing.assert_allclose(seen, np.roll(looped[:-1], -shift, axis=0), atol=1e-12)


@pytest.mark.parametrize("kind", ["event-mdn", "event-cgan"])
def test_training_an_event_model_is_deterministic_and_samples(tmp_path, capsys, kind):
    from gazeexport.cli import main

    hoppe = make_hoppe(tmp_path / "hoppe", {0: (1, 2, 3, 1, 2), 1: (3, 3, 1, 2, 1)})
    for run in ("a", "b"):
        assert main(["train", "--data", str(hoppe), "--kind", kind, "--steps", "20", "--out", str(tmp_path / run)]) == 0
    assert "used 2 participants: 0, 1" in capsys.readouterr().out
    for suffix in (".safetensors", ".json"):
        assert (tmp_path / "a" / f"joint{suffix}").read_bytes() == (tmp_path / "b" / f"joint{suffix}").read_bytes()
    status = main(
        [
            "sample",
            "--ocean",
            "HMLHL",
            "--duration",
            "4s",
            "--model",
            str(tmp_path / "a"),
            "-o",
            str(tmp_path / "t.csv"),
        ]
    )
    assert status == 0 and (tmp_path / "t.csv").exists()
    from gan.sampling import load_model

    motion = load_model(tmp_path / "a" / "joint").checkpoint.motion
    assert motion.hippus.std_mm == 0.0  # the made-up pupils are constant: no hippus to learn
    assert -1 < motion.drift_yaw.phi < 1
