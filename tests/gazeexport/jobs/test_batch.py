"""gazeexport batch: a manifest's clips on local workers and on a Dask cluster, the same bytes as
sample, bad rows skipped with their line, nothing written twice, and resuming where it stopped: from
the appended record (batch.jsonl) however the batch ended, trusting a file's size and mtime before its hash."""

import hashlib
import json
import os
from pathlib import Path

from gazeexport.cli import main
from helpers.tools import require

MANIFEST = """name,ocean,duration,seed,format,loop
calm,LHLMM,2s,1,"glb,csv",false
busy,HMHHL,3s,7,"glb,usda,csv",
idle,?????,2s,3,glb,true
"""


def write(folder: Path, text: str) -> Path:
    path = folder / "crowd.csv"
    path.write_text(text)
    return path


def expected(folder: Path) -> dict[str, bytes]:
    """What gazeexport sample writes for the manifest's rows."""
    folder.mkdir()
    for arguments in (
        ["--ocean", "LHLMM", "--duration", "2s", "--seed", "1", "--format", "glb,csv", "-o", str(folder / "calm")],
        ["--ocean", "HMHHL", "--duration", "3s", "--seed", "7", "--format", "glb,usda,csv", "-o", str(folder / "busy")],
        [
            "--ocean",
            "?????",
            "--duration",
            "2s",
            "--seed",
            "3",
            "--format",
            "glb",
            "--loop",
            "-o",
            str(folder / "idle"),
        ],
    ):
        assert main(["sample", *arguments]) == 0
    return {path.name: path.read_bytes() for path in folder.iterdir()}


def made(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in folder.iterdir() if path.name != "batch.jsonl"}


def record_of(folder: Path) -> dict[str, dict]:
    """OUTDIR/batch.jsonl as rows by name (a later line for a row supersedes an earlier one); every line whole."""
    data = (folder / "batch.jsonl").read_bytes()
    assert not data or data.endswith(b"\n")
    rows = {}
    for line in data.splitlines():
        value = json.loads(line)
        rows[value.pop("row")] = value
    return rows


def assert_recorded_files(folder: Path, record: dict) -> None:
    """Each recorded file is there with the recorded SHA-256, size and mtime_ns."""
    for path, entry in record["outputs"].items():
        info = (folder / path).stat()
        assert hashlib.sha256((folder / path).read_bytes()).hexdigest() == entry["sha256"]
        assert (entry["size"], entry["mtime_ns"]) == (info.st_size, info.st_mtime_ns)


def test_rows_run_on_local_workers_and_write_what_sample_writes(tmp_path, capsys):
    assert main(["batch", str(write(tmp_path, MANIFEST)), "-o", str(tmp_path / "out"), "--jobs", "2"]) == 0
    assert made(tmp_path / "out") == expected(tmp_path / "sampled")
    summary = record_of(tmp_path / "out")
    assert [summary[name]["line"] for name in ("calm", "busy", "idle")] == [2, 3, 4]
    for record in summary.values():  # the recorded hashes and stats are those of the files written
        assert_recorded_files(tmp_path / "out", record)
    assert set(summary["busy"]["outputs"]) == {"busy.glb", "busy.usda", "busy.csv"}


def test_bad_rows_are_skipped_with_their_line_and_the_rest_go_on(tmp_path, capsys):
    manifest = MANIFEST + "wrong,XYZ,2s,1,glb,false\n../escape,LLLLL,2s,1,glb,false\nodd,LLLLL,2s,1,obj,false\n"
    assert main(["batch", str(write(tmp_path, manifest)), "-o", str(tmp_path / "out"), "--jobs", "1"]) == 1
    out = capsys.readouterr().out
    assert "manifest line 5: OCEAN code 'XYZ'" in out and "manifest line 6: name '../escape'" in out
    assert "manifest line 7: unknown format 'obj'" in out
    summary = record_of(tmp_path / "out")
    assert {key for key, record in summary.items() if "error" in record} == {"line 5", "line 6", "line 7"}
    assert sorted(made(tmp_path / "out")) == ["busy.csv", "busy.glb", "busy.usda", "calm.csv", "calm.glb", "idle.glb"]


def test_two_rows_of_one_name_are_refused_before_anything_runs(tmp_path, capsys):
    manifest = "name,ocean,format\nx,LLLLL,glb\nx,HHHHH,csv\n"  # different files, one record
    assert main(["batch", str(write(tmp_path, manifest)), "-o", str(tmp_path / "out")]) == 2
    assert "manifest lines 2 and 3 both name their clip 'x'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_two_rows_writing_one_file_are_refused_before_anything_runs(tmp_path, capsys):
    manifest = 'name,ocean,format\nsame,LLLLL,glb\nsame.glb,HHHHH,"glb,csv"\n'  # both write same.glb
    assert main(["batch", str(write(tmp_path, manifest)), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "manifest lines 2 and 3 would both write" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_an_interrupted_batch_resumes_without_redoing_what_is_done(tmp_path, capsys):
    manifest, out = write(tmp_path, MANIFEST), tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    first = made(out)
    (out / "calm.csv").unlink()  # lost
    (out / "idle.glb").write_bytes(b"half a file")  # not what was recorded
    capsys.readouterr()
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    assert "3 rows: 1 already done, 2 to make, 0 bad" in capsys.readouterr().out
    assert made(out) == first
    assert main(["batch", str(manifest), "-o", str(out)]) == 0
    assert "3 rows: 3 already done, 0 to make" in capsys.readouterr().out
    changed = MANIFEST.replace("calm,LHLMM,2s,1", "calm,LHLMM,2s,2")  # other arguments: made again
    assert main(["batch", str(write(tmp_path, changed)), "-o", str(out)]) == 0
    assert "3 rows: 2 already done, 1 to make" in capsys.readouterr().out


def _counting_hashes(monkeypatch) -> list[Path]:
    """Count the files resume reads to hash (batch_record.file_entry in this process); the paths read."""
    from gazeexport.jobs import batch_record

    read, real = [], batch_record.file_entry
    monkeypatch.setattr(batch_record, "file_entry", lambda path: read.append(Path(path).name) or real(path))
    return read


def test_resume_trusts_size_and_mtime_and_rehashes_only_a_file_whose_stat_changed(tmp_path, capsys, monkeypatch):
    import os

    manifest, out = write(tmp_path, MANIFEST), tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    first = made(out)
    hashed = _counting_hashes(monkeypatch)
    capsys.readouterr()
    assert main(["batch", str(manifest), "-o", str(out)]) == 0
    assert "3 rows: 3 already done, 0 to make" in capsys.readouterr().out
    assert hashed == []  # every size and mtime_ns matched: nothing read
    info = (out / "calm.glb").stat()
    os.utime(out / "calm.glb", ns=(info.st_atime_ns, info.st_mtime_ns + 10**9))  # touched, the same bytes
    assert main(["batch", str(manifest), "-o", str(out)]) == 0
    assert "3 rows: 3 already done, 0 to make" in capsys.readouterr().out
    assert hashed == ["calm.glb"]  # read once, the hash matched
    assert record_of(out)["calm"]["outputs"]["calm.glb"]["mtime_ns"] == info.st_mtime_ns + 10**9
    assert main(["batch", str(manifest), "-o", str(out)]) == 0
    assert hashed == ["calm.glb"]  # the new mtime was recorded: not read again
    changed = bytearray(first["busy.csv"])
    changed[-2] ^= 1  # the same size, other bytes, a new mtime
    (out / "busy.csv").write_bytes(changed)
    os.utime(out / "busy.csv", ns=(info.st_atime_ns, info.st_mtime_ns + 2 * 10**9))
    assert main(["batch", str(manifest), "-o", str(out)]) == 0
    assert "3 rows: 2 already done, 1 to make" in capsys.readouterr().out
    assert hashed == ["calm.glb", "busy.csv"]
    assert made(out) == first
    for record in record_of(out).values():
        assert_recorded_files(out, record)


def test_a_killed_batch_keeps_every_finished_row_and_resumes_the_rest(tmp_path, capsys):
    """kill -9 of the batch and its workers (nothing runs a clean-up): every row recorded before is whole
    in batch.jsonl, its files as recorded, and the same command makes only the others."""
    import os
    import signal
    import subprocess
    import sys
    import time

    rows = "".join(f"clip{k},HMLHL,10m,{k},glb,\n" for k in range(8))
    manifest, out = write(tmp_path, "name,ocean,duration,seed,format,loop\n" + rows), tmp_path / "out"
    command = [sys.executable, "-m", "gazeexport", "batch", str(manifest), "-o", str(out), "--jobs", "2"]
    semaphores = set(Path("/dev/shm").glob("sem.mp-*"))
    batch = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while _recorded_lines(out) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(batch.pid, signal.SIGKILL)  # the batch, its workers and multiprocessing's resource tracker, at once
    batch.wait(timeout=30)
    for left in set(Path("/dev/shm").glob("sem.mp-*")) - semaphores:  # what only that tracker would have removed
        left.unlink(missing_ok=True)
    recorded = record_of(out)
    assert 2 <= len(recorded) < 8 and all("outputs" in record for record in recorded.values())
    for record in recorded.values():
        assert_recorded_files(out, record)
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "2"]) == 0
    assert f"8 rows: {len(recorded)} already done, {8 - len(recorded)} to make" in capsys.readouterr().out
    resumed = record_of(out)
    assert sorted(resumed) == [f"clip{k}" for k in range(8)]
    assert {name: resumed[name] for name in recorded} == recorded  # kept as they were
    for record in resumed.values():
        assert_recorded_files(out, record)


def test_a_torn_last_line_is_ignored_and_its_row_made_again(tmp_path, capsys):
    manifest, out = write(tmp_path, MANIFEST), tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    first = made(out)
    data = (out / "batch.jsonl").read_bytes()
    last = data.rstrip(b"\n").rfind(b"\n") + 1
    torn = json.loads(data[last:])["row"]
    (out / "batch.jsonl").write_bytes(data[: last + (len(data) - last) // 2])  # a write cut short by kill -9
    capsys.readouterr()
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    log = capsys.readouterr().out
    assert "batch.jsonl line 3 was cut short (an interrupted write); its row is made again" in log
    assert "3 rows: 2 already done, 1 to make, 0 bad" in log
    assert sorted(record_of(out)) == ["busy", "calm", "idle"] and torn in record_of(out)  # whole lines again
    assert made(out) == first


def test_a_later_line_for_a_row_supersedes_an_earlier_one(tmp_path, capsys):
    manifest, out = write(tmp_path, MANIFEST), tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    with open(out / "batch.jsonl", "a") as record:
        record.write(json.dumps({"row": "calm", "line": 2, "error": "failed in a later run"}) + "\n")
    capsys.readouterr()
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    assert "3 rows: 2 already done, 1 to make" in capsys.readouterr().out
    assert "outputs" in record_of(out)["calm"] and (out / "batch.jsonl").read_text().count("\n") == 3


def test_a_corrupt_record_line_is_a_one_line_error_and_nothing_runs(tmp_path, capsys, monkeypatch):
    from gazeexport.jobs import batch_record

    manifest, out = write(tmp_path, MANIFEST), tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    lines = (out / "batch.jsonl").read_bytes().splitlines(keepends=True)
    for bad, reason in (
        (b'{"row": "calm", "line": 2,\n', "line 2: the JSON does not parse ("),
        (b"[1, 2]\n", "line 2 is not a row's record (a JSON object with a 'row' name)"),
        (b'{"line": 2}\n', "line 2 is not a row's record"),
    ):
        (out / "batch.jsonl").write_bytes(lines[0] + bad + b"".join(lines[1:]))
        (out / "calm.glb").unlink(missing_ok=True)  # a row to make, were the record read past the error
        capsys.readouterr()
        assert main(["batch", str(manifest), "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert f"batch record {out / 'batch.jsonl'} {reason}" in err and err.count("\n") == 1, err
        assert "remove that line (its row is made again)" in err
        assert not (out / "calm.glb").exists()  # nothing ran
    (out / "batch.jsonl").write_bytes(b"".join(lines))
    monkeypatch.setattr(batch_record, "MAX_BATCH_RECORD_BYTES", 100)
    assert main(["batch", str(manifest), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "batch record" in err and "at most 100 are read" in err and err.count("\n") == 1


def test_a_single_object_batch_json_resumes_and_is_replaced(tmp_path, capsys, monkeypatch):
    """A batch.json record (one JSON object of the rows, a file's SHA-256 alone): its rows still done are
    carried into batch.jsonl (each file hashed once), the others made again, and batch.json goes."""
    manifest, out = write(tmp_path, MANIFEST), tmp_path / "out"
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    first = made(out)
    old = {
        name: {**record, "outputs": {path: entry["sha256"] for path, entry in record["outputs"].items()}}
        for name, record in record_of(out).items()
    }
    (out / "batch.jsonl").unlink()
    (out / "batch.json").write_text(json.dumps(old, indent=1) + "\n")
    (out / "idle.glb").write_bytes(b"half a file")  # not what was recorded
    hashed = _counting_hashes(monkeypatch)
    capsys.readouterr()
    assert main(["batch", str(manifest), "-o", str(out), "--jobs", "1"]) == 0
    assert "3 rows: 2 already done, 1 to make, 0 bad" in capsys.readouterr().out
    assert sorted(hashed) == ["busy.csv", "busy.glb", "busy.usda", "calm.csv", "calm.glb", "idle.glb"]
    assert not (out / "batch.json").exists() and made(out) == first
    for record in record_of(out).values():
        assert_recorded_files(out, record)


def test_rows_run_as_tasks_on_a_dask_cluster(tmp_path, capsys):
    try:
        from distributed import LocalCluster
    except ImportError:
        require(False, "Dask distributed (pip install 'gazeexport[cluster]')")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        status = main(
            [
                "batch",
                str(write(tmp_path, MANIFEST)),
                "-o",
                str(tmp_path / "out"),
                "--cluster",
                cluster.scheduler_address,
            ]
        )
    assert status == 0
    assert made(tmp_path / "out") == expected(tmp_path / "sampled")


def test_an_unreachable_cluster_is_one_line(tmp_path, capsys):
    try:
        import distributed  # noqa: F401
    except ImportError:
        require(False, "Dask distributed (pip install 'gazeexport[cluster]')")
    status = main(
        ["batch", str(write(tmp_path, MANIFEST)), "-o", str(tmp_path / "out"), "--cluster", "tcp://127.0.0.1:9"]
    )
    err = capsys.readouterr().err
    assert status == 2 and "cannot reach the Dask scheduler" in err and err.count("\n") == 1


def _stop_mid_batch(tmp_path: Path, signals: list[int]) -> tuple[int, str, dict, Path, list]:
    """Start a 40-row batch on 2 local workers, wait for its first recorded row, send ``signals`` to the
    batch (the first one, then the rest a moment later); (exit status, stderr, batch.jsonl, OUTDIR, the
    batch's child processes as psutil.Process)."""
    import os
    import subprocess
    import sys
    import time

    import psutil

    rows = "".join(f"clip{k},HMLHL,10m,{k},glb,\n" for k in range(40))  # about 0.4 s a row
    manifest = write(tmp_path, "name,ocean,duration,seed,format,loop\n" + rows)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "gazeexport", "batch", str(manifest), "-o", str(out), "--jobs", "2"]
    batch = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not _recorded_lines(out) and time.monotonic() < deadline:  # the record exists from the start
        time.sleep(0.05)
    workers = psutil.Process(batch.pid).children(recursive=True)
    for k, number in enumerate(signals):
        if k:
            time.sleep(0.3)
        os.kill(batch.pid, number)
    _, err = batch.communicate(timeout=60)
    return batch.returncode, err, record_of(out), out, workers


def _recorded_lines(out: Path) -> int:
    try:
        return (out / "batch.jsonl").read_bytes().count(b"\n")
    except FileNotFoundError:
        return 0


def _assert_clean_stop(err: str, record: dict, out: Path, workers: list) -> None:
    import re

    import psutil

    made = [name for name, row in record.items() if "outputs" in row]
    found = re.search(r"stopped: (\d+) done, (\d+) not started; rerun to resume", err)
    assert found and int(found[1]) == len(made) and int(found[1]) + int(found[2]) == 40, err
    assert 1 <= len(made) < 40  # it stopped mid-batch, and what it finished is recorded
    for name in made:
        assert_recorded_files(out, record[name])
    assert sorted(p.name for p in out.iterdir()) == sorted(["batch.jsonl", *(f"{name}.glb" for name in made)])
    assert not list(out.rglob("*.part"))  # no temporary file left
    # every child ends with the batch: the workers before it exits, multiprocessing's resource tracker
    # as soon as it reads that the batch has gone (a moment later, hence the wait)
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert workers and not [p for p in alive if p.status() != psutil.STATUS_ZOMBIE], alive


def test_ctrl_c_stops_a_batch_cleanly_and_records_every_finished_row(tmp_path):
    import signal

    status, err, record, out, workers = _stop_mid_batch(tmp_path, [signal.SIGINT])
    assert status == 130
    _assert_clean_stop(err, record, out, workers)


def test_sigterm_or_two_ctrl_c_stop_a_batch_as_cleanly(tmp_path):
    import signal

    (tmp_path / "term").mkdir()
    status, err, record, out, workers = _stop_mid_batch(tmp_path / "term", [signal.SIGTERM])
    assert status == 143
    _assert_clean_stop(err, record, out, workers)
    (tmp_path / "twice").mkdir()
    status, err, record, out, workers = _stop_mid_batch(tmp_path / "twice", [signal.SIGINT, signal.SIGINT])
    assert status == 130
    _assert_clean_stop(err, record, out, workers)


def test_a_batch_that_fails_unexpectedly_leaves_no_worker_behind(tmp_path, monkeypatch):
    import psutil
    import pytest

    from gazeexport.jobs import batch, batch_record

    def broken(self, row, record):
        raise RuntimeError("disk full")

    monkeypatch.setattr(batch_record.RecordFile, "append", broken)  # the first row's line cannot be written
    rows = "".join(f"clip{k},HMLHL,10m,{k},glb,\n" for k in range(20))
    manifest = write(tmp_path, "name,ocean,duration,seed,format,loop\n" + rows)
    before = {child.pid for child in psutil.Process().children(recursive=True)}
    with pytest.raises(RuntimeError, match="disk full"):
        batch.run_batch(manifest, tmp_path / "out", 2, None, lambda line: None)
    left = [c for c in psutil.Process().children(recursive=True) if c.pid not in before and c.is_running()]
    workers = [c for c in left if c.status() != psutil.STATUS_ZOMBIE and "spawn_main" in " ".join(c.cmdline())]
    assert not workers, [c.cmdline() for c in left]  # (multiprocessing's resource tracker may stay; it is no worker)
    assert len(list((tmp_path / "out").glob("*.glb"))) < 20  # the workers did not go on with the queue


def test_a_stop_removes_what_a_row_cut_short_wrote_unrecorded_but_never_older_files(tmp_path):
    """A worker ended by a stop after its file was in place, before its record arrived: the file goes (the
    row is made again on resume); a file that was there before the run, and a recorded row's, stay."""
    import os
    import time

    from gazeexport.jobs.batch import plan, read_manifest, remove_unrecorded

    rows, _ = read_manifest(write(tmp_path, "name,ocean,format\ncut,HMLHL,glb\nold,HMLHL,glb\nkept,HMLHL,glb\n"))
    rows, _ = plan(rows, tmp_path / "out")
    (tmp_path / "out").mkdir()
    since = time.time()
    for name in ("cut", "old", "kept"):
        (tmp_path / "out" / f"{name}.glb").write_bytes(b"glTF")
    os.utime(tmp_path / "out" / "old.glb", (since - 3600, since - 3600))  # a user's file from before the run
    remove_unrecorded(rows, {"kept": {"outputs": {"kept.glb": "digest"}}}, tmp_path / "out", since)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["kept.glb", "old.glb"]


def test_a_manifest_the_csv_module_refuses_is_one_line_with_its_line(tmp_path, capsys):
    manifest = write(tmp_path, "name,ocean\nok,HMLHL\n" + "a" * 200_000 + ",HMLHL\n")
    assert main(["batch", str(manifest), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "line 3: field larger than field limit" in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_a_folder_no_batch_made_is_written_into_only_with_force(tmp_path, capsys):
    manifest = write(tmp_path, "name,ocean,duration,format\nmine,HMLHL,1s,glb\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.glb").write_bytes(b"a user's own file")
    assert main(["batch", str(manifest), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds files (e.g. mine.glb) and no batch.jsonl" in err and err.count("\n") == 1
    assert (out / "mine.glb").read_bytes() == b"a user's own file" and sorted(os.listdir(out)) == ["mine.glb"]
    assert main(["batch", str(manifest), "-o", str(out), "--force"]) == 0
    made = (out / "mine.glb").read_bytes()
    assert made.startswith(b"glTF")
    # the folder now holds its record: a rerun needs no --force, and a changed file is made again
    (out / "mine.glb").write_bytes(b"edited")
    assert main(["batch", str(manifest), "-o", str(out)]) == 0
    assert (out / "mine.glb").read_bytes() == made


DIRECTED_TARGETS = "time,x,y\n0.5,0.3,0.5\n2.0,0.7,0.4\n"


def test_direction_columns_write_what_sample_writes_with_those_options(tmp_path, capsys):
    """look_at (relative to the manifest), attention, head, blink_rate, gaze_range and pupil_offset are sample's
    options: each row writes sample's bytes for them, and a row without them what it wrote before."""
    (tmp_path / "targets").mkdir()
    (tmp_path / "targets" / "t.csv").write_text(DIRECTED_TARGETS)
    manifest = (
        "name,ocean,duration,seed,format,look_at,attention,head,blink_rate,gaze_range,pupil_offset\n"
        "held,HMLHL,3s,2,glb,targets/t.csv,0.9,true,0.5x,,\n"
        "toned,LHMLH,3s,1,glb,,,,12/min,0.6,1.5\n"
        "plain,MMMMM,2s,0,glb,,,,,,\n"
    )
    assert main(["batch", str(write(tmp_path, manifest)), "-o", str(tmp_path / "out"), "--jobs", "1"]) == 0
    sampled = tmp_path / "sampled"
    sampled.mkdir()
    base = ["sample", "--duration", "3s", "--format", "glb"]
    targets = ["--look-at", str(tmp_path / "targets" / "t.csv"), "--attention", "0.9", "--head", "--blink-rate", "0.5x"]
    assert main([*base, "--ocean", "HMLHL", "--seed", "2", *targets, "-o", str(sampled / "held")]) == 0
    toned = ["--blink-rate", "12/min", "--gaze-range", "0.6", "--pupil-offset", "1.5"]
    assert main([*base, "--ocean", "LHMLH", "--seed", "1", *toned, "-o", str(sampled / "toned")]) == 0
    plain = ["sample", "--ocean", "MMMMM", "--duration", "2s", "--format", "glb", "-o", str(sampled / "plain")]
    assert main(plain) == 0
    assert made(tmp_path / "out") == made(sampled)
    record = record_of(tmp_path / "out")
    assert set(record["plain"]["arguments"]) == {"name", "ocean", "duration_s", "seed", "rig", "formats", "loop"}
    assert record["held"]["arguments"]["look_at_sha256"] == hashlib.sha256(DIRECTED_TARGETS.encode()).hexdigest()


def test_a_changed_targets_file_remakes_its_row_on_resume(tmp_path, capsys):
    (tmp_path / "t.csv").write_text(DIRECTED_TARGETS)
    manifest = write(tmp_path, "name,ocean,duration,look_at,format\nheld,HMLHL,3s,t.csv,glb\nfree,HMLHL,3s,,glb\n")
    command = ["batch", str(manifest), "-o", str(tmp_path / "out"), "--jobs", "1"]
    assert main(command) == 0
    before = made(tmp_path / "out")
    (tmp_path / "t.csv").write_text(DIRECTED_TARGETS.replace("0.7,0.4", "0.2,0.6"))
    capsys.readouterr()
    assert main(command) == 0
    assert "2 rows: 1 already done, 1 to make" in capsys.readouterr().out
    after = made(tmp_path / "out")
    assert after["free.glb"] == before["free.glb"] and after["held.glb"] != before["held.glb"]


def test_a_bad_direction_is_its_rows_reason_and_the_rest_go_on(tmp_path, capsys):
    (tmp_path / "t.csv").write_text(DIRECTED_TARGETS)
    manifest = (
        "name,ocean,duration,look_at,attention,head,blink_rate,gaze_range,pupil_offset,format\n"
        "a,HMLHL,2s,,0.5,,,,,glb\n"  # attention without targets
        "b,HMLHL,2s,,,true,,,,glb\n"  # a head without targets
        "c,HMLHL,2s,,,,90/min,,,glb\n"
        "d,HMLHL,2s,,,,,3,,glb\n"
        "e,HMLHL,2s,,,,,,lots,glb\n"
        "f,HMLHL,2s,missing.csv,,,,,,glb\n"
        "g,HMLHL,2s,t.csv,,maybe,,,,glb\n"
        "ok,HMLHL,2s,t.csv,,,,,,glb\n"
    )
    assert main(["batch", str(write(tmp_path, manifest)), "-o", str(tmp_path / "out"), "--jobs", "1"]) == 1
    out = capsys.readouterr().out
    for line, reason in (
        (2, "give --look-at too"),
        (3, "give --look-at too"),
        (4, "above 60 blinks a minute"),
        (5, "--gaze-range is a factor"),
        (6, "pupil_offset 'lots' is not a number"),
        (7, "look_at file missing.csv does not exist"),
        (8, "head 'maybe' must be true or false"),
    ):
        (said,) = [text for text in out.splitlines() if f"manifest line {line}: " in text]
        assert reason in said, (line, reason, said)
    assert sorted(made(tmp_path / "out")) == ["ok.glb"]
