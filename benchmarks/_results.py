"""Each benchmark's figures as one JSON file, ``benchmarks/results/<name>.json``: the rows the
README's performance table shows (written from the numbers measured, never by hand), with the
date, the machine and its load average, and the command that reproduces them.
``benchmarks/table.py`` renders the README table from these files.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict:
    """The machine the figures come from: CPU model, cores, Python and the array libraries."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    libs = {
        m: getattr(sys.modules[m], "__version__", "?")
        for m in ("numpy", "numba", "casadi")
        if m in sys.modules
    }
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "system": platform.system(),
        **libs,
    }


def row(what: str, figure: str, baseline: str = "", target: str = "", **values: float) -> dict:
    """One line of the README table; ``values`` are the raw numbers the strings were made of."""
    return {
        "what": what,
        "figure": figure,
        "baseline": baseline,
        "target": target,
        "values": values,
    }


def record(
    name: str,
    rows: list[dict],
    command: str,
    load_start: tuple[float, ...] | None = None,
    note: str = "",
    **extra: object,
) -> Path:
    """Write ``results/<name>.json`` (``load_start``: ``os.getloadavg()`` when the run began;
    the load at the end is read now; ``extra``: further keys, e.g. a benchmark's own table)."""
    RESULTS.mkdir(exist_ok=True)
    out = {
        "benchmark": name,
        "command": command,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "machine": machine(),
        "load_start": list(load_start) if load_start is not None else None,
        "load_end": list(os.getloadavg()),
        "carried": False,
        "note": note,
        "rows": rows,
        **extra,
    }
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps(out, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    print(f"results: {path.relative_to(RESULTS.parents[1])}")
    return path
