"""`sample`'s art-direction controls: --blink-rate, --gaze-range, --pupil-offset change what they say and keep
the dynamics (blink durations, the main sequence, the pupil's wander); the defaults change nothing."""

import numpy as np
import pytest

from gan.data.labels import JOINT, joint_class, parse_code
from gan.evaluation.realism import main_sequence
from gan.sampling import load_named, sample
from gazeexport.cli import main
from gazeexport.core.direction import BlinkRate, Direction
from gazeexport.core.errors import InputError
from gazeexport.core.runs import runs

CODE = "HMLHL"


@pytest.fixture(scope="module")
def model():
    return load_named(None, JOINT, CODE)


def clips(model, direction, seeds=range(6), seconds=120.0):
    label = joint_class(tuple(parse_code(CODE)))
    return [sample(model, label, seconds, seed, direction=direction) for seed in seeds]


def blink_runs(tracks):
    """(blinks per minute, durations in frames) over the tracks."""
    lengths = np.concatenate([np.subtract(*runs(t.blink > 0)[::-1]) for t in tracks])
    minutes = sum(t.duration for t in tracks) / 60
    return len(lengths) / minutes, lengths


def test_neutral_controls_are_the_model_as_it_is(model):
    """A factor of 1 on the blink rate, a gaze range of 1 and no pupil offset draw the same clip as no direction."""
    label = joint_class(tuple(parse_code(CODE)))
    plain = sample(model, label, 20.0, 3)
    neutral = sample(model, label, 20.0, 3, direction=Direction(blink_rate=BlinkRate(factor=1.0), gaze_range=1.0))
    for name in ("x", "y", "pupil_mm", "blink"):
        assert np.array_equal(getattr(neutral, name), getattr(plain, name)), name
    assert not np.array_equal(sample(model, label, 20.0, 3, direction=Direction(gaze_range=0.9)).x, plain.x)


def test_blink_rate_per_minute_and_factor_keep_blink_durations(model):
    own_rate, own_lengths = blink_runs(clips(model, Direction()))
    slow_rate, slow_lengths = blink_runs(clips(model, Direction(blink_rate=BlinkRate.parse("6/min"))))
    half_rate, _ = blink_runs(clips(model, Direction(blink_rate=BlinkRate.parse("0.5x"))))
    assert slow_rate == pytest.approx(6.0, rel=0.25)
    assert half_rate == pytest.approx(own_rate / 2, rel=0.25)
    assert abs(np.median(slow_lengths) - np.median(own_lengths)) <= 1  # frames: blinks as long as the model's
    none, _ = blink_runs(clips(model, Direction(blink_rate=BlinkRate.parse("0x")), seeds=[1]))
    assert none == 0


def test_gaze_range_scales_spread_and_keeps_the_main_sequence(model):
    own, narrow = clips(model, Direction(), seeds=[1, 2]), clips(model, Direction(gaze_range=0.5), seeds=[1, 2])
    spread = lambda tracks: np.mean([np.std(t.x) + np.std(t.y) for t in tracks])  # noqa: E731
    assert 0.4 <= spread(narrow) / spread(own) <= 0.7
    frames = lambda tracks: np.stack([t.frames()[:7200] for t in tracks])  # noqa: E731
    (own_slope, _), (narrow_slope, _) = main_sequence(frames(own)), main_sequence(frames(narrow))
    assert narrow_slope == pytest.approx(own_slope, rel=0.15)


def test_pupil_offset_moves_the_level_and_keeps_its_wander(model):
    own, wider = clips(model, Direction(), seeds=[1]), clips(model, Direction(pupil_offset_mm=1.5), seeds=[1])
    assert np.mean(wider[0].pupil_mm) - np.mean(own[0].pupil_mm) == pytest.approx(1.5, abs=0.2)
    assert np.std(np.diff(wider[0].pupil_mm)) == pytest.approx(np.std(np.diff(own[0].pupil_mm)), rel=0.2)
    assert 1.0 <= wider[0].pupil_mm.min() and wider[0].pupil_mm.max() <= 10.0


@pytest.mark.parametrize(
    "options, message",
    [
        (["--blink-rate", "70"], "above 60 blinks a minute"),
        (["--blink-rate", "5x"], "above 4x"),
        (["--blink-rate", "fast"], "is not a rate like"),
        (["--gaze-range", "2"], "from 0.1 to 1.5"),
        (["--pupil-offset", "-4"], "from -3 to 3 mm"),
        (["--pupil-offset", "1", "--model", "paper"], "need the event model"),
    ],
)
def test_bad_controls_are_one_line_and_status_2(tmp_path, capsys, options, message):
    status = main(["sample", "--ocean", CODE, "--duration", "4s", "-o", str(tmp_path / "o.glb"), *options])
    err = capsys.readouterr().err
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1 and not (tmp_path / "o.glb").exists()


def test_blink_rate_text():
    assert BlinkRate.parse(" 12/min ") == BlinkRate(per_minute=12.0) and BlinkRate.parse(".5x").of(20.0) == 10.0
    with pytest.raises(InputError):
        BlinkRate.parse("１２")  # digits of another script are refused like everywhere else
