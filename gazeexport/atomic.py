"""Write a set of output files all-or-nothing: temporary names first, then renames.

A failure while writing leaves no partial file behind, and an existing file is only
replaced when the caller allows it (the CLI's ``--force``).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import InputError


def check_writable(paths: list[Path], force: bool) -> None:
    """Raise InputError if any output exists (without ``force``) or its folder is unusable."""
    for path in paths:
        if path.exists() and not force:
            raise InputError(f"{path} exists; pass --force to replace it")
        if path.is_dir():
            raise InputError(f"{path} is a folder, not a file")
        folder = path.parent
        if not folder.is_dir():
            raise InputError(f"cannot write {path}: folder {folder} does not exist")
        if not os.access(folder, os.W_OK):
            raise InputError(f"cannot write {path}: folder {folder} is not writable")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_files(contents: dict[Path, bytes], force: bool = False) -> list[Path]:
    """Write every ``path -> bytes`` pair, or none of them; returns the paths written."""
    paths = list(contents)
    mode = 0o666 & ~_umask()
    check_writable(paths, force)
    temporaries: list[tuple[Path, Path]] = []
    path = paths[0]
    try:
        for path, data in contents.items():
            handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
            temporaries.append((Path(name), path))
            with os.fdopen(handle, "wb") as stream:
                stream.write(data)
            os.chmod(name, mode)
        for temporary, path in temporaries:
            os.replace(temporary, path)
    except OSError as error:
        for temporary, _ in temporaries:
            temporary.unlink(missing_ok=True)
        raise InputError(f"cannot write {path}: {error.strerror}") from error
    return paths
