"""Where runs execute: in this process, on a local process pool, or on a Dask cluster.

Every path calls the same :func:`~sidestep.bench.suites.execute` on the same tasks, so they
give the same records; the caller's ``on_result`` sees each run the moment it ends (and writes
it). A worker process that dies (a segfault, an out-of-memory kill) takes only the run it held:
the runs in flight are re-run one at a time in a fresh process, and the one that kills its
worker again is recorded as ``error`` with that reason.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from .execute import error_record, execute
from .suites import Task

OnResult = Callable[[Task, list[dict[str, Any]]], None]
DIED = "the worker process died while running it (killed, crashed or out of memory)"


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(1.0)
        if os.getppid() != parent:
            os._exit(1)


def _init_worker(parent: int) -> None:
    # Ctrl-C goes to the whole process group: the parent stops the bench, workers do not
    # print tracebacks; a worker whose parent was killed outright exits instead of lingering
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _pool(jobs: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(jobs, initializer=_init_worker, initargs=(os.getpid(),))


def run_serial(tasks: Sequence[Task], on_result: OnResult) -> None:
    """In this process, one after the other (``--jobs 1``)."""
    for t in tasks:
        on_result(t, execute(t))


def _isolated(task: Task) -> list[dict[str, Any]]:
    ex = _pool(1)
    try:
        return ex.submit(execute, task).result()
    except BrokenProcessPool:
        return [error_record(task, DIED)]
    finally:
        ex.shutdown(wait=True, cancel_futures=True)


def run_pool(tasks: Sequence[Task], on_result: OnResult, jobs: int) -> None:
    """On ``jobs`` worker processes; at most 2·jobs runs in flight, the rest queued here, so
    that when a worker dies the runs it may have held are known."""
    queue = deque(tasks)
    while queue:
        ex = _pool(jobs)
        flight: dict[Future, Task] = {}
        broken = False
        try:
            while queue or flight:
                while queue and len(flight) < 2 * jobs:
                    t = queue.popleft()
                    flight[ex.submit(execute, t)] = t
                done, _ = wait(flight, return_when=FIRST_COMPLETED)
                for f in done:
                    try:
                        recs = f.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    on_result(flight.pop(f), recs)
                if broken:
                    break
        except BaseException:
            ex.shutdown(wait=False, cancel_futures=True)
            raise
        ex.shutdown(wait=not broken, cancel_futures=True)
        if broken:
            suspects = list(flight.values())
            for t in suspects:
                on_result(t, _isolated(t))


def run_dask(tasks: Sequence[Task], on_result: OnResult, address: str) -> None:
    """On the Dask distributed cluster at ``address`` (its workers need sidestep installed)."""
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        from ..core.errors import SidestepError

        raise SidestepError(
            "--cluster needs dask.distributed: pip install 'sidestep[bench]'"
        ) from None
    try:
        client = Client(address, timeout=30, set_as_default=False)
    except (OSError, TimeoutError) as e:
        from ..core.errors import SidestepError

        raise SidestepError(f"--cluster {address}: cannot connect ({e})") from None
    try:
        futures = {
            client.submit(execute, t, pure=False, key=f"sidestep-run-{t.id}"): t for t in tasks
        }
        for f in as_completed(futures, loop=client.loop):
            t = futures[f]
            try:
                recs = f.result()
            except Exception as e:
                recs = [error_record(t, f"{DIED} ({type(e).__name__}: {e})")]
            on_result(t, recs)
            f.release()
    finally:
        client.close()


class Progress:
    """A one-line progress bar on stderr: runs done of total, outcomes so far, time left."""

    def __init__(
        self, total: int, skipped: int = 0, enabled: bool | None = None, width: int = 24
    ) -> None:
        self.total, self.done, self.width = total, skipped, width
        self.skipped = skipped
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self.counts: Counter[str] = Counter()
        self.t0 = time.monotonic()
        self._last = 0.0
        self.draw(force=True)

    def update(self, records: list[dict[str, Any]]) -> None:
        self.done += 1
        self.counts.update(r.get("status", "error") for r in records)
        self.draw()

    def line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        fill = int(round(frac * self.width))
        bar = "#" * fill + "." * (self.width - fill)
        elapsed = time.monotonic() - self.t0
        ran = self.done - self.skipped
        eta = elapsed / ran * (self.total - self.done) if ran else float("nan")
        outcomes = " ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        eta_s = f", {eta:.0f} s left" if ran and self.done < self.total else ""
        return (
            f"bench [{bar}] {self.done}/{self.total} {100 * frac:3.0f}%  {outcomes}  "
            f"{elapsed:.0f} s{eta_s}"
        )

    def draw(self, force: bool = False) -> None:
        now = time.monotonic()
        if not self.enabled or (not force and now - self._last < 0.2 and self.done < self.total):
            return
        self._last = now
        sys.stderr.write("\r\x1b[2K" + self.line())
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            self.draw(force=True)
            sys.stderr.write("\n")
            sys.stderr.flush()
