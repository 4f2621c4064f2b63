"""Ray casting throughput: sidestep's exact vectorised caster beside two baselines.

(a) Mitjans 2014's own method (§2.1.1): march along each beam in 0.02 m steps and test whether the
    points lie inside an obstacle — as Mitjans 2014 does it, point-in-polygon against each obstacle
    in turn (shapely's vectorised ``contains_xy`` over the points of a beam, like MATLAB's
    ``inpolygon``), and (a') a faster variant testing the points once against the union of all
    obstacles;
(b) a per-beam Python loop: each beam intersected exactly with every primitive.

(c) the numpy path of ``cast_scan`` beside its compiled kernel (numba, the ``fast`` extra),
    timed in turns.

Worlds: 50 random boxes (200 segments) + 50 discs with a 360-beam scan; and BARN world 0 with a
720-beam 270° lidar of 30 m range when the data file is present. Targets: the compiled kernel
≥ 8x the numpy path; ≥ 200x faster than (a); ≥ 2 million rays/s on a BARN world, one core.
Writes its figures to ``results/raycast.json`` (the README's table is rendered from it).

    python benchmarks/bench_raycast.py
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import shapely
from _results import record, row
from _timing import median_time, table

from sidestep.core.kernels import numba_available
from sidestep.data import barn_train
from sidestep.world.barn import load_barn
from sidestep.world.geometry import Circle, Geometry, rectangle
from sidestep.world.raycast import cast_rays, cast_scan

BACKEND = "numba" if numba_available() else "numpy"
BARN = Path(os.environ.get("SIDESTEP_BARN") or barn_train())


def random_world(seed: int = 0) -> tuple[list, Geometry]:
    rng = np.random.default_rng(seed)
    shapes: list = []
    while len(shapes) < 50:
        c = rng.uniform(-10, 10, 2)
        if np.hypot(*c) > 1.5:
            shapes.append(rectangle(c, rng.uniform(0.2, 1.2, 2), float(rng.uniform(0, np.pi))))
    while len(shapes) < 100:
        c = rng.uniform(-10, 10, 2)
        if np.hypot(*c) > 1.5:
            shapes.append(Circle((float(c[0]), float(c[1])), float(rng.uniform(0.1, 0.5))))
    return shapes, Geometry.build(shapes)


def mitjans_march(origin: np.ndarray, angles: np.ndarray, max_range: float, union) -> np.ndarray:
    """Mitjans 2014's sampling sonar: points every 0.02 m along each beam, first one inside."""
    steps = np.arange(0.0, max_range + 1e-9, 0.02)
    out = np.full(len(angles), max_range)
    for i, a in enumerate(angles):
        px = origin[0] + steps * np.cos(a)
        py = origin[1] + steps * np.sin(a)
        inside = shapely.contains_xy(union, px, py)
        k = np.flatnonzero(inside)
        if len(k):
            out[i] = steps[k[0]]
    return out


def mitjans_march_per_obstacle(
    origin: np.ndarray, angles: np.ndarray, max_range: float, obstacles
) -> np.ndarray:
    """The same march with Mitjans 2014's test as written: inpolygon of the beam's points against
    each obstacle in turn (MATLAB's inpolygon takes one polygon and many points)."""
    steps = np.arange(0.0, max_range + 1e-9, 0.02)
    out = np.full(len(angles), max_range)
    for i, a in enumerate(angles):
        px = origin[0] + steps * np.cos(a)
        py = origin[1] + steps * np.sin(a)
        inside = np.zeros(len(steps), dtype=bool)
        for ob in obstacles:
            inside |= shapely.contains_xy(ob, px, py)
        k = np.flatnonzero(inside)
        if len(k):
            out[i] = steps[k[0]]
    return out


def per_beam_loop(
    origin: np.ndarray, angles: np.ndarray, max_range: float, geom: Geometry
) -> np.ndarray:
    return np.array([cast_rays(origin[None], np.array([a]), max_range, geom)[0] for a in angles])


def both(fn_of_backend, repeats: int = 15) -> tuple[float, float]:
    """Median seconds per call of the compiled and the numpy caster, interleaved so that a
    change of load hits both alike."""
    fast, slow = [], []
    for _ in range(3):
        fast.append(median_time(lambda: fn_of_backend(BACKEND), repeats // 3 + 1))
        slow.append(median_time(lambda: fn_of_backend("numpy"), repeats // 3 + 1))
    return float(np.median(fast)), float(np.median(slow))


def mrays(rate: float) -> str:
    return f"{rate / 1e6:.1f} M rays/s"


def main() -> None:
    load0 = os.getloadavg()
    rows, readme = [], []
    shapes, geom = random_world()
    union = shapely.union_all(
        [
            shapely.Polygon(s.vertices)
            if hasattr(s, "vertices")
            else shapely.Point(s.center).buffer(s.radius, 64)
            for s in shapes
        ]
    )
    shapely.prepare(union)
    obstacles = [
        shapely.Polygon(s.vertices)
        if hasattr(s, "vertices")
        else shapely.Point(s.center).buffer(s.radius, 64)
        for s in shapes
    ]
    for ob in obstacles:
        shapely.prepare(ob)
    origin, beams, R = np.zeros(2), np.linspace(-np.pi, np.pi, 360, endpoint=False), 8.0
    t_fast, t_np = both(lambda b: cast_scan(origin[None], np.zeros(1), beams, R, geom, backend=b))
    sub = beams[::12]  # the baselines are slow: time 30 beams and scale per ray
    t_march = (
        median_time(lambda: mitjans_march(origin, sub, R, union), repeats=5) / len(sub) * len(beams)
    )
    t_mitjans = (
        median_time(lambda: mitjans_march_per_obstacle(origin, sub, R, obstacles), repeats=3)
        / len(sub)
        * len(beams)
    )
    t_loop = (
        median_time(lambda: per_beam_loop(origin, sub, R, geom), repeats=5) / len(sub) * len(beams)
    )
    fast = cast_scan(origin[None], np.zeros(1), beams, R, geom)[0]
    err = np.max(np.abs(mitjans_march(origin, sub, R, union) - fast[::12]))
    n = len(beams)
    rows += [
        ("200 segs + 50 discs, 360 beams", f"sidestep cast_scan ({BACKEND})", n / t_fast, 1.0),
        ("", "sidestep cast_scan (numpy)", n / t_np, t_np / t_fast),
        ("", "(a) seed: 0.02 m march, inpolygon per obstacle", n / t_mitjans, t_mitjans / t_fast),
        ("", "(a') the march, one test on the union", n / t_march, t_march / t_fast),
        ("", "(b) per-beam Python loop", n / t_loop, t_loop / t_fast),
    ]
    readme.append(
        row(
            "ray casting, 360 beams, 200 segments + 50 discs",
            f"{mrays(n / t_fast)} ({BACKEND})",
            f"numpy path {mrays(n / t_np)}: {t_np / t_fast:.1f}x; Mitjans 2014's 0.02 m march with "
            f"`inpolygon` per obstacle {t_mitjans / t_fast:,.0f}x, tested once on the union "
            f"{t_march / t_fast:,.0f}x; a per-beam loop {t_loop / t_fast:,.0f}x",
            ">= 8x the numpy path; >= 200x Mitjans 2014's method",
            rays_per_s=n / t_fast,
            numpy_rays_per_s=n / t_np,
            mitjans_ratio=t_mitjans / t_fast,
        )
    )
    print(f"the march of Mitjans 2014: range error vs exact {err:.3f} m (its 0.02 m step)")
    if BARN.is_file():
        d = load_barn(BARN)
        g = d.world(0).geometry()
        lidar = np.linspace(-0.75 * np.pi, 0.75 * np.pi, 720)
        poses = [np.array([-2.25, 3.0, np.pi / 2]), np.array([-2.25, 7.5, np.pi / 2])]
        rates, np_rates = [], []
        for p in poses:
            t, tn = both(lambda b, p=p: cast_scan(p[None, :2], p[2:3], lidar, 30.0, g, backend=b))
            tl = (
                median_time(
                    lambda p=p: per_beam_loop(p[:2], p[2] + lidar[::24], 30.0, g), repeats=5
                )
                / 30
                * 720
            )
            rates.append(720 / t)
            np_rates.append(720 / tn)
            rows += [
                (
                    f"BARN world 0 ({len(g.circles)} discs), 720 beams, y={p[1]:g}",
                    f"sidestep cast_scan ({BACKEND})",
                    720 / t,
                    1.0,
                ),
                ("", "sidestep cast_scan (numpy)", 720 / tn, tn / t),
                ("", "(b) per-beam Python loop", 720 / tl, tl / t),
            ]
        rate, np_rate = float(np.median(rates)), float(np.median(np_rates))
        readme.append(
            row(
                f"ray casting, BARN world 0 ({len(g.circles)} discs), 720-beam 270° 30 m lidar",
                f"{mrays(rate)} ({BACKEND})",
                f"numpy path {mrays(np_rate)}: {rate / np_rate:.1f}x",
                ">= 8x the numpy path; >= 2 M rays/s",
                rays_per_s=rate,
                numpy_rays_per_s=np_rate,
            )
        )
        # 50 lidars at once, vectorised over sensors
        P = np.column_stack([np.full(50, -2.25), np.linspace(3, 9, 50), np.full(50, np.pi / 2)])
        t50, t50n = both(
            lambda b: cast_scan(P[:, :2], P[:, 2], lidar, 30.0, g, backend=b), repeats=7
        )
        rows += [
            (
                "BARN world 0, 50 lidars x 720 beams",
                f"sidestep cast_scan ({BACKEND}, batched)",
                50 * 720 / t50,
                1.0,
            ),
            ("", "sidestep cast_scan (numpy, batched)", 50 * 720 / t50n, t50n / t50),
        ]
    else:
        print(f"(BARN data not found at {BARN}; set SIDESTEP_BARN to include it)")
    print(table(rows, ("world", "method", "rays/s", "time ratio vs sidestep")))
    print(
        "targets: compiled >= 8x the numpy path; >= 200x faster than (a); >= 2,000,000 rays/s on a BARN world"
    )
    if BACKEND == "numpy":
        print("numba is not installed: both rows are the numpy path (pip install 'sidestep[fast]')")
    record("raycast", readme, "python benchmarks/bench_raycast.py", load0)


if __name__ == "__main__":
    main()
