"""BARN worlds (Perille et al., "Benchmarking Metric Ground Navigation", SSRR 2020).

The data file (``barn_train.npz`` or one of the same format) holds, per world, a list of cylinder
centres of radius 0.075 m, the reference path and the optimal time OT; start, goal, tolerance and
time limit are shared. Score of a run (BARN Challenge): success · OT / clip(T, k·OT, 8·OT).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import SidestepError
from .geometry import Circle
from .obstacles import Obstacle, World

REQUIRED = (
    "world_id",
    "cylinders_xy",
    "cylinder_offsets",
    "cylinder_radius",
    "optimal_time_s",
    "start_pose",
    "goal_xy",
    "goal_tolerance",
    "time_limit_s",
)


@dataclass(frozen=True, eq=False)
class BarnData:
    """The arrays of a BARN file (see its README)."""

    path: str
    world_id: np.ndarray
    cylinders_xy: np.ndarray
    cylinder_offsets: np.ndarray
    cylinder_radius: float
    optimal_time_s: np.ndarray
    start_pose: np.ndarray
    goal_xy: np.ndarray
    goal_tolerance: float
    time_limit_s: float
    grid: np.ndarray | None = None
    cell_size: float = 0.15
    cell_origin_xy: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.world_id)

    def cylinders(self, k: int) -> np.ndarray:
        """(n, 2) cylinder centres of the k-th world in the file."""
        return self.cylinders_xy[self.cylinder_offsets[k] : self.cylinder_offsets[k + 1]]

    def world(self, k: int, margin: float = 0.0) -> World:
        """The k-th world: every cylinder a circle (not a polygon), optionally inflated."""
        r = self.cylinder_radius
        obs = tuple(Obstacle(Circle((float(x), float(y)), r), margin) for x, y in self.cylinders(k))
        return World(obs, (-6.0, -1.0, 1.5, 15.0))

    def index_of(self, world_id: int) -> int:
        hits = np.flatnonzero(self.world_id == world_id)
        if not len(hits):
            raise SidestepError(f"{self.path}: no BARN world with id {world_id}")
        return int(hits[0])


def score(success: bool, time_s: float, optimal_time_s: float, k: float) -> float:
    """BARN Challenge score of one run: success · OT / clip(T, k·OT, 8·OT)."""
    if not success or not np.isfinite(time_s):
        return 0.0
    return float(optimal_time_s / np.clip(time_s, k * optimal_time_s, 8 * optimal_time_s))


def load_barn(path: str | Path) -> BarnData:
    """Read a BARN ``.npz`` file; a missing file or key is an error naming it."""
    p = Path(path)
    if not p.is_file():
        raise SidestepError(f"{p}: BARN data file not found")
    try:
        d = np.load(p, allow_pickle=False)
    except Exception as e:
        raise SidestepError(f"{p}: not a readable .npz file ({e})") from None
    missing = [k for k in REQUIRED if k not in d.files]
    if missing:
        raise SidestepError(
            f"{p}: missing key {missing[0]!r} (BARN format needs {', '.join(REQUIRED)})"
        )
    return BarnData(
        path=str(p),
        world_id=d["world_id"],
        cylinders_xy=d["cylinders_xy"].astype(float),
        cylinder_offsets=d["cylinder_offsets"],
        cylinder_radius=float(d["cylinder_radius"]),
        optimal_time_s=d["optimal_time_s"].astype(float),
        start_pose=d["start_pose"].astype(float),
        goal_xy=d["goal_xy"].astype(float),
        goal_tolerance=float(d["goal_tolerance"]),
        time_limit_s=float(d["time_limit_s"]),
        grid=d["grid"] if "grid" in d.files else None,
        cell_size=float(d["cell_size"]) if "cell_size" in d.files else 0.15,
        cell_origin_xy=d["cell_origin_xy"] if "cell_origin_xy" in d.files else None,
    )
