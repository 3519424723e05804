"""``gazeexport batch``: many clips from a manifest, on every local core or on a Dask cluster.

Manifest: a CSV with a header; one row per clip. Columns (only ``name`` and ``ocean`` required):

| column | meaning | default |
| --- | --- | --- |
| name | the outputs' file stem in OUTDIR (letters, digits, ``-``, ``_``, ``.``) | |
| ocean | the OCEAN code, as ``sample --ocean`` | |
| duration | as ``sample --duration`` (30s, 2m, 1h, 1m30s) | 30s |
| seed | as ``sample --seed`` | 0 |
| rig | a built-in rig or a character file (relative to the manifest's folder) | reference |
| format | as ``sample --format`` | glb,usda,csv (a character file: its copy) |
| loop | true/false, as ``sample --loop`` | false |
| look_at | a targets CSV (relative to the manifest's folder), as ``sample --look-at`` | none |
| attention | as ``sample --attention`` (with look_at) | 0.75 |
| head | true/false, as ``sample --head`` (with look_at) | false |
| blink_rate | as ``sample --blink-rate`` (12, 12/min, 0.5x) | the personality's |
| gaze_range | as ``sample --gaze-range`` | 1 |
| pupil_offset | millimetres, as ``sample --pupil-offset`` | 0 |

Each row writes what ``gazeexport sample --ocean O --duration D --seed S --rig R --format F
[--loop] [--look-at T ...] -o OUTDIR/NAME`` writes, byte for byte; a row's direction is checked (its targets
read) before anything runs, and a reason names the option as ``sample`` does. A row records its targets
file's SHA-256 with its arguments, so a changed targets file remakes the row on resume; the direction
columns at their defaults are left out of the recorded arguments. A bad row (line number and reason) is skipped
and the others go on; two rows that would write one file are refused before anything runs.
``OUTDIR/batch.jsonl`` records each row (arguments, the files written with their SHA-256, size and
mtime_ns, seconds and its worker's peak memory so far, or the error), one line appended and flushed to
the disk as the row ends (``gazeexport.jobs.batch_record``), so an interrupted batch, however it ended,
resumes with the same command: a row whose record has the same arguments and whose files are all there,
unchanged (the same size and mtime_ns, or else the same SHA-256), is not redone.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import functools
import hashlib
import io
import os
import re
import resource
import signal
import time
from collections.abc import Callable, Iterator
from dataclasses import MISSING, asdict, dataclass
from pathlib import Path

from gazeexport.core.direction import Direction, direction_from
from gazeexport.core.errors import InputError, missing_extra
from gazeexport.core.files import read_regular, shown
from gazeexport.core.limits import MAX_LOOK_AT_FILE_BYTES
from gazeexport.core.parsing import parse_duration, parse_number, parse_seed
from gazeexport.jobs import CharacterChoice, Clip, Motion, Outputs, planned_paths, sample
from gazeexport.jobs.batch_record import LEGACY, RECORD, RecordFile, file_entry, previous, still_done
from gazeexport.jobs.batch_workers import ClusterRun, LocalRun, Stopped, remove_partials, signals

COLUMNS = (
    "name", "ocean", "duration", "seed", "rig", "format", "loop",
    "look_at", "attention", "head", "blink_rate", "gaze_range", "pupil_offset",
)  # fmt: skip
FLAGS = {"true": True, "1": True, "yes": True, "false": False, "0": False, "no": False}
TIMESTAMP_SLACK_S = 2.0  # file systems round modification times (FAT: to 2 s); a file written this run is newer
MAX_MANIFEST_BYTES = 16 * 2**20
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,199}")


@dataclass(frozen=True)
class Row:
    """One clip of the manifest, its values parsed; ``line``: its line in the manifest."""

    line: int
    name: str
    ocean: str
    duration_s: float
    seed: int
    rig: str
    formats: str | None
    loop: bool
    look_at: str | None = None  # an absolute path
    look_at_sha256: str | None = None
    attention: float | None = None
    head: bool = False
    blink_rate: str | None = None
    gaze_range: float = 1.0
    pupil_offset_mm: float = 0.0

    def direction(self) -> Direction:
        """How the row directs its clip (the targets file read now)."""
        look_at = None if self.look_at is None else Path(self.look_at)
        return direction_from(
            look_at, self.attention, self.head, self.blink_rate, self.gaze_range, self.pupil_offset_mm
        )

    def clip(self) -> Clip:
        """What the row samples (the default model)."""
        return Clip(self.ocean, self.duration_s, self.seed, None, self.loop, self.direction())

    def arguments(self) -> dict:
        """What the row asks for, as recorded in batch.jsonl: neither the line nor a direction at its default."""
        return {
            key: value
            for key, value in asdict(self).items()
            if key != "line" and not (key in DIRECTION_DEFAULTS and value == DIRECTION_DEFAULTS[key])
        }


DIRECTION_DEFAULTS = {field.name: field.default for field in dataclasses.fields(Row) if field.default is not MISSING}
"""Row fields that direct the clip (the ones with defaults), at the values that leave it as the model makes it."""


def read_manifest(path: Path) -> tuple[list[Row], dict[int, str]]:
    """The good rows and {line: reason} for the bad ones; InputError if the file itself is unusable."""
    text = read_regular(path, "manifest", MAX_MANIFEST_BYTES).decode("utf-8-sig", errors="replace")
    lines = _records(csv.reader(io.StringIO(text)), path)
    header = [column.strip().lower() for column in next(lines, [])]
    unknown = [column for column in header if column not in COLUMNS]
    if unknown or not {"name", "ocean"} <= set(header):
        raise InputError(
            f"manifest {shown(path)} needs a header with name and ocean (and any of {', '.join(COLUMNS[2:])}); "
            f"{'unknown column ' + repr(unknown[0]) if unknown else 'name or ocean is missing'}"
        )
    rows, bad = [], {}
    for number, fields in enumerate(lines, start=2):
        if not any(field.strip() for field in fields):
            continue
        values = dict(zip(header, (field.strip() for field in fields)))
        try:
            rows.append(_row(number, values, path.parent))
        except InputError as error:
            bad[number] = str(error)
    return rows, bad


def _records(reader, path: Path) -> Iterator[list[str]]:
    """The CSV reader's records; InputError, with the line, where the csv module refuses the text (a field
    over its 128 KiB limit, a NUL byte, a quote left open at the end)."""
    while True:
        try:
            fields = next(reader)
        except StopIteration:
            return
        except csv.Error as error:
            raise InputError(f"manifest {shown(path)} line {reader.line_num}: {error}") from None
        yield fields


def _row(number: int, values: dict[str, str], folder: Path) -> Row:
    from gan.data.labels import parse_code

    name = values.get("name", "")
    if not NAME.fullmatch(name):
        raise InputError(
            f"name {name[:40]!r} must be letters, digits, '-', '_' or '.' (at most 200, not starting with '.')"
        )
    parse_code(values.get("ocean", ""))
    rig = values.get("rig") or "reference"
    if CharacterChoice(rig).is_file:
        rig = str((folder / rig).resolve())
        if not Path(rig).is_file():
            raise InputError(f"rig file {shown(values['rig'])} does not exist")
    duration_s = parse_duration(values.get("duration") or "30s")
    seed = parse_seed(values.get("seed") or "0")
    row = Row(
        number, name, values["ocean"], duration_s, seed, rig, values.get("format") or None, _flag(values, "loop"),
        **_direction_fields(values, folder),
    )  # fmt: skip
    return row  # its direction is checked by plan, as its clip is


def _flag(values: dict[str, str], column: str) -> bool:
    text = (values.get(column) or "false").lower()
    if text not in FLAGS:
        raise InputError(f"{column} {text[:20]!r} must be true or false")
    return FLAGS[text]


def _direction_fields(values: dict[str, str], folder: Path) -> dict:
    """The Row fields of a row's direction columns (DIRECTION_DEFAULTS where empty)."""
    chosen = dict(DIRECTION_DEFAULTS, head=_flag(values, "head"), blink_rate=values.get("blink_rate") or None)
    for column, key in (("attention", "attention"), ("gaze_range", "gaze_range"), ("pupil_offset", "pupil_offset_mm")):
        chosen[key] = parse_number(values.get(column), column, DIRECTION_DEFAULTS[key])
    if values.get("look_at"):
        path = (folder / values["look_at"]).resolve()
        if not path.is_file():
            raise InputError(f"look_at file {shown(values['look_at'])} does not exist")
        data = read_regular(path, "look_at file", MAX_LOOK_AT_FILE_BYTES)  # its limit before it is hashed
        chosen.update(look_at=str(path), look_at_sha256=hashlib.sha256(data).hexdigest())
    return chosen


def plan(rows: list[Row], outdir: Path) -> tuple[list[Row], dict[int, str]]:
    """The rows that can run and {line: reason} for those whose outputs are unknown formats;
    InputError when two rows share a name (batch.jsonl keys rows by name) or would write one file
    (before anything runs)."""
    good, bad, owner, names = [], {}, {}, {}
    for row in rows:
        if row.name in names:
            raise InputError(f"manifest lines {names[row.name]} and {row.line} both name their clip {row.name!r}")
        names[row.name] = row.line
        try:
            paths = planned_paths(row.clip(), CharacterChoice(row.rig), _outputs(row, outdir)).values()
        except InputError as error:
            bad[row.line] = str(error)
            continue
        for path in paths:
            if path in owner:
                raise InputError(f"manifest lines {owner[path]} and {row.line} would both write {shown(path)}")
            owner[path] = row.line
        good.append(row)
    return good, bad


def _outputs(row: Row, outdir: Path) -> Outputs:
    character = CharacterChoice(row.rig)
    if character.is_file:
        copy = ".usda" if Path(row.rig).suffix.lower() in (".usd", ".usdc", ".usdz") else Path(row.rig).suffix.lower()
        return Outputs(outdir / f"{row.name}{copy}", row.formats, force=True)
    return Outputs(outdir / row.name, row.formats or "glb,usda,csv", force=True)


def run_row(row: Row, outdir: str) -> dict:
    """Make one row's clip (in a worker): its record for batch.jsonl."""
    start = time.perf_counter()
    try:
        character, outputs = CharacterChoice(row.rig), _outputs(row, Path(outdir))
        written = sample(row.clip(), character, outputs, Motion(), _quiet)
    except InputError as error:
        return {"line": row.line, "arguments": row.arguments(), "error": str(error)}
    except Exception as error:  # a bug or a broken file's surprise: this row fails, the others go on
        return {"line": row.line, "arguments": row.arguments(), "error": f"{type(error).__name__}: {error}"}
    return {
        "line": row.line,
        "arguments": row.arguments(),
        "outputs": {str(path.resolve().relative_to(Path(outdir).resolve())): file_entry(path) for path in written},
        "seconds": round(time.perf_counter() - start, 3),
        "worker_peak_rss_mib": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),  # Linux: KiB
    }


def _quiet(line: str) -> None:
    """A worker's log: the batch reports rows, not each file."""


def run_batch(
    manifest: Path,
    outdir: Path,
    jobs: int | None,
    cluster: str | None,
    log: Callable[[str], None],
    force: bool = False,
) -> tuple[dict, int]:
    """Run every row not already done; (every row's record, as OUTDIR/batch.jsonl holds it at the end, by
    row; failed rows). InputError, before any row runs, for an unusable manifest or record, or (without
    ``force``) for an OUTDIR that holds files but no batch record."""
    rows, bad = read_manifest(manifest)
    rows, unplanned = plan(rows, outdir)
    bad |= unplanned
    if not force:
        _check_made_by_a_batch(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    recorded = previous(outdir, {row.name for row in rows}, log)
    records = {f"line {line}": {"line": line, "error": reason} for line, reason in sorted(bad.items())}
    for line, reason in bad.items():
        log(f"manifest line {line}: {reason}; skipped")
    todo = []
    for row in rows:
        if carried := still_done(recorded.get(row.name), row.arguments(), outdir):
            records[row.name] = carried
        else:
            todo.append(row)
    del recorded
    log(f"{len(rows)} rows: {len(rows) - len(todo)} already done, {len(todo)} to make, {len(bad)} bad")
    records = dict(sorted(records.items(), key=lambda item: item[1]["line"]))
    with RecordFile(outdir, records) as record_file:
        return _run(todo, records, record_file, outdir, jobs, cluster, log)


def _check_made_by_a_batch(outdir: Path) -> None:
    """InputError when ``outdir`` holds files but no batch record: a folder some batch made always holds its
    record (written before any row runs), so any other non-empty folder is the user's."""
    if not outdir.is_dir() or (outdir / RECORD).exists() or (outdir / LEGACY).exists():
        return
    held = next(iter(sorted(os.listdir(outdir))), None)
    if held is not None:
        raise InputError(
            f"{shown(outdir)} holds files (e.g. {shown(held)}) and no {RECORD}, so no batch made it; pass --force "
            "to write the batch into it anyway (its files of the same names are replaced), or choose another folder"
        )


def _run(
    todo: list[Row],
    records: dict,
    record_file: RecordFile,
    outdir: Path,
    jobs: int | None,
    cluster: str | None,
    log: Callable[[str], None],
) -> tuple[dict, int]:
    """Make the rows ``todo``, appending each one's record to ``record_file`` (and ``records``) as it ends."""
    started = time.time() - TIMESTAMP_SLACK_S
    make = functools.partial(run_row, outdir=str(outdir.resolve()))  # a cluster's workers have their own cwd
    run = ClusterRun(todo, make, _connect(cluster)) if cluster else LocalRun(todo, make, _workers(jobs, todo))

    def record(row: Row, result: dict) -> None:
        records[row.name] = result  # before the line: a stop in between keeps the files, and resume redoes the row
        if "error" in result:
            log(f"manifest line {row.line} ({row.name}): {result['error']}")
        record_file.append(row.name, result)

    try:
        with signals():
            for row, result in _progress(run.finished(), len(todo)):
                record(row, result)
    except Stopped as stopped:
        # from here on the process is ending: the clean-up, the record's close and the exit run to their end,
        # however often Ctrl-C is pressed (restoring the old handlers let a second press kill it mid-way)
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, signal.SIG_IGN)
        for row, result in run.stop():
            record(row, result)
        remove_partials(outdir)
        remove_unrecorded(todo, records, outdir, started)
        made = sum(row.name in records and "outputs" in records[row.name] for row in todo)
        raise BatchStopped(stopped.status, made, len(todo) - made) from None
    except BaseException:  # anything else that ends the batch ends its workers too
        run.stop()
        raise
    failed = sum("error" in record for record in records.values())
    return records, failed


def remove_unrecorded(rows: list[Row], records: dict, outdir: Path, since: float) -> None:
    """Remove the files that ``rows`` without a record of outputs wrote since ``since`` (a time.time()):
    a worker ended by a stop after its files were in place but before its record arrived. Such a row is
    made again on resume; older files (a user's, a previous run's) are left alone."""
    for row in rows:
        if "outputs" in records.get(row.name, {}):
            continue
        for path in planned_paths(row.clip(), CharacterChoice(row.rig), _outputs(row, outdir)).values():
            with contextlib.suppress(OSError):
                if path.is_file() and path.stat().st_mtime >= since:
                    path.unlink()


class BatchStopped(Exception):
    """A batch stopped by Ctrl-C or SIGTERM after recording every finished row: ``status`` (130 or 143), rows
    ``made`` this run and rows ``left`` (not started, or cut short and to be made again on resume). SIGINT and
    SIGTERM stay ignored once it is raised: the process is to exit with ``status``."""

    def __init__(self, status: int, made: int, left: int):
        super().__init__(f"stopped: {made} done, {left} not started; rerun to resume")
        self.status, self.made, self.left = status, made, left


def _workers(jobs: int | None, rows: list) -> int:
    return min(jobs or os.cpu_count() or 1, max(1, len(rows)))


def _connect(address: str):
    """A client of the running Dask scheduler at ``address``; InputError when it is not there."""
    try:
        from distributed import Client
    except ImportError as error:
        raise missing_extra("--cluster needs Dask distributed", "cluster", error) from None
    try:
        return Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as error:
        raise InputError(f"cannot reach the Dask scheduler at {address}: {error}") from None


def _progress(results: Iterator[tuple[Row, dict]], total: int) -> Iterator[tuple[Row, dict]]:
    from tqdm import tqdm

    yield from tqdm(results, total=total, unit="clip", desc="batch", disable=total == 0)
