"""Test configuration: import the package from this checkout's ``src``."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import matplotlib
import pytest

matplotlib.use("Agg")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
os.environ.setdefault("MPLBACKEND", "Agg")
# the MPC's ddp compiles each new problem shape (10-30 s) by default; tests run it interpreted
# unless they ask for the compiler (tests/controllers/mpc/test_mpc_jit.py)
os.environ.setdefault("SIDESTEP_JIT", "0")

SRC = Path(__file__).resolve().parents[1] / "src"


@pytest.fixture
def dask_scheduler(monkeypatch: pytest.MonkeyPatch) -> Iterator[Callable[[int], str]]:
    """``start(n_workers)``: the address of a local Dask cluster of worker processes that
    import sidestep from this checkout (``PYTHONPATH``, restored after the test); closed after
    the test."""
    distributed = pytest.importorskip("dask.distributed")
    old = os.environ.get("PYTHONPATH")
    monkeypatch.setenv("PYTHONPATH", str(SRC) + (os.pathsep + old if old else ""))
    clusters: list[Any] = []

    def start(n_workers: int = 1) -> str:
        cluster = distributed.LocalCluster(
            n_workers=n_workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        clusters.append(cluster)
        return cluster.scheduler_address

    yield start
    for cluster in clusters:
        cluster.close()
