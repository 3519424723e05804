"""`-o` onto what it must not replace: for generated combinations of command (export, sample, sample --plot; a
built-in rig or a .gltf character), formats, which output lands on the hostile path, what is there and --force, the
command exits with status 2 and one line of error, and the folder is left exactly as it was: no file
replaced (same inode), modified or added, no temporary file, the special file still what it was.

What may be at an output's path: a folder, a FIFO, a socket, a character device (a /dev/null made with
mknod, where the tests may), a symlink to /dev/null, to a FIFO, to a folder or to an input, a hard link
to an input, the input itself (the track, or the character's buffer named like the output), a path whose
parent is a file, and, without --force, a regular file or a dangling symlink.
"""

from __future__ import annotations

import os
import shutil
import socket
import stat
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import assume, event, given
from hypothesis import strategies as st

from gazeexport.cli import main
from helpers.tracks import write_synthetic, write_track_csv

KINDS = (
    "folder",
    "fifo",
    "socket",
    "character device",
    "symlink to /dev/null",
    "symlink to a fifo",
    "symlink to a folder",
    "symlink to an input",
    "hard link to an input",
    "the input itself",
    "parent is a file",
    "regular file without --force",
    "dangling symlink without --force",
)
NEEDS_AN_INPUT = {"symlink to an input", "hard link to an input", "the input itself"}
BUILT_IN_FORMATS = ("glb", "gltf", "usda", "usdc", "usdz", "vrma", "csv")


@dataclass(frozen=True)
class Case:
    """One generated case: the command, its rig, its formats, where the hostile thing goes and what it is."""

    command: str  # export | sample
    character: bool  # --rig char.gltf, or the built-in reference head
    formats: tuple[str, ...]  # --format (empty: the format is -o's extension)
    extension: str  # -o's, when no --format is given
    slot: int  # which output (modulo their count) the hostile thing is at
    kind: str
    force: bool
    plot: bool  # sample --plot: the trace plot beside the outputs too


CASES = st.builds(
    Case,
    command=st.sampled_from(["export", "sample"]),
    character=st.booleans(),
    formats=st.lists(st.sampled_from(BUILT_IN_FORMATS), max_size=3, unique=True).map(tuple),
    extension=st.sampled_from(BUILT_IN_FORMATS),
    slot=st.integers(0, 7),
    kind=st.sampled_from(KINDS),
    force=st.booleans(),
    plot=st.booleans(),
)


@pytest.fixture(scope="module")
def template(tmp_path_factory) -> Path:
    """A folder holding track.csv and the reference head as char.gltf with char.bin, copied into each case."""
    folder = tmp_path_factory.mktemp("template")
    write_track_csv(folder)
    write_synthetic(folder, "char", formats=("gltf",))
    return folder


def outputs_of(case: Case, folder: Path) -> list[Path]:
    """Every file the case's command would write for -o folder/out.EXT (a .gltf's .bin included)."""
    if case.character:
        suffixes = ["gltf", "bin", *character_formats(case)]
    else:
        suffixes = list(case.formats or (case.extension,))
        suffixes += ["bin"] if "gltf" in suffixes else []
    suffixes += ["png"] if case.plot and case.command == "sample" else []
    return [folder / f"out.{fmt}" for fmt in suffixes]


def character_formats(case: Case) -> list[str]:
    """What --format may add beside a character's copy: the track CSV and a VRM Animation."""
    return sorted(fmt for fmt in case.formats if fmt in ("csv", "vrma"))


def command_line(case: Case, output: Path, track: Path, character: Path) -> list[str]:
    source = [str(track)] if case.command == "export" else ["--ocean", "HMLHL", "--duration", "1s"]
    formats = character_formats(case) if case.character else list(case.formats)
    return [
        case.command,
        *source,
        *(["--rig", str(character)] if case.character else []),
        "-o",
        str(output),
        *(["--format", ",".join(formats)] if formats else []),
        *(["--force"] if case.force else []),
        *(["--plot"] if case.plot and case.command == "sample" else []),
    ]


def plant(case: Case, folder: Path, target: Path) -> tuple[Path, Path]:
    """Put the case's hostile thing at ``target``; (the -o path, the track CSV path) to run with."""
    track = folder / "track.csv"
    victim = folder / "char.bin" if case.character else track  # the input a link or rename aims at
    output = folder / f"out.{'gltf' if case.character else case.extension}"
    kind = case.kind
    if kind == "folder":
        target.mkdir()
    elif kind == "fifo":
        os.mkfifo(target)
    elif kind == "socket":
        with socket.socket(socket.AF_UNIX) as server:
            server.bind(str(target))  # the socket file stays when it is closed
    elif kind == "character device":
        try:
            os.mknod(target, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # /dev/null's numbers
        except PermissionError:
            assume(False)  # not root here: the symlink to /dev/null stands for it
    elif kind in ("symlink to /dev/null", "symlink to a fifo", "symlink to a folder"):
        aimed = {"symlink to /dev/null": Path("/dev/null"), "symlink to a fifo": folder / "pipe"}
        if kind == "symlink to a fifo":
            os.mkfifo(folder / "pipe")
        elif kind == "symlink to a folder":
            (folder / "sub").mkdir()
        target.symlink_to(aimed.get(kind, folder / "sub"))
    elif kind == "symlink to an input":
        target.symlink_to(victim)
    elif kind == "hard link to an input":
        os.link(victim, target)
    elif kind == "the input itself":
        victim.rename(target)
        if case.character:
            gltf = folder / "char.gltf"
            gltf.write_text(gltf.read_text().replace('"char.bin"', f'"{target.name}"'))
        else:
            track = target
    elif kind == "parent is a file":
        output = victim / output.name
    elif kind == "regular file without --force":
        target.write_bytes(b"keep me")
    elif kind == "dangling symlink without --force":
        target.symlink_to(folder / "nothing here")
    return output, track


def snapshot(folder: Path) -> dict[str, tuple]:
    """Every entry under ``folder`` (not following links): its type, inode, and bytes or link target."""
    seen = {}
    for root, folders, files in os.walk(folder):
        for name in folders + files:
            path = Path(root) / name
            info = os.lstat(path)
            kind = stat.S_IFMT(info.st_mode)
            content = path.read_bytes() if stat.S_ISREG(info.st_mode) else None
            link = os.readlink(path) if stat.S_ISLNK(info.st_mode) else None
            seen[str(path.relative_to(folder))] = (kind, info.st_ino, content, link)
    return seen


@given(case=CASES)
def test_o_onto_an_input_or_a_special_file_is_refused_in_one_line_and_changes_nothing(
    template, tmp_path_factory, capsys, case
):
    assume(case.character or case.command == "export" or case.kind not in NEEDS_AN_INPUT)  # sample reads no file
    if case.kind.endswith("without --force"):
        case = Case(**{**case.__dict__, "force": False})
    folder = tmp_path_factory.mktemp("case")
    for name in ("track.csv", "char.gltf", "char.bin"):
        shutil.copy(template / name, folder / name)
    outputs = outputs_of(case, folder)
    output, track = plant(case, folder, outputs[case.slot % len(outputs)])
    event(case.kind)  # counted by --hypothesis-show-statistics
    before = snapshot(folder)
    status = main(command_line(case, output, track, folder / "char.gltf"))
    err = capsys.readouterr().err
    assert status == 2, (case, err)
    assert err.count("\n") == 1 and err.startswith("gazeexport: error: "), err
    assert snapshot(folder) == before, case
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
