"""Validate exported files: the format's reference validator plus our own checks, by extension.

A file made for a user's character (``--rig``) carries the character's own data: its meshes,
compression, skins and animations. Given that character's file, ``validate_file`` reports each error
or warning that the character's own report also has (the same checker, the same words) as a warning
inherited from it, so the verdict is about what the export wrote.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from gazeexport.core.errors import InputError
from gazeexport.core.files import check_regular, shown
from gazeexport.core.limits import MAX_ASSET_FILE_BYTES
from gazeexport.formats.suffixes import USD, VALIDATED, suffix

from .report import FileReport


def validate_files(paths: list[Path], character: Path | None = None) -> list[FileReport]:
    """A report per file; ``character``: the file they were made for (checked once), whose own findings
    count as inherited (module docstring). InputError as validate_file's."""
    its_own = validate_file(character) if character is not None else None
    reports = [validate_file(path, character) for path in paths]
    for report in reports if its_own is not None else ():
        report.inherit(its_own)
    return reports


def validate_file(path: Path, character: Path | None = None) -> FileReport:
    """A report for one file; InputError if it is missing or of a format we cannot check, or a USD
    file reaches a file outside its folder (or ``character``'s, the file it was made for)."""
    path = Path(path)
    check_regular(path, "file", MAX_ASSET_FILE_BYTES)
    if suffix(path) not in VALIDATED:
        raise InputError(f"cannot validate {shown(path)}: known extensions are {', '.join(sorted(VALIDATED))}")
    if suffix(path) in USD:
        from . import usd_checks  # OpenUSD only for USD files

        checks = (partial(usd_checks.check, character=character),)
    else:
        from . import gltf_checks, khronos, vrm_checks

        checks = (khronos.check, gltf_checks.check, vrm_checks.check)
    report = FileReport(shown(path))
    for check in checks:
        check(path, report)
    return report
