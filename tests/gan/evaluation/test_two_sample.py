"""gan.evaluation.rich_features and gan.evaluation.two_sample on small windows made here (no data set)."""

from __future__ import annotations

import numpy as np
import pytest

from gan.evaluation import rich_features, two_sample
from gazeexport.core.rates import RATE_HZ

T = 300


def fixating(count: int, rng: np.random.Generator, jump: float = 0.1, every: int = 30) -> np.ndarray:
    """(count, T, 4) windows that hold a point for ``every`` frames, then jump by about ``jump``, with a
    slowly wandering pupil and one 8-frame blink."""
    out = np.zeros((count, T, 4))
    for k in range(count):
        points = 0.5 + np.cumsum(rng.normal(0, jump / np.sqrt(2), (T // every + 1, 2)), axis=0)
        out[k, :, :2] = np.clip(np.repeat(points, every, axis=0)[:T], 0.05, 0.95)
        out[k, :, 2] = 3 + np.cumsum(rng.normal(0, 0.002, T))
        onset = rng.integers(20, 250)
        out[k, onset : onset + 8, 3] = 1
    return out


def test_features_are_finite_with_one_column_per_name():
    windows = fixating(6, np.random.default_rng(0))
    windows[0, :, :2] = 0.5  # no saccade at all
    windows[1, :, 3] = 0  # no blink
    features = rich_features.features(windows)
    assert features.shape == (6, len(rich_features.NAMES)) and np.isfinite(features).all()
    assert len(set(rich_features.NAMES)) == len(rich_features.NAMES)
    assert set(rich_features.TABLE) <= set(rich_features.NAMES)


def test_saccades_fixations_and_blinks_are_counted_as_a_viewer_sees_them():
    window = np.zeros((1, T, 4))
    window[0, :, 1] = 0.5
    window[0, :, 0] = np.repeat([0.3, 0.5, 0.3, 0.5, 0.3], 60)  # 4 jumps of 0.2, fixations of 1 s
    window[0, :, 2] = 3.0
    window[0, 200:212, 3] = 1  # a 200 ms blink, inside the fourth fixation
    row = dict(zip(rich_features.NAMES, rich_features.features(window)[0]))
    assert row["saccades"] == 4
    assert row["saccade_amplitude_mean"] == pytest.approx(0.2)
    assert row["fixation_duration_mean"] == pytest.approx(1.0, abs=0.02)  # the gap holding the blink is left out
    assert row["blinks"] == 1 and row["blink_duration_mean"] == pytest.approx(12 / RATE_HZ)
    assert row["closed"] == pytest.approx(12 / T)
    assert row["pupil_speed_p99"] == 0 and row["pupil_pulses"] == 0


def test_pupil_speed_is_measured_over_a_tenth_of_a_second():
    window = np.zeros((1, T, 4))
    window[0, :, :2] = 0.5
    window[0, :, 2] = 3.0 + 0.5 * np.arange(T) / RATE_HZ  # 0.5 mm/s
    window[0, ::2, 2] += 0.01  # frame-to-frame jitter of 0.01 mm, as the recordings have
    row = dict(zip(rich_features.NAMES, rich_features.features(window)[0]))
    assert row["pupil_speed_p50"] == pytest.approx(0.5, rel=0.05)


def test_folds_keep_each_group_and_its_synthetic_windows_together():
    rng = np.random.default_rng(0)
    groups = np.repeat(np.arange(10), 7)
    folds = two_sample.fold_of(np.concatenate([groups, groups]), 5, rng)
    for group in range(10):
        assert len(set(folds[np.concatenate([groups, groups]) == group])) == 1
    with pytest.raises(ValueError, match="at least 5 groups"):
        two_sample.fold_of(np.arange(3), 5, rng)


def sides(rng: np.random.Generator, jump_b: float) -> tuple[two_sample.Windows, two_sample.Windows]:
    groups = np.repeat(np.arange(10), 12)
    a = two_sample.Windows(fixating(len(groups), rng), groups)
    b = two_sample.Windows(fixating(len(groups), rng, jump=jump_b, every=12), groups)
    return a, b


def test_boosted_trees_tell_busier_eyes_and_name_what_tells_them():
    a, b = sides(np.random.default_rng(1), jump_b=0.2)
    result = two_sample.boosted(a, b, seed=0)
    assert result.accuracy > 0.9
    top = max(result.importance, key=result.importance.get)
    assert top in {
        "saccades",
        "fixation_duration_mean",
        "fixation_duration_max",
        "saccade_amplitude_mean",
        "std_x",
        "std_y",
        "step_p90",
        "step_p95",
        "step_p99",
        "saccade_amplitude_max",
        "step_accel_p90",
    }


def test_held_out_scores_rank_the_busier_eyes_as_the_second_side():
    """boosted_scores: every window scored by trees of a fold that left its participant out; busier eyes high."""
    a, b = sides(np.random.default_rng(1), jump_b=0.2)
    features = (rich_features.features(a.frames), rich_features.features(b.frames))
    scores_a, scores_b = two_sample.boosted_scores(a, b, features, seed=0)
    assert scores_a.shape == (len(a.groups),) and scores_b.shape == (len(b.groups),)
    assert np.isfinite(scores_a).all() and np.isfinite(scores_b).all()  # equal sides: every window is tested
    assert np.median(scores_b) > 0.9 > 0.1 > np.median(scores_a)


def test_boosted_trees_are_near_chance_on_one_distribution():
    rng = np.random.default_rng(2)
    groups = np.repeat(np.arange(10), 12)
    a = two_sample.Windows(fixating(len(groups), rng), groups)
    b = two_sample.Windows(fixating(len(groups), rng), groups)
    assert 0.3 <= two_sample.boosted(a, b, seed=0).accuracy <= 0.7


def test_the_cnn_tells_busier_eyes_apart():
    a, b = sides(np.random.default_rng(3), jump_b=0.2)
    assert two_sample.cnn(a, b, seed=0, epochs=6) > 0.8


def test_halves_split_by_participant():
    groups = np.repeat(np.arange(9), 3)
    first, second = two_sample.halves(two_sample.Windows(np.zeros((27, T, 4)), groups))
    assert len(first.groups) == 12 and len(second.groups) == 15
    assert not set(first.groups) & set(second.groups)
