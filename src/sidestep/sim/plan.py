"""What one step of the running agents senses and computes: the plan, kept while the same
agents run.

- the proximity sensors read one by one;
- the range finders with the same settings, cast together in one call over agents and beams;
- the batches: agents whose controllers share a class with a vectorised law, its parameters,
  a unicycle and the scan of one range finder (:meth:`Controller.batch_key
  <sidestep.controllers.base.Controller.batch_key>`, ``SimConfig.batch``), computed by one
  :meth:`~sidestep.controllers.base.Controller.compute_batch` call;
- the tracks computed alone, in the agents' order.

A sensor nobody reads is not simulated (a range finder's scans are kept for plots where
``SimConfig.record_scans`` asks for them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..sensors.base import SensorModel
from ..sensors.range import RangeFinder
from .agent import Agent, Track
from .config import SimConfig


class Batch:
    """Running tracks whose controllers :meth:`Controller.compute_batch` computes together:
    one class, its parameters and dynamics, and the scan of one range finder (``scan_key``).
    ``cast``: its range finder's cast among the plan's; ``rows``: the batch's rows of that
    cast (None: all of them, in order)."""

    def __init__(self, tracks: list[Track], scan_key: str | None) -> None:
        self.tracks = tracks
        self.controllers = [tr.agent.controller for tr in tracks]
        self.cls = type(self.controllers[0])
        self.dynamics = tracks[0].agent.dynamics
        self.scan_key = scan_key
        self.sensor = None if scan_key is None else tracks[0].agent.sensors[scan_key]
        self.cast = -1
        self.rows: np.ndarray | None = None
        self.index = np.array([tr.index for tr in tracks], dtype=np.int64)


@dataclass
class Cast:
    """One range finder cast over the tracks that carry it as ``key``: their indices ``ids``
    and, for each, whether its scan object is left unmade (``lazy``: a batch reads its row)."""

    key: str
    sensor: RangeFinder
    tracks: list[Track]
    ids: np.ndarray
    lazy: list[bool]
    rows: dict[int, int]  # each track's row of the cast (by its index)


@dataclass
class Plan:
    """What a step of the running agents ``key`` (their indices) senses and computes."""

    key: tuple[int, ...]
    batches: list[Batch]
    singles: list[Track]
    proximity: list[tuple[Track, str, SensorModel]]  # every other sensor, read one by one
    casts: list[Cast]


def plain(s: RangeFinder) -> bool:
    """Whether a range finder's scans are its cast (:meth:`RangeFinder.cast_batch`): a subclass
    that overrides ``measure_batch`` (one that rounds them as a LaserScan sends them) is asked
    for its scans instead, and its agents are computed alone."""
    return type(s).measure_batch is RangeFinder.measure_batch


def scan_key(agent: Agent) -> str | None:
    """The sensor whose scan the agent's controller reads (``scan``, else the one range
    finder, as :func:`~sidestep.controllers.observation.observe` picks it); None where that is
    not one range finder."""
    s = agent.sensors.get("scan")
    if s is not None:
        return "scan" if isinstance(s, RangeFinder) else None
    keys = [k for k, s in agent.sensors.items() if isinstance(s, RangeFinder)]
    return keys[0] if len(keys) == 1 else None


def batch_key(tr: Track) -> tuple | None:
    """What agents computed together share (Controller.batch_key, the scan's sensor); None:
    computed alone (no vectorised law, a reading beside the scan, several range finders
    without one named ``scan``, a range finder with its own ``measure_batch``, a controller
    whose robot is not the agent's)."""
    a = tr.agent
    c = a.controller
    if c.robot.dynamics is not a.dynamics or c.robot.radius != a.radius:
        return None
    k = type(c).batch_key(c)
    needs = c.needs
    if k is None or not needs <= {"scan"}:
        return None
    key = scan_key(a) if "scan" in needs else None
    sensor = None if key is None else a.sensors[key]  # a range finder (scan_key)
    if "scan" in needs and not (isinstance(sensor, RangeFinder) and plain(sensor)):
        return None
    return (*k, key, sensor)


def make_plan(active: list[Track], config: SimConfig) -> Plan:
    """The plan of a step of ``active`` (see the module)."""
    groups: dict[tuple, list[Track]] = {}
    singles = []
    for tr in active:
        k = batch_key(tr) if config.batch else None
        if k is None:
            singles.append(tr)
        else:
            groups.setdefault(k, []).append(tr)
    batches = []
    for k, trs in groups.items():
        if len(trs) < 2:
            singles.extend(trs)
        else:
            batches.append(Batch(trs, k[-2]))
    singles.sort(key=lambda tr: tr.index)
    lazy = (
        set()
        if config.record_scans
        else {(tr.index, b.scan_key) for b in batches if b.scan_key is not None for tr in b.tracks}
    )
    rf: dict[tuple[str, RangeFinder], list[Track]] = {}
    proximity = []
    for tr in active:
        needs = tr.agent.controller.needs
        for skey, s in tr.agent.sensors.items():
            kind = "scan" if isinstance(s, RangeFinder) else "proximity"
            if kind not in needs and not (kind == "scan" and config.record_scans):
                continue
            if isinstance(s, RangeFinder):
                rf.setdefault((skey, s), []).append(tr)
            else:
                proximity.append((tr, skey, s))
    casts = [
        Cast(
            skey,
            s,
            trs,
            np.array([tr.index for tr in trs], dtype=np.int64),
            [(tr.index, skey) in lazy for tr in trs],
            {tr.index: k for k, tr in enumerate(trs)},
        )
        for (skey, s), trs in rf.items()
    ]
    where: dict[tuple[str, object], int] = {sk: i for i, sk in enumerate(rf)}
    for b in batches:
        if b.scan_key is not None:
            b.cast = where[b.scan_key, b.sensor]
            row = casts[b.cast].rows
            r = [row[tr.index] for tr in b.tracks]
            b.rows = None if r == list(range(len(row))) else np.array(r)
    return Plan(tuple(tr.index for tr in active), batches, singles, proximity, casts)


__all__ = ["Batch", "Cast", "Plan", "batch_key", "make_plan", "plain", "scan_key"]
