"""The command line: outputs, and bad input as one line on stderr, exit status 2, no files left."""

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from gazeexport.cli import main
from gazeexport.formats import glb
from helpers.tracks import write_synthetic, write_track_csv


@pytest.fixture
def track_csv(tmp_path: Path) -> Path:
    return write_track_csv(tmp_path)


def run(capsys, *args: str) -> tuple[int, str, str]:
    status = main(list(args))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def files_in(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def test_export_writes_each_format(tmp_path, track_csv, capsys):
    status, out, _ = run(capsys, "export", str(track_csv), "-o", str(tmp_path / "gaze.glb"), "--format", "glb,gltf,csv")
    assert status == 0
    assert files_in(tmp_path) == {"track.csv", "gaze.glb", "gaze.gltf", "gaze.bin", "gaze.csv"}
    assert (tmp_path / "gaze.csv").read_bytes() == track_csv.read_bytes()
    assert f"wrote {tmp_path / 'gaze.glb'}" in out


def test_export_is_byte_identical_across_runs(tmp_path, track_csv, capsys):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        assert run(capsys, "export", str(track_csv), "-o", str(tmp_path / folder / "gaze.glb"))[0] == 0
    assert (tmp_path / "a" / "gaze.glb").read_bytes() == (tmp_path / "b" / "gaze.glb").read_bytes()


def test_existing_output_needs_force(tmp_path, track_csv, capsys):
    out = tmp_path / "gaze.glb"
    out.write_bytes(b"keep me")
    status, _, err = run(capsys, "export", str(track_csv), "-o", str(out))
    assert status == 2 and "exists; pass --force" in err and out.read_bytes() == b"keep me"
    assert run(capsys, "export", str(track_csv), "-o", str(out), "--force")[0] == 0
    assert out.read_bytes()[:4] == glb.MAGIC


@pytest.mark.parametrize(
    "content, expected",
    [
        ("time,x,y,blink\n0,0.5,0.5,0\n", "lacks column(s) pupil_mm"),
        ("time,x,y,pupil_mm,blink\n0,0.5,nan,3,0\n1,0.5,0.5,3,0\n", "non-finite"),
        ("time,x,y,pupil_mm,blink\n1,0.5,0.5,3,0\n0,0.5,0.5,3,0\n", "increase strictly"),
        ("time,x,y,pupil_mm,blink\n0,-0.2,0.5,3,0\n1,0.5,0.5,3,0\n", "allowed is 0 to 1"),
        ("", "is empty"),
    ],
)
def test_bad_track_is_one_line_and_writes_nothing(tmp_path, capsys, content, expected):
    bad = tmp_path / "bad.csv"
    bad.write_text(content)
    status, out, err = run(capsys, "export", str(bad), "-o", str(tmp_path / "gaze.glb"), "--format", "glb,gltf")
    assert status == 2
    assert expected in err and err.count("\n") == 1 and err.startswith("gazeexport: error: ")
    assert files_in(tmp_path) == {"bad.csv"}


@pytest.mark.parametrize(
    "args, expected",
    [
        (["-o", "{tmp}/gaze.fbx"], "unknown output extension '.fbx'"),
        (["-o", "{tmp}/gaze.glb", "--format", "glb,obj"], "unknown format 'obj'"),
        (["-o", "{tmp}/missing/gaze.glb"], "does not exist"),
        (["-o", "{tmp}/gaze.glb", "--fps", "0"], "fps must be 1 to 240, not 0"),
        (["-o", "{tmp}/gaze.glb", "--rig", "dragon"], "unknown rig 'dragon'"),
        (["-o", "{tmp}/gaze.glb", "--bogus"], "No such option"),
    ],
)
def test_bad_options(tmp_path, track_csv, capsys, args, expected):
    before = files_in(tmp_path)
    status, _, err = run(capsys, "export", str(track_csv), *[a.format(tmp=tmp_path) for a in args])
    assert status == 2 and expected in err and err.count("\n") == 1
    assert files_in(tmp_path) == before


def test_unwritable_folder(track_csv, capsys):
    status, _, err = run(capsys, "export", str(track_csv), "-o", "/proc/gaze.glb")  # not writable, even for root
    assert status == 2 and "cannot write /proc/gaze.glb" in err and err.count("\n") == 1


def test_failed_write_leaves_no_partial_file(tmp_path, track_csv, capsys, monkeypatch):
    import gazeexport.core.atomic as atomic

    def broken_replace(source, target):
        raise OSError(28, "No space left on device", str(target))

    monkeypatch.setattr(atomic.os, "replace", broken_replace)
    status, _, err = run(capsys, "export", str(track_csv), "-o", str(tmp_path / "gaze.glb"), "--format", "glb,gltf")
    assert status == 2 and "No space left on device" in err
    assert files_in(tmp_path) == {"track.csv"}


def test_hoppe_folder_errors(tmp_path, capsys):
    out = str(tmp_path / "p.glb")
    assert (
        "not a Hoppe data set folder"
        in run(capsys, "export", "--hoppe", str(tmp_path), "--participant", "1", "-o", out)[2]
    )
    (tmp_path / "data" / "Participant03").mkdir(parents=True)
    (tmp_path / "data" / "Participant03" / "events.csv").write_text("event strings\nBlink\n")
    status, _, err = run(capsys, "export", "--hoppe", str(tmp_path), "--participant", "7", "-o", out)
    assert status == 2 and "participant 7 is not in" in err
    status, _, err = run(capsys, "export", "--hoppe", str(tmp_path), "--participant", "3", "-o", out)
    assert status == 2 and "incomplete in this copy: gaze_positions.csv, pupil_diameter.csv missing" in err
    assert "--participant" in run(capsys, "export", "--hoppe", str(tmp_path), "-o", out)[2]
    assert not (tmp_path / "p.glb").exists()


def test_console_script_and_module_entry_points(tmp_path, track_csv):
    for command in ([sys.executable, "-m", "gazeexport"], [str(Path(sys.executable).with_name("gazeexport"))]):
        result = subprocess.run(
            [*command, "export", str(track_csv), "-o", str(tmp_path / "x.fbx")], capture_output=True, text=True
        )
        assert result.returncode == 2 and result.stderr.startswith("gazeexport: error: unknown output extension")
    result = subprocess.run([sys.executable, "-m", "gazeexport", "rigs"], capture_output=True, text=True)
    assert result.returncode == 0 and "eyeBlinkLeft" in result.stdout


@pytest.mark.parametrize(
    "command",
    [
        ["export", "{track}", "-o", "{target}", "--force"],
        ["sample", "--ocean", "HMLHL", "--duration", "1s", "-o", "{target}", "--force"],
        ["plot", "{track}", "-o", "{target}", "--force"],
    ],
    ids=["export", "sample", "plot"],
)
@pytest.mark.parametrize("special", ["fifo", "symlink to a fifo", "symlink to /dev/null", "folder"])
def test_force_never_replaces_a_special_file_or_a_folder(tmp_path, track_csv, capsys, command, special):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    target = tmp_path / ("out.png" if command[0] == "plot" else "out.glb")
    if special == "fifo":
        os.mkfifo(target)
    elif special == "folder":
        target.mkdir()
    else:
        target.symlink_to(fifo if special == "symlink to a fifo" else "/dev/null")
    status, _, err = run(capsys, *[a.format(track=track_csv, target=target) for a in command])
    expected = "is a folder" if special == "folder" else "an output replaces only regular files, even with --force"
    assert status == 2 and expected in err and err.count("\n") == 1
    assert stat.S_ISFIFO(fifo.stat().st_mode) and stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert target.is_dir() if special == "folder" else not stat.S_ISREG(target.stat().st_mode)
    assert files_in(tmp_path) == {"track.csv", "pipe", target.name}


@pytest.mark.parametrize("command", ["sample", "export"])
def test_an_output_stem_that_is_a_device_or_fifo_is_refused(tmp_path, track_csv, capsys, command):
    """-o /dev/null --format glb would write /dev/null.glb beside the device; -o naming a special file (or a link
    to one) is one line, exit 2, and nothing is written anywhere."""
    import os

    os.mkfifo(tmp_path / "pipe")
    (tmp_path / "null").symlink_to("/dev/null")
    source = ["sample", "--ocean", "HMLHL", "--duration", "1s"] if command == "sample" else ["export", str(track_csv)]
    for stem, kind in (("pipe", "a FIFO"), ("null", "a character device")):
        before = sorted(p.name for p in tmp_path.iterdir())
        assert main([*source, "-o", str(tmp_path / stem), "--format", "glb,csv"]) == 2
        said = capsys.readouterr().err.strip()
        assert said.count("\n") == 0 and f"is {kind}; -o takes a file name" in said, said
        assert sorted(p.name for p in tmp_path.iterdir()) == before


@pytest.mark.parametrize(
    "args, victim",
    [
        (["export", "{track}", "-o", "{track}", "--force"], "track.csv"),
        (["export", "{track}", "-o", "{tmp}/track.glb", "--format", "glb,csv", "--force"], "track.csv"),
        (["export", "{track}", "-o", "{tmp}/hard.csv", "--force"], "track.csv"),
        (["export", "{track}", "-o", "{tmp}/link.csv", "--force"], "track.csv"),
        (["plot", "{tmp}/trace.png", "-o", "{tmp}/trace.png", "--force"], "trace.png"),
        (["plot", "{tmp}/trace.png", "-o", "{tmp}/hard.png", "--force"], "trace.png"),
        (["plot", "{tmp}/clip.gltf", "-o", "{tmp}/clip.png", "--force"], "clip.png"),
    ],
    ids=[
        "export onto its track",
        "export --format beside",
        "export hard link",
        "export symlink",
        "plot onto its input",
        "plot hard link",
        "plot onto a .gltf's buffer",
    ],
)
def test_force_never_replaces_an_input_of_the_command(tmp_path, track_csv, capsys, args, victim):
    (tmp_path / "trace.png").write_bytes(track_csv.read_bytes())  # a track CSV by another name
    os.link(track_csv, tmp_path / "hard.csv")
    os.link(tmp_path / "trace.png", tmp_path / "hard.png")
    (tmp_path / "link.csv").symlink_to(track_csv)
    clip = tmp_path / "clip.gltf"
    write_synthetic(tmp_path, "clip", formats=("gltf",))
    clip.write_text(clip.read_text().replace('"clip.bin"', '"clip.png"'))
    (tmp_path / "clip.bin").rename(tmp_path / "clip.png")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    status, _, err = run(capsys, *[a.format(track=track_csv, tmp=tmp_path) for a in args])
    assert status == 2 and "an input of this command" in err and victim in err and err.count("\n") == 1
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def test_force_replaces_a_regular_file_that_is_no_input_and_a_symlink_itself(tmp_path, track_csv, capsys):
    out, kept = tmp_path / "gaze.glb", tmp_path / "kept.glb"
    out.write_bytes(b"old")
    kept.write_bytes(b"kept")
    (tmp_path / "link.glb").symlink_to(kept)
    assert run(capsys, "export", str(track_csv), "-o", str(out))[0] == 2  # refused without --force, as before
    assert run(capsys, "export", str(track_csv), "-o", str(out), "--force")[0] == 0
    assert out.read_bytes()[:4] == glb.MAGIC
    assert run(capsys, "export", str(track_csv), "-o", str(tmp_path / "link.glb"), "--force")[0] == 0
    assert not (tmp_path / "link.glb").is_symlink() and kept.read_bytes() == b"kept"  # the link replaced, not its file


@pytest.fixture
def characters(tmp_path) -> Path:
    """tmp_path/char: the reference head as char.gltf (with char.bin) and char.usdc, and top.usda sublayering it."""
    from pxr import Usd

    folder = tmp_path / "char"
    folder.mkdir()
    write_synthetic(folder, "char", formats=("gltf", "usdc"))
    stage = Usd.Stage.CreateNew(str(folder / "top.usda"))
    stage.GetRootLayer().subLayerPaths.append("char.usdc")
    stage.GetRootLayer().Save()
    return folder


@pytest.mark.parametrize(
    "command",
    [["export", "{track}"], ["sample", "--ocean", "HMLHL", "--duration", "1s"]],
    ids=["export", "sample"],
)
@pytest.mark.parametrize(
    "rig, output, victim",
    [
        ("char.gltf", "char.gltf", "char.gltf"),
        ("char.gltf", "char.bin", "char.bin"),
        ("char.gltf", "copy.gltf", "char.bin"),  # copy.bin, the .gltf's buffer, is a hard link of char.bin
        ("top.usda", "char.usdc", "char.usdc"),  # the sublayer holding the Skeleton
        ("top.usda", "top.usda", "top.usda"),
    ],
)
def test_force_never_replaces_a_file_of_the_character(characters, track_csv, capsys, command, rig, output, victim):
    os.link(characters / "char.bin", characters / "copy.bin")
    before = {p.name: p.read_bytes() for p in characters.iterdir()}
    args = [*command, "--rig", str(characters / rig), "-o", str(characters / output), "--force"]
    status, _, err = run(capsys, *[a.format(track=track_csv) for a in args])
    assert status == 2 and "an input of this command" in err and victim in err and err.count("\n") == 1
    assert {p.name: p.read_bytes() for p in characters.iterdir()} == before


def test_a_symlink_swapped_in_before_the_rename_is_replaced_not_written_through(tmp_path, monkeypatch):
    import gazeexport.core.atomic as atomic

    fifo, target = tmp_path / "pipe", tmp_path / "out.glb"
    os.mkfifo(fifo)
    replace = os.replace

    def swapped_then_replaced(source, destination):
        Path(destination).symlink_to(fifo)  # after check_writable, before the rename
        replace(source, destination)

    monkeypatch.setattr(atomic.os, "replace", swapped_then_replaced)
    assert atomic.write_files({target: b"data"}) == [target]
    assert not target.is_symlink() and target.read_bytes() == b"data" and stat.S_ISFIFO(fifo.stat().st_mode)


def test_an_interrupted_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    import gazeexport.core.atomic as atomic

    def interrupted(source, destination):
        assert Path(source).parent == Path(destination).parent  # the temporary lies beside its target
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic.write_files({tmp_path / "a.glb": b"a", tmp_path / "b.glb": b"b"})
    assert files_in(tmp_path) == set()


def test_output_names_near_the_limits_are_written_or_refused_in_one_line(tmp_path, track_csv, capsys):
    """A 250-byte USD name is written, for the built-in head and a USD character (OpenUSD's own temporary
    name would not fit: layers and packages are saved under short ones); a path over PATH_MAX is refused in
    one line, exit 2."""
    write_synthetic(tmp_path, "char", formats=("usda",))  # a USD character: its copy is saved the same way
    for extension in ("usda", "usdc", "usdz"):
        for rig in ([], ["--rig", str(tmp_path / "char.usda")]):
            long_name = tmp_path / (("b" if rig else "a") * 250 + f".{extension}")
            assert main(["export", str(track_csv), *rig, "-o", str(long_name)]) == 0
            assert long_name.stat().st_size > 0
    capsys.readouterr()
    deep = tmp_path / ("d/" * 2100) / "x.glb"
    assert main(["export", str(track_csv), "-o", str(deep)]) == 2
    err = capsys.readouterr().err
    assert "is longer than 4095 bytes" in err and err.count("\n") == 1


@pytest.mark.parametrize("name", ["SIGINT", "SIGTERM"])
def test_a_stop_while_the_usd_is_written_leaves_no_temporary_folder(tmp_path, name):
    """Ctrl-C or SIGTERM while ``sample`` writes an hour's .usda through its temporary folder: exit 130 or 143
    with one line, and neither the folder nor an output left (the folder lies in the system's temporary
    directory, here TMPDIR under tmp_path)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    temporary, outputs = tmp_path / "tmp", tmp_path / "out"
    temporary.mkdir()
    outputs.mkdir()
    command = [sys.executable, "-m", "gazeexport", "sample", "--ocean", "HMLHL", "--duration", "1h"]
    command += ["-o", str(outputs / "long.glb"), "--format", "glb,usda"]
    process = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "TMPDIR": str(temporary)},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # Ctrl-C's default, as in a terminal
    )
    deadline = time.monotonic() + 120
    while not any(temporary.glob("gazeexport-usd-*")):  # the .usda is being written
        assert process.poll() is None and time.monotonic() < deadline, "the USD write was never seen"
        time.sleep(0.005)
    number = getattr(signal, name)
    process.send_signal(number)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 128 + number and err.strip() == "gazeexport: stopped"
    assert list(temporary.iterdir()) == [] and list(outputs.iterdir()) == []


def test_ctrl_c_stops_a_long_sample_at_once_and_leaves_nothing(tmp_path):
    """SIGINT while a 2 h directed clip is sampled: exit 130 with one line, within seconds, and no file."""
    import signal
    import subprocess
    import sys
    import time

    targets = tmp_path / "targets.csv"
    targets.write_text("time,x,y\n0,0.5,0.5\n3,0.2,0.4\n")
    command = [sys.executable, "-m", "gazeexport", "sample", "--ocean", "HMLHL", "--duration", "2h"]
    command += ["--look-at", str(targets), "-o", str(tmp_path / "long.glb"), "--format", "glb,usda,csv"]
    process = subprocess.Popen(  # with Ctrl-C's default action, as in a terminal: a shell script's background
        command,  # jobs (how CI may be started) inherit SIGINT ignored, and Python then never raises it
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    assert process.stdout.readline().startswith("sampling 7200 s")  # it is at work
    time.sleep(0.5)
    process.send_signal(signal.SIGINT)
    sent = time.monotonic()
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130 and err.strip() == "gazeexport: stopped"
    assert time.monotonic() - sent < 5
    assert sorted(p.name for p in tmp_path.iterdir()) == ["targets.csv"]  # no output, no temporary file
