"""MPPI among moving obstacles: what its occupancy memory forgets and what it predicts.

MPPI remembers every range return (:mod:`.mppi_memory`), which suits a static world; a robot
or person walking past would leave a trail of remembered hits that the rollouts then avoid for
ever. Two things keep the memory to what is there now:

- **Free-space clearing** (as Navigation2's costmap clears along each ray), done by the shared
  costmap (:func:`sidestep.planning.costmap.free_cells`, re-exported here): a remembered cell
  that a beam of the current scan passes through, short of its return by two cells, is free
  again; cells within ``protect`` of a current return are kept, so a beam grazing a wall does not
  thin it. The test runs over the remembered cells (each against the beams inside the angular
  interval it subtends), not along the beams.
- **Moving obstacles are predicted, not remembered**: the discs tracked in the scans
  (:mod:`sidestep.perception`; circle fits and least-squares velocities, Seder & Petrović 2007)
  move at constant velocity over the rollout, c_j(t) = c_j + u_j t, and every rollout step pays
  the same obstacle and collision terms on its clearance from them,
  ρ_j(x_t) = ‖p_t − c_j(t)‖ − ρ_j − r − m_0 − κ σ_j(t); their returns are left out of the
  memory. σ_j(t) is the standard deviation of the predicted centre, growing with t: the
  covariance of a Kalman filter's estimate propagated (:class:`sidestep.perception.KalmanTracker`)
  and a velocity off by the fraction α of the speed (a turn the model does not know),
  σ_j² = tr Σ_j(t)/2 + (α |u_j| t)²; a disc grown by κ σ is the chance constraint of Du Toit
  & Burdick ("Robot motion planning in dynamic, uncertain environments", IEEE T-RO 2012) on an
  isotropic Gaussian: contact beyond κ standard deviations only. m_0 is a fixed margin.
"""

from __future__ import annotations

import numpy as np

from ...perception import MovingObstacles
from ...planning.costmap import free_cells
from ..field.potential import repulsive_potential


def moving_cost(
    x: np.ndarray,
    y: np.ndarray,
    dt: float,
    moving: MovingObstacles,
    radius: float,
    k_rep: float,
    rho_0: float,
    w_o: float,
    w_c: float,
    kappa: float = 0.0,
    margin: float = 0.0,
    speed_std: float = 0.0,
    clearance: float = 0.0,
    ramp: float = 0.05,
) -> np.ndarray:
    """Σ_t Σ_j [w_o U_rep(ρ_j(x_t)) + w_c 1{ρ_j < c}(1 + (c − ρ_j)/δ)] of every rollout, from its
    positions ``x``, ``y`` (K, T) at t = dt, 2dt, … against the predicted discs (K,), each
    grown by m_0 + κ σ_j(t) (``margin``, ``kappa``; σ_j the predicted centre's standard
    deviation, :meth:`MovingObstacles.spread` with α = ``speed_std``); c = ``clearance``, the
    margin the static collision term keeps too, δ = ``ramp`` (its ``collision_ramp``)."""
    K, T = x.shape
    out = np.zeros(K)
    if not len(moving):
        return out
    ts = (np.arange(T) + 1) * dt
    grow = margin + (kappa * moving.spread(ts, speed_std) if kappa > 0 else np.zeros((1, T)))
    grow = np.broadcast_to(grow, (len(moving), T))
    for c, u, rho, g in zip(moving.centre, moving.velocity, moving.radius, grow):
        cx = (c[0] + u[0] * ts).astype(np.float32)
        cy = (c[1] + u[1] * ts).astype(np.float32)
        reach = (rho + radius + g).astype(np.float32)
        r = np.hypot(x - cx[None], y - cy[None]) - reach[None]
        cost = w_o * repulsive_potential(r, k_rep, rho_0)
        rc = r - clearance
        cost += w_c * np.where(rc < 0, 1.0 - rc / ramp, 0.0)
        out += cost.sum(axis=1, dtype=np.float64)
    return out


__all__ = ["free_cells", "moving_cost"]
