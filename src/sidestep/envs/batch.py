"""One simulator step of many single-robot lanes at once (the vector environment's step).

Each lane keeps its own :class:`~sidestep.sim.loop.Simulator` — world, clock, generator, continuous
collision check, the per-step records its episode and metrics are built from — and this module
advances all of them by one ``dt`` the way :meth:`Simulator.step` does, in the same order, with
what costs most batched over the lanes:

    u      = dynamics.clip(command)                         per lane, as the simulator does
    x⁺     = dynamics.step(x, u, dt)                        per lane (the same scalar path)
    c      = clearance(x⁺, true world) − r                  one call, the lanes side by side
    swept  = SweptCheck.contacts(...)                       only for lanes its screen may flag
    status = Simulator._judge(track, c, contact)            the simulator's own outcome rules

The lanes' true worlds are laid side by side along x as their sensed worlds are for the one
ray cast (:mod:`sidestep.envs.vector`): a robot's nearest obstacle is then one of its own
world's, so the batched clearance is the lane's own. A lane whose robot left its band is
checked alone. The outcome of each step is the simulator's own (``Simulator._judge``: the same
stuck rule and stuck reasons); ``tests/test_envs.py`` pins this step to :meth:`Simulator.step`
(the same observations, rewards and ends for the same actions).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..sim.loop import Simulator
from ..world.geometry import Geometry, clearance
from .core import Lane


@dataclass(frozen=True, eq=False)
class Layout:
    """The lanes' worlds side by side along x: lane i moved by ``offsets[i]`` (m) within
    x ∈ ``bands[i]``; ``sensed`` and ``true`` geometries, and the lane of each true circle."""

    sensed: Geometry
    true: Geometry
    offsets: np.ndarray
    bands: np.ndarray
    circle_lane: np.ndarray


def step_lanes(lanes: Sequence[Lane], commands: np.ndarray, running: np.ndarray,
               layout: Layout) -> None:
    """Advance every lane with ``running`` true by one step of its ``dt`` under ``commands``
    (N, n_u). The end clearances come from ``layout.true``: in a world of discs each robot
    against its own lane's; otherwise against all, which is lane i's own where it does not
    exceed the robot's distance to its band's edge (the others are measured alone)."""
    true_world, offsets, bands = layout.true, layout.offsets, layout.bands
    idx = np.flatnonzero(running)
    if not len(idx):
        return
    sims = [lanes[i].sim for i in idx]
    tracks = [sim.tracks[0] for sim in sims]
    dyn = tracks[0].agent.dynamics
    dts = np.array([sim.config.dt for sim in sims])
    x = np.array([tr.x for tr in tracks])
    # the lanes share the robot: its dynamics (they broadcast over lanes) clip and step them all
    u = dyn.clip(np.asarray(commands, dtype=float)[idx])
    if all(tr.agent.dynamics is dyn for tr in tracks) and np.all(dts == dts[0]):
        x1 = dyn.step(x, u, float(dts[0]))
    else:
        x1 = np.array([tr.agent.dynamics.step(tr.x, uk, sim.config.dt)
                       for tr, uk, sim in zip(tracks, u, sims)])
    vw = np.empty((len(idx), 2))
    for k, (sim, tr) in enumerate(zip(sims, tracks)):
        tr.us.append(u[k])
        tr.vw = vw[k] = tr.agent.dynamics.to_unicycle(tr.x, u[k])
        tr.vws.append(tr.vw)
        tr.ct.append(0.0)
        tr.x_before = tr.x
        tr.x = x1[k]
        tr.xs.append(tr.x)
        sim.t = round((sim.k + 1) * sim.config.dt, 12)
        sim.k += 1
    radius = np.array([tr.agent.radius for tr in tracks])
    p = x1[:, :2].copy()
    p[:, 0] += offsets[idx]
    if not len(true_world.segments):  # discs only: each robot against its own lane's
        d = np.full(len(lanes), np.inf)
        c = true_world.circles
        lane = layout.circle_lane
        q = np.zeros((len(lanes), 2))
        q[idx] = p
        np.minimum.at(d, lane, np.hypot(q[lane, 0] - c[:, 0], q[lane, 1] - c[:, 1]) - c[:, 2]
                      - true_world.circle_margin)
        d = d[idx]
    else:
        d = clearance(p, true_world)
        edge = np.minimum(p[:, 0] - bands[idx, 0], bands[idx, 1] - p[:, 0])
        for k in np.flatnonzero(~(d <= edge)):  # the nearest may lie beyond the band: alone
            sim = sims[k]
            d[k] = clearance(x1[k, :2], sim.world.geometry(sim.t, inflated=False))[0]
    c = d - radius
    # SweptCheck.contacts' own first screen (chord, obstacle motion, arc deviation), loosened
    # by 1e-6 m so that rounding never skips a call it would make
    chord = np.hypot(x1[:, 0] - x[:, 0], x1[:, 1] - x[:, 1])
    shift = np.array([sim._sweep.max_shift for sim in sims])
    loop = np.array([sim._sweep.max_loop_speed for sim in sims])
    slack = shift * dts + loop * dts / 2 + 2 * np.abs(vw[:, 0] * vw[:, 1]) * dts**2 / 8
    near = c - chord - slack <= 1e-6
    for k, sim in enumerate(sims):
        _check(sim, tracks[k], float(c[k]), bool(near[k]))


def _check(sim: Simulator, tr: Any, c: float, near: bool) -> None:
    """The end-of-step checks of :meth:`Simulator._check` for a lane's one robot: end
    clearance ``c``; ``near``: the swept check may flag it (else it is not called)."""
    contact = None
    if near:
        cfg = sim.config
        g1 = sim.world.geometry(sim.t, inflated=False)
        t0 = round((sim.k - 1) * cfg.dt, 12)
        contact = sim._sweep.contacts(sim.tracks, [tr], t0, cfg.dt, g1, np.array([c])).get(0)
    sim._judge(tr, c, contact)

__all__ = ["step_lanes"]
