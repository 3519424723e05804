"""Where ``gazeexport batch`` runs its rows, and how it stops: local worker processes or a Dask cluster.

A run (``LocalRun``, ``ClusterRun``) takes the rows and a function making one row's record, and gives
``finished()``: (row, record) as each row ends. ``stop()`` (on Ctrl-C or SIGTERM, which ``signals``
turns into ``Stopped``) ends the run at once: it cancels the rows not started, ends the workers (a
row being made is dropped, to be made again on resume) and returns the rows that had ended but were
not yet handed out, so that every finished row is recorded. A worker can be ended after its files
are in place but before its record reaches the batch: the caller removes such unrecorded files. Local
workers ignore SIGINT: a terminal's Ctrl-C, sent to the whole process group, is the batch's to handle.
No worker outlives the run; the temporary files of the writes it cut short are for the caller to
remove (``remove_partials``).
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Callable, Iterator
from pathlib import Path


class Stopped(Exception):
    """A batch stopped by a signal; ``status``: the exit status a shell gives it (128 + the signal)."""

    def __init__(self, signal_number: int):
        super().__init__(signal.Signals(signal_number).name)
        self.status = 128 + signal_number


def _raise_stopped(number, frame):
    raise Stopped(number)


@contextlib.contextmanager
def signals():
    """Within: SIGINT and SIGTERM raise Stopped in the main thread; the previous handlers come back after."""
    previous = {number: signal.signal(number, _raise_stopped) for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, old in previous.items():
            signal.signal(number, old)


def _ignore_interrupts() -> None:
    """A local worker's start: Ctrl-C in the terminal is the batch's to handle."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def remove_partials(folder: Path) -> None:
    """Remove the temporary files of interrupted all-or-nothing writes under ``folder``
    (gazeexport.core.atomic's ``.NAME.*.part``)."""
    for partial in folder.rglob(".*.part"):
        partial.unlink(missing_ok=True)


class LocalRun:
    """Rows on local worker processes (spawned; each imports once and makes many clips)."""

    def __init__(self, rows: list, make: Callable, workers: int):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        context = multiprocessing.get_context("spawn")
        self.pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_ignore_interrupts)
        self.pending = {self.pool.submit(make, row): row for row in rows}

    def finished(self) -> Iterator[tuple[object, dict]]:
        from concurrent.futures import as_completed

        for future in as_completed(list(self.pending)):
            yield self.pending.pop(future), future.result()
        self.pool.shutdown(wait=True)

    def stop(self) -> list[tuple[object, dict]]:
        processes = list((self.pool._processes or {}).values())  # the executor has no public way to end them
        self.pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join(timeout=10)
        ended = _ended(self.pending)  # after the workers are gone: a record that arrived meanwhile counts too
        self.pending = {}
        return ended


class ClusterRun:
    """Rows as tasks on a Dask cluster (its workers need gazeexport and OUTDIR's file system)."""

    def __init__(self, rows: list, make: Callable, client):
        self.client = client
        self.pending = {client.submit(make, row, pure=False): row for row in rows}

    def finished(self) -> Iterator[tuple[object, dict]]:
        from distributed import as_completed

        for future in as_completed(list(self.pending)):
            yield self.pending.pop(future), future.result()
        self.client.close()

    def stop(self) -> list[tuple[object, dict]]:
        ended = _ended(self.pending)
        self.client.cancel([future for future in self.pending if not future.done()])
        self.pending = {}
        self.client.close()
        return ended


def _ended(pending: dict) -> list[tuple[object, dict]]:
    """(row, record) of the futures in ``pending`` that ended with a record (a row's own errors are records)."""
    return [(row, future.result()) for future, row in pending.items() if _succeeded(future)]


def _succeeded(future) -> bool:
    if not future.done() or future.cancelled():
        return False
    status = getattr(future, "status", None)  # a Dask future; concurrent.futures has none
    return status == "finished" if status is not None else future.exception() is None
