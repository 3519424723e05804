"""gan.evaluation.realism on small windows made here (no data set): exact or known values."""

from __future__ import annotations

import numpy as np
import pytest

from gan.data.animation_view import animation_view
from gan.data.saccades import MEASURES, RATE_HZ
from gan.evaluation import realism, realism_report, two_sample
from gazeexport.core.gaze import FIELD_OF_VIEW_DEG

T = 300
TAN_HALF_X = np.tan(np.radians(FIELD_OF_VIEW_DEG[0] / 2))


def windows_of(x, y, pupil=3.0, blink=0.0, count: int = 1, frames: int = T) -> np.ndarray:
    """(count, frames, 4) raw windows with the given channels (scalars or per-frame arrays)."""
    out = np.empty((count, frames, 4))
    for channel, value in enumerate((x, y, pupil, blink)):
        out[..., channel] = value
    return out


def wandering(count: int, rng: np.random.Generator, centre: float = 0.5) -> np.ndarray:
    """Windows with random-walk gaze around ``centre``, a noisy pupil and two 8-frame blinks each."""
    gaze = centre + np.cumsum(rng.normal(0, 0.004, (count, T, 2)), axis=1)
    out = windows_of(0.0, 0.0, count=count)
    out[..., :2] = np.clip(gaze, 0, 1)
    out[..., 2] = 3 + rng.normal(0, 0.05, (count, T)) + rng.normal(0, 0.3, (count, 1))
    for window, first in enumerate(rng.integers(10, 130, count)):
        out[window, first : first + 8, 3] = 1
        out[window, first + 150 : first + 158, 3] = 1
    return out


def yaw_to_x(yaw_deg: np.ndarray) -> np.ndarray:
    """Device x of the gaze ray with this yaw at y = 0.5 (gazeexport.core.gaze's mapping inverted)."""
    return (1 - np.tan(np.radians(yaw_deg)) / TAN_HALF_X) / 2


def saccade_windows(rng: np.random.Generator, count: int, slope: float, intercept: float, blinks: bool = False):
    """Horizontal saccades at y = 0.5 (pitch 0, so the amplitude is the yaw change) of 4-24 degrees, each
    lasting round((intercept + slope * amplitude) * 60) frames at constant yaw speed, between 25-frame
    fixations; optionally a 10-frame blink in the middle of every third fixation."""
    out = windows_of(0.5, 0.5, count=count)
    for window in range(count):
        yaw, position, t = np.empty(T), -12.0, 0
        while t < T:
            rest = min(25, T - t)
            yaw[t : t + rest] = position
            if blinks and t // 25 % 3 == 1 and t + 18 < T:
                out[window, t + 8 : t + 18, 3] = 1
            t += rest
            amplitude = rng.uniform(4, 24)
            target = position + amplitude if position < 0 else position - amplitude
            steps = int(round((intercept + slope * amplitude) * RATE_HZ))
            ramp = position + (target - position) * np.arange(1, steps + 1) / steps
            yaw[t : t + steps] = ramp[: T - t]
            t, position = t + steps, target
        out[window, :, 0] = yaw_to_x(yaw)
    return out


def test_animation_view_median_removes_a_one_frame_spike_and_keeps_blinks():
    window = windows_of(0.5, 0.4, pupil=3.0)
    window[0, 100, :3] = (0.9, 0.1, 6.0)
    window[0, 50:60, 3] = 1
    view = animation_view(window)
    np.testing.assert_array_equal(view[0, :, 0], 0.5)
    np.testing.assert_array_equal(view[0, :, 1], 0.4)
    np.testing.assert_allclose(view[0, :, 2], 3.0)
    np.testing.assert_array_equal(view[..., 3], window[..., 3])


def test_animation_view_pupil_running_mean_spreads_a_step_over_nine_frames():
    pupil = np.where(np.arange(T) < 150, 3.0, 4.0)  # a step: the median keeps it, the 9-frame mean ramps it
    view = animation_view(windows_of(0.5, 0.5, pupil=pupil))[0, :, 2]
    np.testing.assert_allclose(view[146:155], 3 + np.arange(1, 10) / 9)
    np.testing.assert_allclose(view[:146], 3.0)
    np.testing.assert_allclose(view[155:], 4.0)


def test_window_pinned_near_an_edge_is_all_border():
    assert realism.realism(windows_of(0.01, 0.5))["border"] == 1.0
    assert realism.realism(windows_of(0.5, 0.99))["border"] == 1.0
    assert realism.realism(windows_of(0.5, 0.5))["border"] == 0.0


def test_constant_window_has_no_step_and_is_still():
    measures = realism.realism(windows_of(0.3, 0.6, count=3))
    assert measures["step_p50"] == measures["step_p90"] == 0.0
    assert measures["still"] == 1.0
    assert measures["spread_x"] == measures["spread_y"] == 0.0
    assert measures["pupil_step_p50"] == measures["pupil_step_p99"] == 0.0


def test_linear_ramp_gives_its_step():
    k = np.arange(100)  # the 5-frame median leaves a monotone ramp as it is, edges included
    measures = realism.realism(windows_of(0.2 + 0.006 * k, 0.1 + 0.008 * k, pupil=3 + 0.01 * k, frames=100))
    assert measures["step_p50"] == pytest.approx(0.01) and measures["step_p90"] == pytest.approx(0.01)
    assert measures["still"] == 0.0 and measures["border"] == 0.0
    assert measures["pupil_step_p50"] == pytest.approx(0.01)  # the 9-frame mean changes only the 4 edge steps
    assert measures["spread_x"] == pytest.approx(np.std(0.2 + 0.006 * k))


def test_steps_touching_a_blink_are_left_out():
    x = np.full(T, 0.5)
    x[100:110] = 0.8  # gaze jumps while the eye is closed
    window = windows_of(x, 0.5, blink=((np.arange(T) >= 100) & (np.arange(T) < 110)).astype(float))
    assert realism.realism(window)["step_p90"] == 0.0


def test_the_two_sample_test_runs_against_both_references_with_controls():
    rng = np.random.default_rng(1)
    real, owners = wandering(240, rng, centre=0.3), np.repeat(np.arange(8), 30)
    tracked = two_sample.Windows(wandering(160, rng, centre=0.3), np.repeat(np.arange(10, 18), 20))
    bins = np.zeros((240, 5), np.int64)
    sources = {
        "elsewhere": (wandering(200, rng, centre=0.7), bins[:200]),
        "alike": (wandering(200, rng, centre=0.3), bins[:200]),
    }
    references = {"bridged": two_sample.Windows(real, owners), "well-tracked": tracked}
    accuracy, control = realism_report.two_sample_tests(references, sources, 0)
    assert set(accuracy) == set(control) == {"bridged", "well-tracked"}
    for reference in accuracy:
        assert accuracy[reference]["elsewhere"] > 0.95 and accuracy[reference]["alike"] < 0.65
        assert control[reference] < 0.65


def test_main_sequence_recovers_slope_and_intercept():
    # Durations are whole frames: rounding moves each by at most half a frame (1/120 s), evenly over the
    # 4-24 degree range, so the fitted line stays within half a frame of the true one: the intercept within
    # 1/120 s and the slope within one frame over the 20 degrees, (1/60) / 20 s/deg.
    slope, intercept = 0.004, 0.02  # 2.4 to 6.9 frames, 1.7 to 3.5 deg/frame: every step above 100 deg/s
    fitted = realism.main_sequence(saccade_windows(np.random.default_rng(3), 20, slope, intercept))
    assert fitted[0] == pytest.approx(slope, abs=1 / 60 / 20)
    assert fitted[1] == pytest.approx(intercept, abs=1 / 120)


def test_saccades_measure_amplitude_and_peak_speed():
    windows = saccade_windows(np.random.default_rng(4), 5, 0.004, 0.02)
    amplitude, duration, peaks = realism.saccades(windows)
    assert len(amplitude) > 20 and np.all((amplitude > 4 - 1e-6) & (amplitude < 24 + 1e-6))
    np.testing.assert_allclose(peaks, amplitude / duration, rtol=1e-6)  # constant speed over the saccade
    assert realism.peak_speed(windows) == pytest.approx(np.median(peaks[amplitude > 10]))


def test_event_distances_of_a_set_against_itself_are_zero():
    windows = saccade_windows(np.random.default_rng(5), 30, 0.004, 0.02, blinks=True)
    bins = (np.arange(30)[:, None] + np.arange(5)) % 3  # every trait's every bin: 10 windows
    distances = realism.event_distances(windows, bins, windows, bins)
    assert len(distances) == 60 and {key[2] for key in distances} == set(MEASURES)
    assert all(value == 0.0 for value in distances.values())
    other = saccade_windows(np.random.default_rng(6), 30, 0.004, 0.02, blinks=True)  # other amplitudes, same blinks
    apart = realism.event_distances(other, bins, windows, bins)
    assert all(apart[(trait, letter, "saccade_amplitude")] > 0.1 for trait in "OCEAN" for letter in "LMH")
    assert all(apart[(trait, letter, "blink_duration")] == 0 for trait in "OCEAN" for letter in "LMH")  # same blinks


def test_real_floor_compares_two_halves_of_the_participants():
    windows = saccade_windows(np.random.default_rng(6), 40, 0.004, 0.02, blinks=True)
    bins, owners = np.zeros((40, 5), np.int64), np.repeat(np.arange(8), 5)
    floor = realism.real_floor(windows, bins, owners, seed=0)
    assert len(floor) == 60
    assert all(np.isnan(value) for (_, letter, _), value in floor.items() if letter != "L")
    assert all(value >= 0 for (_, letter, _), value in floor.items() if letter == "L")


def test_per_bin_summary_on_the_view():
    windows = np.concatenate([windows_of(0.2, 0.3, pupil=3.0, count=2), windows_of(0.7, 0.6, pupil=5.0, count=2)])
    windows[:, 100:110, 3] = 1  # one blink per 5 s window: 12 per minute
    bins = np.repeat([[0, 0, 0, 0, 0], [2, 2, 2, 2, 2]], 2, axis=0)
    summary = realism.per_bin_summary(windows, bins)
    assert set(summary["O"]) == {"L", "H"}
    assert summary["N"]["H"]["mean_x"] == pytest.approx(0.7)
    assert summary["N"]["L"]["mean_pupil_mm"] == pytest.approx(3.0)
    assert summary["C"]["L"]["blinks_per_min"] == pytest.approx(12.0)
