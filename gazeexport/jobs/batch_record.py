"""The record of a ``gazeexport batch``, OUTDIR/batch.jsonl: one JSON object a line, a line appended as each row ends.

A line records one row, as a JSON object with the keys

- ``row``: the row's name; ``line N`` for manifest line N, which could not run;
- ``line``: the row's line in the manifest;
- ``arguments``: what the row asks for (``batch.Row.arguments``); absent for a line that could not run;
- ``outputs``: each file written, by its path relative to OUTDIR: ``sha256`` (hex digest of its bytes),
  ``size`` (bytes) and ``mtime_ns`` (modification time, integer nanoseconds since the Unix epoch, as
  ``os.stat`` gives it);
- ``seconds``: wall-clock time making the row (s);
- ``worker_peak_rss_mib``: the peak resident memory of the row's worker so far (MiB);
- ``error``: why the row failed, instead of outputs, seconds and worker_peak_rss_mib.

A later line for a row supersedes an earlier one. A line is written in one write and flushed to the
disk (fsync) as its row ends, so however a batch ends (Ctrl-C, SIGTERM, kill -9, a power cut) every row
recorded before stays recorded. A run first writes the record afresh, all or nothing (``RecordFile``):
the lines it carries forward (the manifest's rows still done, with their files' current size and
mtime_ns, and the manifest's bad lines); then it appends. The file so holds about one line per manifest
row, and a line cut short by an earlier run is never appended to.

Reading (``previous``): the last line, when it has no newline and does not parse, is a write cut short:
it is ignored and its row made again. Any other line that is not a JSON object with a ``row`` string is
an InputError naming the file and the line. A record over MAX_BATCH_RECORD_BYTES is refused. Only the
manifest's rows are kept, so memory grows with the manifest, not with the record.

The record's single-object form, OUTDIR/batch.json (one JSON object of the rows by name, each file's
SHA-256 hex string as its value, no size or mtime_ns: every file is read to be checked), is read when
there is no batch.jsonl; the run's new batch.jsonl carries its rows that are still done, and batch.json
is then removed.

A recorded row is still done (``still_done``) when its arguments are the row's and every file recorded
is a regular file with the recorded size and mtime_ns (not read: the quick check of ``make`` and
``rsync``, so an edit that keeps both is not seen), or, where either differs, whose bytes have the
recorded SHA-256 (read again; the row's next line records the new size and mtime_ns).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import stat
from collections.abc import Callable
from pathlib import Path

from gazeexport.core.atomic import write_files
from gazeexport.core.errors import InputError
from gazeexport.core.files import check_regular, read_regular, shown
from gazeexport.core.json_text import parse_json
from gazeexport.core.limits import MAX_BATCH_RECORD_BYTES

RECORD = "batch.jsonl"
LEGACY = "batch.json"
_REMOVE_LINE = "remove that line (its row is made again)"


def file_entry(path: Path) -> dict:
    """``{"sha256", "size", "mtime_ns"}`` of the file at ``path``, its stat and bytes from one open handle."""
    with open(path, "rb") as handle:
        info = os.fstat(handle.fileno())
        digest = hashlib.file_digest(handle, "sha256").hexdigest()
    return {"sha256": digest, "size": info.st_size, "mtime_ns": info.st_mtime_ns}


def previous(outdir: Path, names: set[str], log: Callable[[str], None]) -> dict[str, dict]:
    """The last record of each row named in ``names``, by name (without its ``row`` key): from
    OUTDIR/batch.jsonl, else from the single-object OUTDIR/batch.json, else none."""
    path = outdir / RECORD
    if os.path.lexists(path):
        return _read_lines(path, names, log)
    if os.path.lexists(outdir / LEGACY):
        return _read_legacy(outdir / LEGACY, names, log)
    return {}


def _read_lines(path: Path, names: set[str], log: Callable[[str], None]) -> dict[str, dict]:
    check_regular(path, "batch record", MAX_BATCH_RECORD_BYTES)
    records, left, number = {}, MAX_BATCH_RECORD_BYTES, 0
    try:
        with open(path, "rb") as handle:
            while line := handle.readline(left + 1):
                number, left = number + 1, left - len(line)
                if left < 0:  # it grew while we read it
                    raise InputError(
                        f"batch record {shown(path)} has more than {MAX_BATCH_RECORD_BYTES} bytes; at most "
                        f"{MAX_BATCH_RECORD_BYTES} are read (split the batch across output folders)"
                    )
                if not line.strip():
                    continue
                where = f"batch record {shown(path)} line {number}"
                try:
                    value = parse_json(line, where)
                except InputError as error:
                    if not line.endswith(b"\n"):  # only the last line can lack one: a write cut short
                        log(f"{where} was cut short (an interrupted write); its row is made again")
                        break
                    raise InputError(f"{error}; {_REMOVE_LINE}") from None
                if not isinstance(value, dict) or not isinstance(value.get("row"), str):
                    raise InputError(f"{where} is not a row's record (a JSON object with a 'row' name); {_REMOVE_LINE}")
                if value["row"] in names:
                    records[value["row"]] = {key: item for key, item in value.items() if key != "row"}
    except OSError as error:
        raise InputError(f"cannot read batch record {shown(path)}: {error.strerror}") from None
    return records


def _read_legacy(path: Path, names: set[str], log: Callable[[str], None]) -> dict[str, dict]:
    """The single-object batch.json; an unusable one is ignored (logged; every row is made again)."""
    try:
        value = parse_json(read_regular(path, "batch record", MAX_BATCH_RECORD_BYTES), f"batch record {shown(path)}")
    except InputError as error:
        log(f"{error}; its rows are made again")
        return {}
    if not isinstance(value, dict):
        log(f"batch record {shown(path)} is not a JSON object; its rows are made again")
        return {}
    records = {}
    for name, record in value.items():
        if name not in names or not isinstance(record, dict):
            continue
        if isinstance(record.get("outputs"), dict):  # a file's SHA-256 alone: still_done reads it again
            outputs = record["outputs"].items()
            record = {**record, "outputs": {file: {"sha256": d} if isinstance(d, str) else d for file, d in outputs}}
        records[name] = record
    return records


def still_done(record: dict | None, arguments: dict, outdir: Path) -> dict | None:
    """``record`` with each file's current size and mtime_ns when it is a record of a row with
    ``arguments`` whose files are all there, unchanged (see the module's text); None when the row is to be made."""
    if not isinstance(record, dict) or record.get("arguments") != arguments:
        return None
    if not isinstance(record.get("outputs"), dict):
        return None
    outputs = {}
    for name, entry in record["outputs"].items():
        if not isinstance(entry, dict) or not isinstance(entry.get("sha256"), str):
            return None
        try:
            info = os.stat(outdir / name)
        except (OSError, ValueError):  # ValueError: a NUL byte in a hand-edited name
            return None
        if not stat.S_ISREG(info.st_mode):
            return None
        if info.st_size == entry.get("size") and info.st_mtime_ns == entry.get("mtime_ns"):
            outputs[name] = entry
            continue
        try:
            current = file_entry(outdir / name)
        except OSError:
            return None
        if current["sha256"] != entry["sha256"]:
            return None
        outputs[name] = current
    return {**record, "outputs": outputs}


def _line(row: str, record: dict) -> bytes:
    return (json.dumps({"row": row, **record}, allow_nan=False) + "\n").encode()


class RecordFile:
    """OUTDIR/batch.jsonl for one run: written afresh with the ``carried`` records (row -> record, in
    their order), then ``append`` adds one line per row. Use as a context manager (closes the file)."""

    def __init__(self, outdir: Path, carried: dict[str, dict]):
        self.path = outdir / RECORD
        replaces_legacy = not os.path.lexists(self.path)  # then batch.json, if any, is what previous() read
        write_files({self.path: b"".join(_line(row, record) for row, record in carried.items())}, True, durable=True)
        if replaces_legacy:
            with contextlib.suppress(OSError):  # left there, it is not read again: batch.jsonl now exists
                (outdir / LEGACY).unlink(missing_ok=True)
        try:
            self.handle = open(self.path, "ab", buffering=0)  # noqa: SIM115 (closed by __exit__)
        except OSError as error:
            raise InputError(f"cannot write {shown(self.path)}: {error.strerror}") from None

    def append(self, row: str, record: dict) -> None:
        """Add ``record`` as row ``row``'s line, on the disk when this returns; InputError when it cannot be written."""
        data = memoryview(_line(row, record))
        try:
            while data:
                data = data[self.handle.write(data) :]
            os.fsync(self.handle.fileno())
        except OSError as error:
            raise InputError(f"cannot write {shown(self.path)}: {error.strerror}") from error

    def __enter__(self) -> RecordFile:
        return self

    def __exit__(self, *exception) -> None:
        self.handle.close()
