"""The evaluation on small data it makes itself: the scores' exact values, the event detector on a
constructed signal, the splits, the classifier, the procedural baseline, and `gazeexport evaluate`."""

import json
import math

import numpy as np
import pytest

from gan.data.saccades import detect
from gan.data.stats import blinks_per_minute
from gan.data.windows import load_recordings, make_windows
from gan.evaluation import baseline
from gan.evaluation.metrics import accuracy, inception_score, mean_curve_movement, wasserstein_1
from gazeexport.cli import main
from gazeexport.core.gaze import device_to_directions
from helpers.tracks import make_hoppe


@pytest.fixture
def classifier():
    """gan.evaluation.classifier (torch), skipped where torch is not installed, as in test_paper_model."""
    return pytest.importorskip("gan.evaluation.classifier")


@pytest.fixture
def extras(classifier):
    """`gazeexport evaluate` needs torch (the classifier) and matplotlib (the figures)."""
    pytest.importorskip("matplotlib")


def test_inception_score_of_known_matrices():
    assert inception_score(np.eye(3)) == pytest.approx(3.0, abs=1e-9)  # confident and balanced: the maximum
    assert inception_score(np.tile([0.2, 0.3, 0.5], (4, 1))) == pytest.approx(1.0, abs=1e-9)  # every row alike
    p = np.array([[0.5, 0.5], [0.9, 0.1]])
    kl = [0.5 * math.log(0.5 / 0.7) + 0.5 * math.log(0.5 / 0.3), 0.9 * math.log(0.9 / 0.7) + 0.1 * math.log(0.1 / 0.3)]
    assert inception_score(p) == pytest.approx(math.exp(sum(kl) / 2), rel=1e-12)
    assert accuracy(p, np.array([1, 0])) == 0.5


def test_mean_curve_movement_tells_a_shared_trajectory_from_arbitrary_starts():
    t = np.arange(120) / 60
    shared = np.tile(np.sin(2 * np.pi * t)[None, :, None], (8, 1, 1))  # every window the same 1 Hz sine
    assert mean_curve_movement(shared)[0] == pytest.approx(np.sqrt(0.5), rel=1e-9)
    shifted = np.stack([np.sin(2 * np.pi * t + k * np.pi / 4) for k in range(8)])[:, :, None]  # the same, at 8 phases
    assert mean_curve_movement(shifted)[0] < 1e-12


def test_wasserstein_of_known_samples():
    assert wasserstein_1([0, 1], [1, 2]) == pytest.approx(1.0)  # a shift by 1
    assert wasserstein_1([0, 0, 1], [0, 1, 1]) == pytest.approx(1 / 3)  # a third of the mass moves by 1
    assert wasserstein_1([0, 1], [0.5]) == pytest.approx(0.5)  # unequal sizes
    assert wasserstein_1([3, 0, 7], [7, 3, 0]) == 0.0
    assert wasserstein_1([1, 5, 2], [0, 9]) == pytest.approx(wasserstein_1([0, 9], [1, 5, 2]))
    assert math.isnan(wasserstein_1([], [1.0]))


def angle(x0: float, x1: float, y: float = 0.5) -> float:
    a, b = device_to_directions(np.array([x0, x1]), np.array([y, y]))
    return float(np.degrees(np.arccos(np.clip(a @ b, -1, 1))))


def constructed_windows() -> np.ndarray:
    """Two windows with known events (frames at 60 Hz)."""
    w = np.zeros((2, 300, 4))
    w[..., 1], w[..., 2] = 0.5, 3.0
    x = w[0, :, 0]
    x[0], x[1:60], x[60:120], x[120], x[121:180], x[180:205], x[205:299], x[299] = (
        0.3,
        0.5,
        0.6,
        0.5,
        0.4,
        0.45,
        0.55,
        0.7,
    )
    w[0, 200:210, 3] = 1  # 10 frames; the jump at frame 205 happens inside it
    w[0, 260:266, 3] = 1  # 6 frames, onset 60 frames after the first
    w[1, :, 0] = 0.5
    w[1, 0:5, 3] = 1  # cut by the window's start: neither a duration nor an onset
    w[1, 100:110, 3] = 1
    w[1, 150:156, 3] = 1
    return w


@pytest.mark.parametrize("filtered", [False, True])
def test_event_detector_finds_the_constructed_events(filtered):
    measures = {
        name: values for name, (values, _) in detect(constructed_windows(), filtered=filtered).measures().items()
    }
    if not filtered:
        # kept: 0.5 -> 0.6 (1 frame), 0.6 -> 0.4 (2 frames), 0.4 -> 0.45; not the one cut by the start,
        # the one inside the blink, or the one cut by the end
        expected = [angle(0.5, 0.6), angle(0.6, 0.4), angle(0.4, 0.45)]
        np.testing.assert_allclose(measures["saccade_amplitude"], expected, rtol=1e-9)
        # landing frame to next start: 1 -> 59, 60 -> 119, 121 -> 179 (180 -> 204 touches the blink)
        np.testing.assert_allclose(measures["fixation_duration"], np.array([58, 59, 58]) / 60)
    else:  # the animation's filter keeps these saccades whole (its median does shift an edge by a frame or two)
        assert len(measures["saccade_amplitude"]) == 3
        np.testing.assert_allclose(
            measures["saccade_amplitude"], [angle(0.5, 0.6), angle(0.6, 0.4), angle(0.4, 0.45)], rtol=0.05
        )
    np.testing.assert_allclose(measures["blink_duration"], np.array([10, 6, 10, 6]) / 60)
    np.testing.assert_allclose(measures["blink_interval"], np.array([60, 50]) / 60)


def test_event_windows_point_back_to_their_window():
    found = detect(constructed_windows()).measures()
    assert found["saccade_amplitude"][1].tolist() == [0, 0, 0]
    assert found["blink_duration"][1].tolist() == [0, 0, 1, 1] and found["blink_interval"][1].tolist() == [0, 1]


def test_participant_folds_never_share_a_participant(classifier):
    owners = np.repeat([3, 5, 8, 9, 11, 12, 20], [4, 7, 2, 5, 3, 6, 1])
    folds = classifier.participant_folds(owners, 3, seed=1)
    tested = np.concatenate([test for _, test in folds])
    assert sorted(tested.tolist()) == list(range(len(owners)))  # every window tested exactly once
    for train, test in folds:
        assert not set(owners[train]) & set(owners[test]) and len(train) + len(test) == len(owners)
    assert [t.tolist() for _, t in classifier.participant_folds(owners, 3, seed=1)] == [t.tolist() for _, t in folds]
    with pytest.raises(ValueError):
        classifier.participant_folds(owners, 8, seed=0)


def test_random_split_is_the_paper_protocol(classifier):
    train, test = classifier.random_split(100, 0.1, seed=4)
    assert len(test) == 10 and len(train) == 90 and not set(train) & set(test)
    assert (
        classifier.random_split(100, 0.1, seed=4)[1].tolist()
        == test.tolist()
        != classifier.random_split(100, 0.1, seed=5)[1].tolist()
    )


def test_classifier_learns_a_separable_trait_and_is_deterministic(classifier):
    rng = np.random.default_rng(0)
    count = 640
    bins = rng.integers(0, 3, size=(count, 5))
    windows = np.zeros((count, 300, 4), np.float32)
    windows[..., 0] = rng.uniform(0.3, 0.7, size=(count, 1))
    windows[..., 1] = (0.2 + 0.3 * bins[:, 0])[:, None] + rng.normal(
        0, 0.02, size=(count, 300)
    )  # O's bin is where the eyes rest
    windows[..., 2] = rng.uniform(2.5, 4.0, size=(count, 300))
    joint_classes = np.unique(bins @ 3 ** np.arange(4, -1, -1))
    train, test = classifier.random_split(count, 0.25, seed=0)
    first = classifier.train_classifier(windows[train], bins[train], joint_classes, epochs=8, seed=3, progress=False)
    predicted = first.predict(windows[test])
    assert accuracy(predicted["O"], bins[test, 0]) > 0.9
    assert accuracy(predicted["C"], bins[test, 1]) < 0.6  # nothing in the windows tells C's bin
    again = classifier.train_classifier(
        windows[train], bins[train], joint_classes, epochs=8, seed=3, progress=False
    ).predict(windows[test])
    assert all(np.array_equal(predicted[h], again[h]) for h in predicted)
    wanted = classifier.targets(np.array([[0, 1, 2, 0, 1], [-1, 2, -1, -1, -1]]), joint_classes)
    assert wanted["C"].tolist() == [1, 2] and wanted["O"].tolist() == [0, -1] and wanted["joint"][1] == -1


@pytest.fixture(scope="module")
def hoppe(tmp_path_factory):
    return make_hoppe(
        tmp_path_factory.mktemp("hoppe"),
        {1: (1, 2, 3, 1, 2), 2: (3, 3, 1, 2, 1), 3: (2, 1, 2, 3, 3), 4: (1, 3, 2, 2, 1)},
    )


def test_baseline_follows_the_pooled_data(hoppe):
    recordings, _ = load_recordings(hoppe)
    real, _, _ = make_windows(recordings)
    fitted = baseline.fit(recordings, real)
    ours = baseline.sample(fitted, 200, np.random.default_rng(0))
    assert ours.shape == (200, 300, 4) and ours[..., :2].min() >= 0 and ours[..., :2].max() <= 1
    assert set(np.unique(ours[..., 3])) <= {0.0, 1.0}
    np.testing.assert_array_equal(ours, baseline.sample(fitted, 200, np.random.default_rng(0)))
    real_events, our_events = detect(real).measures(), detect(ours).measures()
    # make_hoppe's gaze jumps every 20 frames: the baseline's fixations and saccades follow
    assert np.median(our_events["fixation_duration"][0]) == pytest.approx(
        np.median(real_events["fixation_duration"][0]), abs=2 / 60
    )
    assert wasserstein_1(real_events["saccade_amplitude"][0], our_events["saccade_amplitude"][0]) < 0.1 * np.mean(
        real_events["saccade_amplitude"][0]
    )
    assert blinks_per_minute(ours[..., 3]) == pytest.approx(blinks_per_minute(real[..., 3]), rel=0.3)
    assert abs(ours[..., 2].mean() - real[..., 2].mean()) < 0.2


def test_report_folder_is_written_all_or_nothing(tmp_path):
    from gazeexport.core.atomic import write_folder
    from gazeexport.core.errors import InputError

    out = tmp_path / "report"
    write_folder(out, {"a.md": b"one", "b.json": b"{}"})
    with pytest.raises(InputError, match="exists; pass --force"):
        write_folder(out, {"a.md": b"two"})
    with pytest.raises(InputError, match="cannot write"):  # the second file cannot be made: the old folder stays
        write_folder(out, {"a.md": b"two", "missing/b.json": b"{}"}, force=True)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == {"a.md": b"one", "b.json": b"{}"}
    write_folder(out, {"c.png": b"png"}, force=True)
    assert [p.name for p in out.iterdir()] == ["c.png"]
    assert [p.name for p in tmp_path.iterdir()] == ["report"]  # no staging or old folder left


def test_force_never_replaces_a_report_folder_that_holds_an_input(extras, tmp_path, capsys):
    from gazeexport.core.atomic import write_folder
    from gazeexport.core.errors import InputError

    hoppe = make_hoppe(tmp_path / "hoppe", {1: (1, 2, 3, 1, 2)}, samples=300)
    listing = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    for output in (hoppe, tmp_path):  # the data set, and a folder above it
        status, _, err = run(capsys, "evaluate", "--data", hoppe, "-o", output, "--windows", "2", "--force")
        assert status == 2 and "an input of this command" in err and err.count("\n") == 1
    with pytest.raises(InputError, match="holds"):
        write_folder(tmp_path, {"a.md": b"one"}, force=True, inputs=(hoppe / "data",))
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == listing


def run(capsys, *args: str) -> tuple[int, str, str]:
    status = main([str(a) for a in args])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_evaluate_end_to_end(extras, hoppe, tmp_path, capsys):
    out = tmp_path / "report"
    status, stdout, _ = run(
        capsys, "evaluate", "--data", hoppe, "-o", out, "--windows", "12", "--epochs", "1", "--folds", "2"
    )
    assert status == 0, stdout
    assert {p.name for p in out.iterdir()} == {
        "report.md",
        "metrics.json",
        "eval_gaze.png",
        "eval_pupil.png",
        "eval_blinks.png",
        "eval_events.png",
        "eval_traces.png",
    }
    assert all((out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for name in ("eval_gaze.png", "eval_events.png"))
    metrics = json.loads((out / "metrics.json").read_text())
    disjoint = metrics["protocols"]["participant-disjoint"]
    assert disjoint["classifiers"] == 2 and sorted(sum(disjoint["test_participants"], [])) == [1, 2, 3, 4]
    assert metrics["protocols"]["paper"]["real"]["O"]["windows"] == round(0.1 * metrics["data"]["windows"])
    assert metrics["synthetic_sets"] == {
        "O": 36,
        "C": 36,
        "E": 36,
        "A": 36,
        "N": 36,
        "joint": 36,
        "joint-data": 36,
        "baseline": 36,
    }
    for protocol in metrics["protocols"].values():
        for head, scores in protocol["real"].items():
            assert 1 - 1e-6 <= scores["inception_score"] <= (3 if head != "joint" else 4) + 1e-6
    movement = metrics["mean_curve_movement"]
    assert set(movement) == {"real", "trait model", "joint model", "joint model (data codes)", "baseline"}
    assert all(len(v) == 3 and min(v) >= 0 for v in movement.values())
    realism = metrics["realism"]
    assert list(realism["realism"]) == ["real", "evaluated (durupinar-cgan-1d)", "events (shipped)", "baseline"]
    assert list(realism["two_sample"]) == list(realism["two_sample_control"]) == ["bridged", "well-tracked"]
    assert all(0.0 <= a <= 1.0 for by_source in realism["two_sample"].values() for a in by_source.values())
    assert set(realism["closer_than_baseline"]) == {"evaluated (durupinar-cgan-1d)", "events (shipped)"}
    report = (out / "report.md").read_text()
    assert "## Realism as a viewer sees it (gan.evaluation.realism)" in report and "| events (shipped) |" in report
    assert "| boosted two-sample accuracy (0.5: indistinguishable) | vs bridged | vs well-tracked |" in report
    assert "## Shared trajectory (mean-curve movement)" in report
    assert (
        "## Protocol: participant-disjoint" in report
        and "| paper: real test IS | 2.87 | 2.63 | 2.88 | 2.78 | 2.89 | 15.62 |" in report
    )
    assert f"wrote {out / 'report.md'}" in stdout
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging folder left behind

    before = (out / "metrics.json").read_bytes()
    status, _, err = run(capsys, "evaluate", "--data", hoppe, "-o", out, "--windows", "12", "--epochs", "1")
    assert status == 2 and "exists; pass --force" in err and err.count("\n") == 1
    assert (out / "metrics.json").read_bytes() == before


def test_evaluate_is_deterministic_for_a_seed(extras, hoppe):
    from gan.evaluation.run import EvalConfig, evaluate, load_models
    from gan.sampling import SHIPPED_SETS

    models = load_models(SHIPPED_SETS["paper"] / "E")  # one trait model: the joint sets and figures' fallbacks drop out
    runs = [
        evaluate(hoppe, models, EvalConfig(windows=4, epochs=1, folds=2, seed=seed), progress=False, log=lambda _: None)
        for seed in (5, 5, 6)
    ]
    metrics = [json.loads(files["metrics.json"]) for files in runs]
    for m in metrics:
        m.pop("wall_time_s")
    assert list(metrics[0]["synthetic_sets"]) == ["E", "baseline"]
    assert metrics[0] == metrics[1] and metrics[0] != metrics[2]
    assert all(runs[0][name] == runs[1][name] for name in runs[0] if name.endswith(".png"))


@pytest.mark.parametrize(
    "case, expected",
    [
        ("missing data", "is not a Hoppe data set folder"),
        ("bad model", "unreadable"),
        ("negative seed", "Invalid value for '--seed'"),
    ],
)
def test_evaluate_bad_input_is_one_line(extras, hoppe, tmp_path, capsys, case, expected):
    args = ["evaluate", "--data", hoppe, "-o", tmp_path / "report", "--windows", "2", "--epochs", "1"]
    if case == "missing data":
        args[2] = tmp_path / "nowhere"
    elif case == "bad model":
        (tmp_path / "m.safetensors").write_bytes(b"not a checkpoint")
        (tmp_path / "m.json").write_text(json.dumps({"format": "gazeexport-gan/1", "tensors": {}}))
        args += ["--model", tmp_path / "m"]
    else:
        args += ["--seed", "-1"]
    status, _, err = run(capsys, *args)
    assert status == 2 and expected in err and err.count("\n") == 1 and err.startswith("gazeexport: error: ")
    assert not (tmp_path / "report").exists()
