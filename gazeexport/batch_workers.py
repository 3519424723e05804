"""Where ``gazeexport batch`` runs its rows, and how it stops: local worker processes or a Dask cluster.

A run (``LocalRun``, ``ClusterRun``) takes the rows and a function making one row's record, and gives
``finished()``: (row, record) as each row ends. Stopping (Ctrl-C or SIGTERM, turned into ``Stopped`` by
``signals_stop``):
- ``stop()`` cancels the rows not started and yields the running ones as they end, so every finished
  row is recorded (local workers ignore SIGINT, so a terminal's Ctrl-C, sent to the whole process group,
  reaches only the batch, which lets each worker end its row: at most one row's time);
- ``kill()``, on a second signal, ends the workers at once and removes the temporary files their
  all-or-nothing writes left in the output folder (gazeexport.core.atomic's ``.NAME.*.part``).
Either way no worker outlives the run.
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


@contextlib.contextmanager
def signals_stop():
    """Within: SIGINT and SIGTERM raise Stopped in the main thread; the previous handlers come back after."""

    def stop(number, frame):
        raise Stopped(number)

    previous = {number: signal.signal(number, stop) for number in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _ignore_interrupts() -> None:
    """A local worker's start: Ctrl-C in the terminal is the batch's to handle."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def remove_partials(folder: Path) -> None:
    """Remove the temporary files of interrupted all-or-nothing writes under ``folder``."""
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

    def stop(self) -> Iterator[tuple[object, dict]]:
        from concurrent.futures import as_completed

        running = {future: row for future, row in self.pending.items() if not future.cancel()}
        self.pending = running
        for future in as_completed(list(running)):
            row = self.pending.pop(future)
            if not future.cancelled() and future.exception() is None:
                yield row, future.result()
        self.pool.shutdown(wait=True)

    def kill(self) -> None:
        processes = list((self.pool._processes or {}).values())  # the executor has no public way to end its workers
        self.pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join(timeout=10)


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

    def stop(self) -> Iterator[tuple[object, dict]]:
        """A cluster's running tasks cannot be left to end without waiting on the cluster: all are cancelled."""
        self.kill()
        return iter(())

    def kill(self) -> None:
        self.client.cancel(list(self.pending))
        self.pending = {}
        self.client.close()
