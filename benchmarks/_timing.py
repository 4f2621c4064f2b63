"""Small timing helpers shared by the benchmark scripts: medians of repeated runs."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def median_time(fn: Callable[[], object], repeats: int = 15, min_time: float = 0.05) -> float:
    """Median seconds per call of ``fn``; each sample loops until ``min_time`` has passed."""
    fn()  # warm-up
    samples = []
    for _ in range(repeats):
        n, t0 = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            el = time.perf_counter() - t0
            if el >= min_time:
                break
        samples.append(el / n)
    return float(np.median(samples))


def table(rows: list[tuple], header: tuple) -> str:
    def fmt(c: object) -> str:
        if isinstance(c, float):
            return f"{c:,.0f}" if abs(c) >= 1000 else f"{c:.3g}"
        return str(c)

    cells = [[str(c) for c in header]] + [[fmt(c) for c in r] for r in rows]
    w = [max(len(r[i]) for r in cells) for i in range(len(header))]
    out = ["  ".join(c.ljust(w[i]) for i, c in enumerate(r)) for r in cells]
    out.insert(1, "  ".join("-" * x for x in w))
    return "\n".join(out)
