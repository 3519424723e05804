"""`gazeexport sample` with the shipped models: files, determinism, seams, bad input."""

import shutil

import numpy as np
import pytest

from gan.data.labels import joint_class, parse_code
from gan.data.stats import seam_ratio
from gan.paper.generate import generate_channels
from gan.sampling import SHIPPED, SHIPPED_SETS, load_model, sample
from gazeexport.cli import main
from gazeexport.core.track import read_track_csv
from gazeexport.validate import validate_file


def run(capsys, *args):
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.mark.parametrize("kind, folder", [("event-mdn", SHIPPED), ("durupinar-cgan-1d", SHIPPED_SETS["paper"])])
def test_shipped_models_load(kind, folder):
    for name in ("joint", "O", "C", "E", "A", "N"):
        model = load_model(folder / name)
        assert model.name == name and model.checkpoint.architecture.classes == (243 if name == "joint" else 3)
        assert model.checkpoint.architecture.kind == kind


def test_default_outputs_in_current_folder(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, _ = run(capsys, "sample", "--ocean", "hmlhl", "--duration", "10s", "--seed", "3")
    assert status == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["HMLHL_s3.csv", "HMLHL_s3.glb", "HMLHL_s3.usda"]
    assert "wrote HMLHL_s3.glb" in out and "from the joint model (event MDN, seed 3)" in out
    track = read_track_csv(tmp_path / "HMLHL_s3.csv")
    assert track.duration == pytest.approx(10.0) and np.all((track.x >= 0) & (track.x <= 1))
    for name in ("HMLHL_s3.glb", "HMLHL_s3.usda"):
        assert validate_file(tmp_path / name).count("error") == 0


def test_same_seed_same_bytes(tmp_path, capsys):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        assert (
            run(
                capsys,
                "sample",
                "--ocean",
                "LMHML",
                "--duration",
                "8s",
                "--seed",
                "11",
                "-o",
                str(tmp_path / folder / "g.glb"),
                "--format",
                "glb,usdc,csv",
            )[0]
            == 0
        )
    for name in ("g.glb", "g.usdc", "g.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    assert (
        run(capsys, "sample", "--ocean", "LMHML", "--duration", "8s", "--seed", "12", "-o", str(tmp_path / "c.csv"))[0]
        == 0
    )
    assert (tmp_path / "c.csv").read_bytes() != (tmp_path / "a" / "g.csv").read_bytes()


def test_single_letter_uses_the_trait_model(tmp_path, capsys):
    status, out, _ = run(capsys, "sample", "--ocean", "??h??", "--duration", "5s", "-o", str(tmp_path / "e.csv"))
    assert status == 0 and "??H?? from the E model" in out
    assert [p.name for p in tmp_path.iterdir()] == ["e.csv"]  # -o x.csv writes only the track


@pytest.mark.parametrize("code", ["HMLHL", "MHMLM", "LLLLL"])
def test_paper_model_seams_are_invisible_over_ten_minutes(code):
    model = load_model(SHIPPED_SETS["paper"] / "joint")
    channels, seams = generate_channels(model.generator, joint_class(parse_code(code)), 600 * 60, seed=0)
    assert len(seams) > 500 and seam_ratio(model.normaliser.decode(channels), seams) <= 1.5


@pytest.mark.parametrize(
    "args, expected",
    [
        (["--ocean", "HMLH"], "five letters"),
        (["--ocean", "HMLHX"], "five letters"),
        (["--ocean", ""], "five letters"),
        (["--ocean", "HMLHL", "--duration", "0"], "more than 0 s"),
        (["--ocean", "HMLHL", "--duration", "-5s"], "is not a length of time"),
        (["--ocean", "HMLHL", "--duration", "soon"], "is not a length of time"),
        (["--ocean", "HMLHL", "--duration", "100h"], "at most 7200 s"),
        (["--ocean", "HMLHL", "--seed", "1.5"], "is not a whole number"),
        (["--ocean", "HMLHL", "--seed", "-3"], "is not a whole number"),
        (["--ocean", "HMLHL", "--seed", "\uff11"], "is not a whole number"),  # full-width 1: int() would read it
        (["--ocean", "HMLHL", "--duration", "\u0663s"], "is not a length of time"),  # Arabic-Indic 3
        (["--ocean", "HMLHL", "--duration", "3\uff53"], "is not a length of time"),  # full-width s
        (["--ocean", "HMLHL", "--model", "/nonexistent/model"], "is missing"),
    ],
)
def test_bad_input(tmp_path, capsys, args, expected):
    status, _, err = run(capsys, "sample", *args, "-o", str(tmp_path / "g.glb"))
    assert status == 2 and expected in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_corrupted_and_mismatched_checkpoints(tmp_path, capsys):
    shutil.copy(SHIPPED / "E.json", tmp_path / "E.json")
    (tmp_path / "E.safetensors").write_bytes(b"garbage that is no safetensors file")
    status, _, err = run(
        capsys, "sample", "--ocean", "??H??", "--model", str(tmp_path / "E"), "-o", str(tmp_path / "g.csv")
    )
    assert status == 2 and "unreadable" in err
    shutil.copy(SHIPPED / "joint.safetensors", tmp_path / "E.safetensors")  # another model's weights
    status, _, err = run(
        capsys, "sample", "--ocean", "??H??", "--model", str(tmp_path / "E"), "-o", str(tmp_path / "g.csv")
    )
    assert status == 2 and "metadata does not match its weights" in err
    status, _, err = run(
        capsys, "sample", "--ocean", "HMLHL", "--model", str(SHIPPED / "E"), "-o", str(tmp_path / "g.csv")
    )
    assert status == 2 and "is the E model; code HMLHL needs the joint model" in err
    assert not (tmp_path / "g.csv").exists()


def test_paper_model_by_name_and_loops(tmp_path, capsys):
    status, out, _ = run(
        capsys, "sample", "--ocean", "HMLHL", "--duration", "5s", "--model", "paper", "-o", str(tmp_path / "p.csv")
    )
    assert status == 0 and "from the joint model (paper cGAN, seed" in out
    paper = read_track_csv(tmp_path / "p.csv")
    expected = sample(load_model(SHIPPED_SETS["paper"] / "joint"), joint_class(parse_code("HMLHL")), 5.0, seed=0)
    np.testing.assert_allclose(paper.x, expected.x, atol=1e-6)
    status, _, err = run(
        capsys, "sample", "--ocean", "HMLHL", "--model", "paper", "--loop", "-o", str(tmp_path / "q.csv")
    )
    assert status == 2 and "--loop needs the event model" in err and not (tmp_path / "q.csv").exists()
    assert (
        run(capsys, "sample", "--ocean", "HMLHL", "--duration", "20s", "--loop", "-o", str(tmp_path / "l.csv"))[0] == 0
    )
    looped = read_track_csv(tmp_path / "l.csv")
    first, last = (np.array([looped.x[k], looped.y[k], looped.pupil_mm[k], looped.blink[k]]) for k in (0, -1))
    np.testing.assert_allclose(last, first, atol=1e-6)  # CSV precision


def test_sample_track_units():
    track = sample(load_model(SHIPPED / "N"), 1, 3.0, seed=0)
    assert track.time[-1] == pytest.approx(3.0) and set(np.unique(track.blink)) <= {0, 1}
    assert np.all((track.pupil_mm > 1) & (track.pupil_mm < 10))


def test_the_same_seed_gives_the_same_bytes_whatever_the_blas_threads(tmp_path):
    """Multithreaded BLAS sums in another order; sampling runs it single-threaded (threadpoolctl)."""
    import os
    import subprocess
    import sys

    outputs = {}
    for threads in ("1", "2"):
        folder = tmp_path / threads
        folder.mkdir()
        environment = {**os.environ, "OMP_NUM_THREADS": threads, "OPENBLAS_NUM_THREADS": threads}
        command = [sys.executable, "-m", "gazeexport", "sample", "--ocean", "LHLMM", "--seed", "1", "--duration", "20s"]
        subprocess.run(
            [*command, "--format", "csv", "-o", str(folder / "t")], env=environment, check=True, capture_output=True
        )
        outputs[threads] = (folder / "t.csv").read_bytes()
    assert outputs["1"] == outputs["2"]
