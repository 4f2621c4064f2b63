"""The results file: one JSON line per episode, appended the moment its run ends.

A run's lines are written by one ``os.write`` on a file opened for appending, so a bench killed
at any instant leaves whole runs behind, at worst followed by one torn line. Opening the store
drops a torn line and any run with fewer lines than agents (rewriting the file atomically), so
re-running the same command resumes exactly where it stopped: every recorded run is skipped,
none is repeated.
"""

from __future__ import annotations

import json
import os
from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

RUNS_FILE = "runs.jsonl"


class Store:
    """``OUT/runs.jsonl``: records keyed by run ``id`` (one record per agent of the run)."""

    def __init__(self, out: str | Path) -> None:
        self.dir = Path(out)
        self.dir.mkdir(parents=True, exist_ok=True)
        self.path = self.dir / RUNS_FILE
        self.runs: dict[str, list[dict[str, Any]]] = {}
        self._fd = -1
        self._load()
        self._open()

    def _open(self) -> None:
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def _load(self) -> None:
        if not self.path.exists():
            return
        raw = self.path.read_bytes()
        groups: dict[str, list[dict[str, Any]]] = defaultdict(list)
        clean = True
        for line in raw.split(b"\n"):
            if not line.strip():
                continue
            try:
                rec = json.loads(line)
                groups[rec["id"]].append(rec)
            except (ValueError, KeyError, TypeError):
                clean = False  # a torn last line of a killed bench
        if raw and not raw.endswith(b"\n"):
            clean = False
        for rid, recs in groups.items():
            n = recs[0].get("n_agents", 1)
            if len(recs) == n and len({r.get("agent_index") for r in recs}) == n:
                self.runs[rid] = sorted(recs, key=lambda r: r.get("agent_index", 0))
            else:
                clean = False
        if not clean:
            self._rewrite()

    def _rewrite(self) -> None:
        tmp = self.path.with_suffix(".jsonl.tmp")
        with open(tmp, "w", encoding="utf-8") as f:
            for recs in self.runs.values():
                for r in recs:
                    f.write(json.dumps(r, allow_nan=False) + "\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)
        if self._fd >= 0:  # the old descriptor points at the replaced file
            os.close(self._fd)
            self._open()

    def __contains__(self, run_id: str) -> bool:
        return run_id in self.runs

    def add(self, records: list[dict[str, Any]]) -> None:
        """Append the records of one finished run, in one write."""
        if not records:
            return
        data = "".join(json.dumps(r, allow_nan=False) + "\n" for r in records).encode()
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
        self.runs[records[0]["id"]] = records

    def drop(self, run_ids: Iterable[str]) -> None:
        """Forget these runs (``--retry-errors``), rewriting the file."""
        ids = set(run_ids) & set(self.runs)
        if ids:
            for rid in ids:
                del self.runs[rid]
            self._rewrite()

    def records(self, run_ids: Iterable[str] | None = None) -> list[dict[str, Any]]:
        ids = list(self.runs) if run_ids is None else [i for i in run_ids if i in self.runs]
        return [r for i in ids for r in self.runs[i]]

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_records(path: str | Path) -> list[dict[str, Any]]:
    """Every complete record of a results file or folder (``pandas.DataFrame(records)``)."""
    p = Path(path)
    if p.is_dir():
        p = p / RUNS_FILE
    out = []
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except ValueError:
            continue
    return out
