"""Write a set of output files (or one output folder) all-or-nothing: temporary names first, then renames.

A failure while writing leaves no partial file behind, and an existing file is only
replaced when the caller allows it (the CLI's ``--force``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from .errors import InputError
from .files import shown
from .limits import MAX_NAME_BYTES


def check_writable(paths: list[Path], force: bool, base: Path | None = None) -> None:
    """Raise InputError if any output exists (without ``force``; a dangling symlink exists too), its
    name is too long, or its folder is unusable.

    With ``base``, outputs may sit in folders below it that do not exist yet (write_files makes them).
    """
    for path in paths:
        _check_name(path)
        if os.path.lexists(path) and not force:
            raise InputError(f"{shown(path)} exists; pass --force to replace it")
        if path.is_dir():
            raise InputError(f"{shown(path)} is a folder, not a file")
        if base is not None and not path.parent.exists() and path.parent.resolve().is_relative_to(Path(base).resolve()):
            _check_parent(Path(base) / path.name)
        else:
            _check_parent(path)


def check_folder_writable(path: Path, force: bool) -> None:
    """Raise InputError if output folder ``path`` exists (without ``force``), is a file, or its parent is unusable."""
    _check_name(path)
    if os.path.lexists(path) and not force:
        raise InputError(f"{shown(path)} exists; pass --force to replace it")
    if os.path.lexists(path) and not path.is_dir():
        raise InputError(f"{shown(path)} is a file, not a folder")
    _check_parent(path)


def _check_name(path: Path) -> None:
    if len(os.fsencode(path.name)) > MAX_NAME_BYTES:
        raise InputError(f"output name {shown(path.name[:40])}... is longer than {MAX_NAME_BYTES} bytes")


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
    contents: dict[Path, bytes], force: bool = False, base: Path | None = None, durable: bool = False
) -> list[Path]:
    """Write every ``path -> bytes`` pair, or none of them; returns the paths written.

    ``base``: missing folders below it are made (a .gltf copy's ``textures/`` folder).
    ``durable``: each file's bytes reach the disk (fsync) before it is renamed into place, and each
    folder's new names after, so a power cut leaves the old file or the new one, never an empty one.
    """
    paths = list(contents)
    mode = 0o666 & ~_umask()
    check_writable(paths, force, base)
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
    except OSError as error:
        for temporary, _ in temporaries:
            temporary.unlink(missing_ok=True)
        raise InputError(f"cannot write {shown(path)}: {error.strerror}") from error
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


def write_folder(path: Path, contents: dict[str, bytes], force: bool = False) -> list[Path]:
    """Create folder ``path`` with the ``file name -> bytes`` files, or leave everything as it was.

    The folder is filled under a temporary name beside it and renamed into place; with
    ``force`` an existing folder is replaced (moved aside, then removed). Returns the files.
    """
    path = Path(path)
    check_folder_writable(path, force)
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
