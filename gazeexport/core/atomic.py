"""Write a set of output files (or one output folder) all-or-nothing: temporary names first, then renames.

A failure while writing leaves no partial file behind. An existing file is only replaced when
the caller allows it (the CLI's ``--force``), and never when it is one of the command's inputs,
a folder, or a special file (FIFO, device, socket; or a symlink to one).
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from pathlib import Path

from .errors import InputError
from .files import shown
from .limits import MAX_NAME_BYTES, MAX_PATH_BYTES

_SPECIAL = {
    stat.S_IFIFO: "a FIFO",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


def check_writable(paths: list[Path], force: bool, base: Path | None = None, inputs: tuple[Path, ...] = ()) -> None:
    """Raise InputError unless every output in ``paths`` may be written.

    Refused, with or without ``force``: an output that is one of ``inputs`` (the files the command
    reads), compared by real path and by device and inode, so a symlink or hard link to an input
    counts; an existing folder; a special file (FIFO, device, socket) or a symlink to one; a name
    too long; a folder that is missing or not writable. Refused without ``force``: any other
    existing output, a dangling symlink too. ``force`` replaces a regular file, or a symlink
    itself (the rename replaces the link and never writes through it).

    With ``base``, outputs may sit in folders below it that do not exist yet (write_files makes them).
    """
    read = _identities(inputs)
    for path in paths:
        _check_name(path)
        _check_existing(path, force, read)
        if base is not None and not path.parent.exists() and path.parent.resolve().is_relative_to(Path(base).resolve()):
            _check_parent(Path(base) / path.name)
        else:
            _check_parent(path)


def check_output_name(output: Path) -> None:
    """InputError when the -o that --format's outputs are named after is an existing special file (a device, FIFO
    or socket, or a symlink to one): they would be new files beside it (``-o /dev/null --format glb``:
    /dev/null.glb)."""
    try:
        info = os.stat(output)
    except (OSError, ValueError):
        return
    if not (stat.S_ISREG(info.st_mode) or stat.S_ISDIR(info.st_mode)):
        kind = _SPECIAL.get(stat.S_IFMT(info.st_mode), "not a regular file")
        raise InputError(f"-o {shown(output)} is {kind}; -o takes a file name (with --format, the outputs' stem)")


def _identities(files: tuple[Path, ...]) -> dict[str | tuple[int, int], Path]:
    """Each file by its real path and, when it exists, by its (st_dev, st_ino); the first name given for each."""
    known: dict[str | tuple[int, int], Path] = {}
    for file in files:
        known.setdefault(os.path.realpath(file), file)
        try:
            info = os.stat(file)
        except OSError:
            continue
        known.setdefault((info.st_dev, info.st_ino), file)
    return known


def _check_existing(path: Path, force: bool, inputs: dict[str | tuple[int, int], Path]) -> None:
    """Raise InputError if what is at ``path`` now may not be replaced (check_writable's rules)."""
    try:
        link = os.lstat(path)
    except OSError:
        return  # nothing there (or an unusable folder, which _check_parent reports)
    try:
        info = os.stat(path)
    except OSError:
        info = None  # a dangling symlink or a loop of them: only the link would be replaced
    source = inputs.get(os.path.realpath(path))
    if source is None and info is not None:
        source = inputs.get((info.st_dev, info.st_ino))
    if source is not None:
        what = "is" if str(source) == str(path) else f"is the same file as {shown(source)},"
        raise InputError(
            f"{shown(path)} {what} an input of this command; choose another output (--force never replaces an input)"
        )
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise InputError(f"{shown(path)} is a folder, not a file")
    if info is not None and not stat.S_ISREG(info.st_mode):
        kind = _SPECIAL.get(stat.S_IFMT(info.st_mode), "not a regular file")
        if stat.S_ISLNK(link.st_mode):
            kind = f"a symlink to {shown(os.path.realpath(path))}, {kind}"
        raise InputError(f"{shown(path)} is {kind}; an output replaces only regular files, even with --force")
    if not force:
        raise InputError(f"{shown(path)} exists; pass --force to replace it")


def check_folder_writable(path: Path, force: bool, inputs: tuple[Path, ...] = ()) -> None:
    """Raise InputError if output folder ``path`` exists (without ``force``), is a file, is or holds one of
    ``inputs`` (by real path: replacing the folder would take the input with it), or its parent is unusable."""
    _check_name(path)
    folder = Path(os.path.realpath(path))
    held = [file for file in inputs if os.path.lexists(path) and Path(os.path.realpath(file)).is_relative_to(folder)]
    if held:
        raise InputError(
            f"{shown(path)} holds {shown(held[0])}, an input of this command; choose another output folder (--force "
            "never replaces an input)"
        )
    if os.path.lexists(path) and not force:
        raise InputError(f"{shown(path)} exists; pass --force to replace it")
    if os.path.lexists(path) and not path.is_dir():
        raise InputError(f"{shown(path)} is a file, not a folder")
    _check_parent(path)


def _check_name(path: Path) -> None:
    if len(os.fsencode(path.name)) > MAX_NAME_BYTES:
        raise InputError(f"output name {shown(path.name[:40])}... is longer than {MAX_NAME_BYTES} bytes")
    if len(os.fsencode(os.path.abspath(path))) > MAX_PATH_BYTES:
        raise InputError(f"output path {shown(str(path)[:40])}... is longer than {MAX_PATH_BYTES} bytes")


def _check_parent(path: Path) -> None:
    folder = path.parent
    if not folder.is_dir():
        raise InputError(f"cannot write {shown(path)}: folder {shown(folder)} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"cannot write {shown(path)}: folder {shown(folder)} is not writable")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files(
    contents: dict[Path, bytes],
    force: bool = False,
    base: Path | None = None,
    inputs: tuple[Path, ...] = (),
    durable: bool = False,
) -> list[Path]:
    """Write every ``path -> bytes`` pair, or none of them; returns the paths written.

    check_writable(paths, force, base, inputs) first. Each file is written to a temporary
    ``.NAME.*.part`` in its own folder, then renamed over its name: a symlink there (one swapped
    in after the check included) is replaced itself, its target never written. Any failure or
    interruption before the renames removes the temporaries; an OSError becomes an InputError.
    ``base``: missing folders below it are made (a .gltf copy's ``textures/`` folder).
    ``durable``: each file's bytes reach the disk (fsync) before it is renamed into place, and each
    folder's new names after, so a power cut leaves the old file or the new one, never an empty one.
    """
    paths = list(contents)
    mode = 0o666 & ~_umask()
    check_writable(paths, force, base, inputs)
    temporaries: list[tuple[Path, Path]] = []
    path = paths[0]
    try:
        for path, data in contents.items():
            path.parent.mkdir(parents=True, exist_ok=True)
            handle, name = tempfile.mkstemp(prefix=f".{path.name[:64]}.", suffix=".part", dir=path.parent)
            temporaries.append((Path(name), path))
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
                if durable:
                    stream.flush()
                    os.fsync(stream.fileno())
            os.chmod(name, mode)
        for temporary, path in temporaries:
            os.replace(temporary, path)
        if durable:
            for folder in {path.parent for path in paths}:
                fsync_folder(folder)
    except BaseException as error:
        for temporary, _ in temporaries:
            temporary.unlink(missing_ok=True)
        if isinstance(error, OSError):
            raise InputError(f"cannot write {shown(path)}: {error.strerror}") from error
        raise
    return paths


def fsync_folder(folder: Path) -> None:
    """Flush ``folder``'s entries (a file created or renamed in it) to the disk; a no-op where folders cannot
    be opened (Windows)."""
    try:
        handle = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return
    try:
        os.fsync(handle)
    except OSError:  # some file systems refuse fsync on a folder; the file's own fsync has been done
        pass
    finally:
        os.close(handle)


def write_folder(
    path: Path, contents: dict[str, bytes], force: bool = False, inputs: tuple[Path, ...] = ()
) -> list[Path]:
    """Create folder ``path`` with the ``file name -> bytes`` files, or leave everything as it was.

    check_folder_writable(path, force, inputs) first. The folder is filled under a temporary name
    beside it and renamed into place; with ``force`` an existing folder is replaced (moved aside,
    then removed). Returns the files.
    """
    path = Path(path)
    check_folder_writable(path, force, inputs)
    staging = Path(tempfile.mkdtemp(prefix=f".{path.name[:64]}.", suffix=".part", dir=path.parent))
    old = None
    try:
        for name, data in contents.items():
            (staging / name).write_bytes(data)
        os.chmod(staging, 0o777 & ~_umask())
        if path.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{path.name[:64]}.", suffix=".old", dir=path.parent))
            os.replace(path, old / path.name)
        os.replace(staging, path)
    except OSError as error:
        if old is not None and (old / path.name).exists() and not path.exists():
            os.replace(old / path.name, path)
        shutil.rmtree(staging, ignore_errors=True)
        raise InputError(f"cannot write {shown(path)}: {error.strerror}") from error
    finally:
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    return [path / name for name in contents]
