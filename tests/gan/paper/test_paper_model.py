"""The learning side on small data it makes itself: windows, the numpy generator, checkpoints,
training with resume, and seamless generation."""

import msgspec
import numpy as np
import pytest

from gan.common.checkpoint import load_checkpoint, save_checkpoint
from gan.data.labels import JOINT, Conditioning
from gan.data.windows import labels_for, load_recordings, make_windows
from gan.paper.generate import MARGIN, OVERLAP, SETTLE, NumpyGenerator, PaperArchitecture, generate_channels
from gan.paper.normaliser import Normaliser
from gazeexport.core.errors import InputError
from helpers.tracks import make_hoppe

torch = pytest.importorskip("torch")

from gan.paper import models  # noqa: E402
from gan.paper.train import TrainConfig, train  # noqa: E402


@pytest.fixture(scope="module")
def hoppe(tmp_path_factory):
    return make_hoppe(tmp_path_factory.mktemp("hoppe"), {0: (1, 2, 3, 1, 2), 1: (3, 3, 1, 2, 1)})


def test_windows_are_blink_aware(hoppe):
    recordings, summary = load_recordings(hoppe)
    assert summary.used == [0, 1] and summary.skipped == {}
    assert recordings[0].bins == (2, 1, 1, 0, 0)  # O, C, E, A, N from the file's N, E, O, A, C
    windows, bins, owners = make_windows(recordings, length=300, stride=60)
    starts = [s for s in range(0, 1500 - 300 + 1, 60) if not (s < 660 and s + 300 > 600)]  # the 1 s loss excludes
    assert len(windows) == 2 * len(starts)
    assert windows[..., 3].sum() > 0 and windows[..., :2].max() <= 1  # blinks kept, gaze in range
    with pytest.raises(InputError, match="no window passes"):
        make_windows(recordings, length=300, stride=60, strict=True)  # every window has a zero-pupil blink
    assert labels_for(bins, JOINT)[0] == 2 * 81 + 1 * 27 + 1 * 9 and labels_for(bins, Conditioning("E"))[0] == 1


def test_normaliser_round_trip():
    raw = np.zeros((2, 300, 4), np.float32)
    raw[..., 0], raw[..., 1], raw[..., 2] = 0.25, 0.75, np.linspace(2, 6, 300)
    raw[0, 100:106, 3] = 1
    normaliser = Normaliser.fit(raw)
    encoded = normaliser.encode(raw)
    assert encoded.min() >= -1 and encoded.max() <= 1
    decoded = normaliser.decode(encoded)
    np.testing.assert_allclose(decoded[..., :3], raw[..., :3], atol=1e-5)
    np.testing.assert_array_equal(decoded[..., 3], raw[..., 3])


@pytest.mark.parametrize("condition, classes", [("joint", 243), ("E", 3)])
def test_numpy_generator_equals_torch(condition, classes):
    torch.manual_seed(3)
    generator = models.Generator(Conditioning(condition))
    for norm in (generator.norm1, generator.norm2):  # non-trivial running statistics
        norm.running_mean.uniform_(-0.5, 0.5)
        norm.running_var.uniform_(0.5, 2.0)
    generator.eval()
    noise = torch.randn(16, models.LATENT)
    labels = torch.randint(0, classes, (16,))
    with torch.no_grad():
        expected = generator(noise, labels).numpy()
    tensors = {k: v.numpy() for k, v in generator.state_dict().items()}
    architecture = PaperArchitecture(
        condition=condition,
        classes=classes,
        latent=models.LATENT,
        length=300,
        embedding=models.EMBEDDING,
        kernel=models.KERNEL,
    )
    ours = NumpyGenerator(tensors, architecture)(noise.numpy(), labels.numpy())
    assert np.abs(ours - expected).max() < 1e-5


def test_checkpoint_round_trip_and_bad_files(tmp_path):
    tensors = {"a.weight": np.arange(6, dtype=np.float32).reshape(2, 3)}
    save_checkpoint(tmp_path / "m", tensors, {"architecture": {"x": 1}})
    loaded, meta = load_checkpoint(tmp_path / "m.safetensors")
    np.testing.assert_array_equal(loaded["a.weight"], tensors["a.weight"])
    assert meta["architecture"] == {"x": 1}
    with pytest.raises(InputError, match="is missing"):
        load_checkpoint(tmp_path / "nothing")
    (tmp_path / "bad.safetensors").write_bytes(b"\x80\x04 not safetensors, maybe a pickle")
    (tmp_path / "bad.json").write_text((tmp_path / "m.json").read_text())
    with pytest.raises(InputError, match="unreadable"):
        load_checkpoint(tmp_path / "bad")
    save_checkpoint(tmp_path / "other", {"a.weight": np.zeros((3, 3), np.float32)}, {})
    (tmp_path / "other.json").write_text((tmp_path / "m.json").read_text())  # metadata of another model
    with pytest.raises(InputError, match="metadata does not match its weights"):
        load_checkpoint(tmp_path / "other")
    (tmp_path / "m.json").write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        load_checkpoint(tmp_path / "m")


def test_training_is_deterministic_and_resumes(hoppe, tmp_path):
    config = dict(condition="joint", seed=1, batch=8, stride=100, checkpoint_every=1)
    train(hoppe, TrainConfig(epochs=2, **config), tmp_path / "a", progress=False, log=lambda line: None)
    train(hoppe, TrainConfig(epochs=3, **config), tmp_path / "a", progress=False, log=lambda line: None)  # resumes
    train(hoppe, TrainConfig(epochs=3, **config), tmp_path / "b", progress=False, log=lambda line: None)  # straight
    assert (tmp_path / "a" / "joint.safetensors").read_bytes() == (tmp_path / "b" / "joint.safetensors").read_bytes()
    tensors, meta = load_checkpoint(tmp_path / "a" / "joint")
    assert meta["epochs_done"] == 3 and meta["data"]["used"] == [0, 1] and meta["architecture"]["classes"] == 243
    assert set(meta["data"]["per_bin"]) == set("OCEAN") and meta["normaliser"]["pupil_min_mm"] > 0
    with pytest.raises(InputError, match="another configuration"):
        train(
            hoppe,
            TrainConfig(epochs=4, **{**config, "stride": 50}),
            tmp_path / "a",
            progress=False,
            log=lambda line: None,
        )


class StepGenerator:
    """A stand-in generator whose windows hold a constant gaze per window (so any seam would show)."""

    length, latent = 300, 100

    def windows(self, noise, labels):
        level = np.tanh(noise[:, -1:])[:, :, None]  # the last noise entry sets the window's gaze
        out = np.repeat(np.repeat(level, 300, axis=1), 4, axis=2)
        out[..., 3] = -1
        return out


def test_generation_length_seams_and_determinism():
    frames = 5000
    channels, seams = generate_channels(StepGenerator(), 0, frames, seed=4)
    again, _ = generate_channels(StepGenerator(), 0, frames, seed=4)
    assert channels.shape == (frames, 4) and np.array_equal(channels, again)
    steps = np.abs(np.diff(channels[:, 0]))
    settling = {seam + k for seam in seams for k in range(SETTLE + 1)}
    assert set(np.flatnonzero(steps > 1e-9) + 1) <= settling  # the gaze moves only as a window settles in
    assert steps.max() < 1.6 * 2 / SETTLE  # levels lie in [-1, 1]: no jump, a fade over SETTLE frames
    assert len(seams) == int(np.ceil((frames - (300 - 2 * MARGIN)) / (300 - 2 * MARGIN - OVERLAP)))


def test_decoding_drops_closures_shorter_than_a_blink():
    normaliser = Normaliser(2.0, 8.0)
    channels = -np.ones((1, 40, 4), np.float32)
    channels[0, 5:7, 3] = 0.5  # 2 frames: a flicker
    channels[0, 20:24, 3] = 0.5  # 4 frames: a blink
    blink = normaliser.decode(channels)[0, :, 3]
    assert np.flatnonzero(blink).tolist() == [20, 21, 22, 23]


def test_train_command_and_bad_data(hoppe, tmp_path, capsys):
    from gazeexport.cli import main

    assert (
        main(
            [
                "train",
                "--data",
                str(hoppe),
                "--kind",
                "paper",
                "--condition",
                "E",
                "--epochs",
                "1",
                "--out",
                str(tmp_path / "m"),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "used 2 participants: 0, 1" in out and "wrote" in out
    tensors, meta = load_checkpoint(tmp_path / "m" / "E")
    assert meta["architecture"]["condition"] == "E" and meta["config"]["epochs"] == 1
    assert main(["train", "--data", str(tmp_path / "nowhere"), "--out", str(tmp_path / "x")]) == 2
    broken = make_hoppe(tmp_path / "broken", {0: (1, 2, 3, 1, 2)})
    events = broken / "data" / "Participant00" / "events.csv"
    events.write_text("\n".join(events.read_text().splitlines()[:-10]) + "\n")
    assert main(["train", "--data", str(broken), "--out", str(tmp_path / "y")]) == 2
    err = capsys.readouterr().err
    assert "is not a Hoppe data set folder" in err and "its files have 1500, 1500 and 1490 rows" in err
    assert not (tmp_path / "y").exists()


def test_blink_model_follows_the_data(hoppe):
    from gan.common import blinks
    from gan.data.stats import blinks_per_minute

    recordings, _ = load_recordings(hoppe)
    windows, bins, _ = make_windows(recordings)
    for conditioning, label in ((Conditioning("N"), 0), (JOINT, labels_for(bins, JOINT)[0])):
        model = msgspec.convert(blinks.fit(recordings, windows, bins, conditioning), blinks.BlinkFit)
        rng = np.random.default_rng(0)
        flags = np.stack([blinks.sample(model, int(label), 300, rng) for _ in range(2000)])
        real = blinks_per_minute(windows[labels_for(bins, conditioning) == label, :, 3])
        assert blinks_per_minute(flags) == pytest.approx(real, rel=0.1)  # 20 per minute here
        starts = np.flatnonzero(np.diff(flags[0].astype(int)) == 1)
        assert np.all(np.diff(starts) > 6)  # blinks never overlap
    assert (
        blinks.sample(model, 0, 100, np.random.default_rng(5)).tolist()
        == blinks.sample(model, 0, 100, np.random.default_rng(5)).tolist()
    )
