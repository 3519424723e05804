"""Reading a numeric CSV table a user passes in: a header naming the columns, then rows of numbers.

Columns may come in any order and extra columns are ignored; a UTF-8 byte-order mark and blank lines
are accepted. The file is read whole, bounded by its byte limit, and its rows by a row limit, before
any parsing. Every error is an InputError of one line that names the file and, for a bad row, its line.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from .errors import InputError
from .files import read_regular, shown


def read_table(
    path: Path,
    what: str,
    columns: tuple[str, ...],
    max_bytes: int,
    max_rows: int,
    rows_note: str,
    optional: tuple[tuple[str, ...], ...] = (),
) -> tuple[np.ndarray, tuple[tuple[str, ...], ...]]:
    """(values, groups): (rows, n) floats of the named ``columns`` of the CSV at ``path``, then of each group
    of ``optional`` columns the header has all of, in that order, and those groups; ``what`` names the file in
    errors ("track file"), ``rows_note`` explains the row limit, e.g. "(2 h at 240 Hz)"."""
    data = read_regular(path, what, max_bytes)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise InputError(f"cannot read {what} {shown(path)}: not UTF-8 text ({error.reason})") from None
    lines = text.splitlines()
    first = next((number for number, line in enumerate(lines) if line.strip()), None)
    if first is None:
        raise InputError(f"{what} {shown(path)} is empty")
    header = [name.strip().strip('"') for name in lines[first].split(",")]
    missing = [name for name in columns if name not in header]
    if missing:
        raise InputError(f"{what} {shown(path)} lacks column(s) {', '.join(missing)}; expected {','.join(columns)}")
    body = [(number, line) for number, line in enumerate(lines[first + 1 :], start=first + 2) if line.strip()]
    if len(body) > max_rows:
        raise InputError(f"{what} {shown(path)} has {len(body)} rows; at most {max_rows} {rows_note}")
    present = tuple(group for group in optional if all(name in header for name in group))
    wanted = (*columns, *(name for group in present for name in group))
    return _parse_rows(path, what, body, len(header), [header.index(name) for name in wanted]), present


def _parse_rows(path: Path, what: str, body: list[tuple[int, str]], width: int, columns: list[int]) -> np.ndarray:
    """(rows, len(columns)) floats of the CSV's data lines, numpy's C parser first; the first bad line is named."""
    if not body:
        return np.empty((0, len(columns)))
    text = io.StringIO("\n".join(line for _, line in body))
    try:
        table = np.loadtxt(text, delimiter=",", ndmin=2, quotechar='"', usecols=columns)
    except ValueError:
        table = None
    if table is not None and len(table) == len(body):
        return table
    for number, line in body:  # slow path: say which line is wrong
        fields = line.split(",")
        try:
            if len(fields) < width:
                raise ValueError
            [float(fields[column].strip().strip('"')) for column in columns]
        except ValueError:
            shown_line = line if len(line) <= 80 else line[:77] + "..."
            raise InputError(f"{what} {shown(path)} line {number} is not {width} numbers: {shown_line!r}") from None
    raise InputError(f"{what} {shown(path)} is not {width} numbers per line")
