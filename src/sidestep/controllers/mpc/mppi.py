"""Model Predictive Path Integral control (Williams, Drews, Goldfain, Rehg & Theodorou 2017,
"Information theoretic MPC for model-based reinforcement learning"), the method of ROS 2
Navigation2's MPPI controller.

Around the nominal input sequence ū = (ū_0 … ū_{T−1}), K sequences are sampled,

    u^k_t = clip(ū_t + ε^k_t),   ε^k_t ~ N(0, Σ),   Σ = diag(σ_v², σ_ω²),

rolled out on the unicycle over T steps of ``model_dt``, and scored

    S^k = Σ_t [ w_g D(x^k_t)/T + w_o U_rep(ρ(x^k_t)) + w_c 1{ρ < c}(1 + (c − ρ)/δ)
                + w_e ‖u^k_t‖² + w_s ‖u^k_t − u^k_{t−1}‖² + γ ū_tᵀ Σ⁻¹ ε^k_t ] + w_T D(x^k_T),

with D the goal cost (the Euclidean distance, or the cost-to-go on the occupancy memory — the
returns marked in the shared rolling costmap, :mod:`sidestep.planning.costmap` — which plays
the part of Navigation2's planner and path critics: Dijkstra over a costmap whose cells cost 1 in
the clear, more within ``inflation_radius`` of the lethal cells, and
``lethal_cost`` where the disc would come within ``clearance`` c of one), U_rep the potential
field of eq. 5 (the potential field's own, :mod:`sidestep.controllers.field.potential`) on ρ,
the distance from the robot's boundary to the nearest remembered range return, and the
collision indicator of a disc that comes within the clearance c (``clearance``) of a return,
one more w_c for every δ (``collision_ramp``) deeper: the margin a real robot's noise and
latency eat into is paid for as a collision, and a steep δ keeps the cheapest rollout from
cutting quickly through it rather than keeping to it. The state
terms depend on x only, so they are tabulated on the memory's grid at every step that adds
returns,

    c(x) = w_g D(x)/T + w_o U_rep(ρ(x)) + w_c 1{ρ < c}(1 + (c − ρ)/δ),   c_T(x) = w_T D(x),

with ρ from a Euclidean distance transform of the occupancy grid: scoring K rollouts of T
steps is one gather of K·T cells, whatever the number of remembered returns. The update is
the softmin (path-integral) average

    w^k = exp(−(S^k − min S)/λ) / Σ_j exp(−(S^j − min S)/λ),   ū ← ū + Σ_k w^k ε^k,

with temperature λ; ū_0 is applied and ū is shifted by one step. Beside the K Gaussian
samples, the sequences of an ancillary controller are weighted by the same softmin (Biased-MPPI,
Trevisan & Alonso-Mora 2024): a follower of the cost-to-go's steepest descent at three speeds,
which proposes what the cloud round ū cannot reach (turning round, slowing into a gap); it is
left out while moving obstacles are tracked, whose motion the static cost-to-go does not know. When
the averaged sequence
would collide while the best sample does not, the best sample becomes the nominal sequence.
When the sequence followed still brings the robot onto a return of the current scan within the
braking distance of its first speed v, d_b = v·dt + v²/(2a) + ``brake_margin`` (a: the robot's
``max_accel``), the plan cannot
stay clear and the robot brakes: v = 0 over the whole sequence, its turn rates kept (a disc
turning on the spot sweeps nothing), and the next samples start from standstill — where every
sample enters the obstacle, their average does too, and it would otherwise be followed.
Everything is vectorised over samples and steps (float32 rollouts, channel-first (2, K, T)
inputs); the noise is the Box–Muller transform of uniforms from a generator seeded by ``seed``.
With numba the saturation, the rollouts, the gather from the cost fields and the rollout terms
are two compiled passes over the samples round numpy's sine and cosine (:mod:`._mppi_jit`, the
``SIDESTEP_KERNELS`` switch; on ``threads`` threads), the same arithmetic to float32 rounding
and the same result on any number of threads.

With a ``time_budget`` (s) the K sequences are sampled, rolled out and scored an eighth at a
time until the next eighth would overrun the budget (the first always is, the ancillary
sequences with it), and the update is the softmin over those scored: an anytime MPPI that
answers within its step's time (``MPPIInfo.evaluated``), as a robot whose compute is charged
(docs/plant.md) needs.

Where the acceleration limits are held (``respect_accel``), every sampled sequence is
rate-limited from the current velocity u_{−1} (the observed one, or the one predicted over the
latency),

    u^k_t ← clip(u^k_{t−1} + clip(u^k_t − u^k_{t−1}, −a Δt_t, a Δt_t)),

a = (v̇_max, ω̇_max) the plant's declared limits by default (where it declares them; the ideal
loop holds none), with ``true`` the tighter of the robot model's ``max_accel``,
``max_angular_accel`` and the plant's (as the dynamic window reads them); Δt_0 the control
period (the first input is the command, reached within one period) and Δt_t = ``model_dt``
after it; ε^k = u^k − ū is the noise so applied. The rollouts
scored are then ones the robot can fly, the softmin average of such sequences is one too (the
constraint set is convex), and so is the command sent, the first of them; the brake decelerates
at a rather than stopping at once.

Under a plant that declares a latency (``latency_compensation``, :mod:`..latency`), the samples
are rolled out from the state the command will act on — the pose and velocity predicted over
the delay from the commands already sent — while the memory and the brake read the scan where
it was taken.

The memory, the cost-to-go and the tabulated cost fields are :mod:`.mppi_memory`, the noise and
the rollouts :mod:`.mppi_sampling`, the scoring :mod:`.mppi_scoring`, the ancillary sequences
:mod:`.mppi_ancillary`, the cost terms :mod:`.mppi_costs`, the moving obstacles
:mod:`.mppi_moving`, the parameters :mod:`.mppi_params`; the update and the braking are here.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...core.errors import ParameterError
from ...perception import KalmanTracker, MovingObstacles, ObstacleTracker
from ...planning.costmap import Costmap
from ..base import Controller, Observation, register
from ..latency import Compensation, accel_limits, held_accel
from .mppi_ancillary import Ancillary
from .mppi_costs import MPPI_COSTS, MPPICost, StateCost
from .mppi_memory import Memory
from .mppi_params import MPPIInfo, MPPIParams
from .mppi_sampling import Sampling
from .mppi_scoring import Scoring


@register
class MPPI(Memory, Ancillary, Sampling, Scoring, Controller):
    """Model predictive path integral control on the unicycle, scored on the range scan."""

    name = "mppi"
    summary = "MPPI (Williams et al. 2017; Navigation2's MPPI controller), sampled rollouts"
    Params = MPPIParams
    shared_costmap: Costmap | None = None  # set before reset to read a costmap shared with others

    @property
    def needs(self) -> frozenset[str]:
        truth = self.params.track_moving and self.params.perception == "ground_truth"
        return frozenset({"scan", "obstacles"} if truth else {"scan"})

    def __init__(self, params: Any = None, **overrides: Any) -> None:
        """The cost terms are made from the ``critics`` parameter (:mod:`.mppi_costs`)."""
        super().__init__(params, **overrides)
        self.critics: list[MPPICost] = [MPPI_COSTS.get(spec)() for spec in self.params.critics]
        names = [c.name for c in self.critics]
        for name in self.params.weights:
            if name not in names:
                raise ParameterError(
                    f"controller {self.name!r}: parameter weights: no cost "
                    f"term {name!r} among the critics ({', '.join(names)})"
                )

    def weight(self, name: str) -> float:
        """The weight of cost term ``name``: its own parameter (``goal_weight``, …), else
        ``weights[name]``, else the term's class ``weight``, else 1."""
        p = self.params
        own = type(p).weight_params.get(name)
        if own:
            return float(getattr(p, own))
        if name in p.weights:
            return float(p.weights[name])
        default = getattr(next((c for c in self.critics if c.name == name), None), "weight", None)
        return 1.0 if default is None else float(default)

    def _terms(self) -> tuple[list[tuple[StateCost, float]], list[tuple[MPPICost, float]]]:
        """The weighed terms tabulated on the grid (state) and those computed on the rollouts."""
        state: list[tuple[StateCost, float]] = []
        rollout: list[tuple[MPPICost, float]] = []
        for c in self.critics:
            if isinstance(c, StateCost):
                state.append((c, self.weight(c.name)))
            else:
                rollout.append((c, self.weight(c.name)))
        return state, rollout

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        """Start a run: the noise generator seeded again, a zero nominal sequence, no memory."""
        super().reset(goal, robot)
        p = self.params
        self.rng = np.random.default_rng(p.seed)
        self.u_nom = np.zeros((p.time_steps, 2))
        self.u_prev = np.zeros(2)  # the last applied (v, ω), for the smoothness term
        self._t = 0.0
        self.costmap = Costmap.for_reader(self.costmap_config(), self.goal, self.shared_costmap)
        self._grid = np.zeros((0, 0), dtype=bool)  # remembered hits, obstacle-distance resolution
        self._origin = np.zeros(2)
        self._dist: np.ndarray | None = None  # distance (m) to the nearest remembered hit
        self._ctg: np.ndarray | None = None  # cost-to-go (m), planning resolution
        self._route_slack = 0.0  # m: the lethal test's easing under a declared pose noise
        self._lattice = None  # the cost-to-go's graph, built on the first (mppi_memory.GridGraph)
        self._D = np.zeros(0)  # the goal cost D per cell
        self._stage_field: np.ndarray | None = None  # the tabulated state costs (None: no term)
        self._terminal_field: np.ndarray | None = None
        self._dirty = True
        self._descent_field, self._descent_of = np.zeros((0, 0)), None  # of this cost-to-go
        self._replans = 0
        self._fallbacks = 0
        self._brakes = 0
        self._evaluated = 0  # sequences scored over the steps computed within a time budget
        self._budgeted = 0
        self._tracker = ObstacleTracker()  # the brake's, to tell moving returns (track_moving off)
        self._refreshed_at = -np.inf
        self.tracker: ObstacleTracker | KalmanTracker | None = None
        if p.track_moving:
            kind = KalmanTracker if p.perception == "kalman" else ObstacleTracker
            self.tracker = kind(min_speed=p.moving_speed)
        self.moving = MovingObstacles(
            np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), np.zeros(0, bool)
        )
        self.compensation = Compensation(p.latency_compensation)
        self.rate = np.full((2, 2), np.inf)  # the inputs' rate limit (respect_accel)

    def stats(self) -> dict[str, float]:
        return {
            "mppi_replans": self._replans,
            "mppi_best_sample_used": self._fallbacks,
            "mppi_brakes": self._brakes,
        } | (  # within a time budget: the mean number of sequences scored per step
            {"mppi_samples_scored": self._evaluated / self._budgeted} if self._budgeted else {}
        )

    def _must_brake(
        self, traj: np.ndarray, hits: np.ndarray, v: float, dt: float, a: float
    ) -> bool:
        """The rollout (states (T+1, ≥2)) brings the robot's disc onto a return of the current
        scan (``hits`` (N, 2), world frame) within the braking distance d_b = v·dt + v²/(2a) +
        ``brake_margin`` of its speed v (a: the robot's ``max_accel``, the plant's where
        tighter): a plan that cannot stay
        clear brakes. The current scan, not the memory, which keeps the trail of a moving
        obstacle, and its static returns only (those of tracked moving obstacles left out:
        stopping in their path does not keep them away); later contacts are left to the next
        replanning, which starts from a state
        where braking is still possible."""
        if not len(hits) or v <= 0:
            return False
        d_b = v * dt + (v * v / (2 * a) if np.isfinite(a) else 0.0) + self.params.brake_margin
        steps = int(np.ceil(d_b / max(v * self.params.model_dt, 1e-9))) + 1
        xy = traj[: steps + 1, :2]
        d = np.hypot(xy[:, None, 0] - hits[None, :, 0], xy[:, None, 1] - hits[None, :, 1])
        return bool(d.min() < self.robot.radius)

    def compute(self, obs: Observation) -> np.ndarray:
        if obs.scan is None:
            raise ValueError("mppi needs a RangeFinder scan")
        t0 = time.perf_counter()
        p = self.params
        d = self.dynamics
        lo = np.array([float(getattr(d, "min_speed", 0.0)), -float(getattr(d, "max_omega", 2.0))])
        hi = np.array([float(getattr(d, "max_speed", 1.0)), float(getattr(d, "max_omega", 2.0))])
        # the rollouts start from the state the command will act on (..latency: predicted over
        # the plant's declared latency; the observation's own in the ideal loop); the memory
        # and the brake read the scan as it was taken
        start = self.compensation.predict(obs, d)
        pose = start.pose
        self.u_prev = np.asarray(start.velocity, dtype=float)[:2]
        held = held_accel(d, obs.plant, p.respect_accel)
        a = np.full(2, np.inf) if held is None else np.array(held)
        self.rate = np.stack([a * obs.dt, a * p.model_dt])  # the first input's, the later ones'
        self._t = obs.t
        self._route_slack = self.route_slack(obs.plant)
        seen = self.compensation.as_scanned(obs)  # the pose the scan was taken from
        self.remember(seen)
        if self._dist is None or self._dirty:
            self._refresh(replan=obs.t - self._refreshed_at >= p.replan_period - 1e-9)

        K = p.samples
        anc = None
        if p.ancillary and not len(self.moving):
            anc = self.ancillary(pose, lo, hi)
        if p.time_budget is None:
            u, eps, S = self.sampled(pose, lo, hi, anc)  # (2, K + A, T), channel first
        else:
            u_nom = self.u_nom.T[:, None, :]  # (2, 1, T)
            u, eps, S = self._within_budget(pose, u_nom, anc, lo, hi, t0, p.time_budget)
            self._evaluated += u.shape[1]
            self._budgeted += 1
        w = np.exp(-(S - S.min()) / p.temperature)
        w /= w.sum()
        self.u_nom = np.clip(self.u_nom + self.weighted_noise(w, eps), lo, hi)
        if held is not None:  # an average of flyable sequences is one: this only rounds
            self.rate_limit(self.u_nom.T[:, None, :], lo, hi)
        best = int(np.argmin(S))
        u_best = u[:, best].T.copy()  # (T, 2)
        best_traj = self.rollout(pose, u_best[None])[0]
        nominal = self.rollout(pose, self.u_nom[None])
        rho_nom = self._clearance(nominal[0, 1:, :2])
        rho_best = self._clearance(best_traj[1:, :2])
        margin = p.clearance  # "would collide": the disc comes within the clearance of a return
        fell_back = bool(np.any(rho_nom < margin) and np.all(rho_best >= margin))
        if fell_back:  # the average of safe samples can be unsafe: take the best sample instead
            self.u_nom = u_best
            nominal = best_traj[None]
            rho_nom = rho_best
            self._fallbacks += 1
        hits = obs.scan.points(seen.pose)
        # the returns of tracked moving obstacles: from this step's tracks where the memory
        # already tracks them (remember), else from the brake's own tracker
        moving = (
            self.moving
            if self.tracker is not None
            else self._tracker.update(obs.scan, seen.pose, obs.t)
        ).moving_hits
        braked = self._must_brake(
            nominal[0],
            hits[~moving] if len(moving) == len(hits) else hits,
            abs(float(self.u_nom[0, 0])),
            obs.dt,
            accel_limits(d, obs.plant)[0],
        )
        if braked:  # the plan enters an obstacle before the robot could stop: stop, turn on
            self.u_nom[:, 0] = 0.0  # the spot as planned, and sample again from standstill
            if held is not None:  # as fast as the limit lets it
                self.rate_limit(self.u_nom.T[:, None, :], lo, hi)
            nominal = self.rollout(pose, self.u_nom[None])
            self._brakes += 1
        u0 = self.u_nom[0].copy()
        sub = slice(None, None, max(K // 50, 1))
        self.info = MPPIInfo(
            predicted=nominal[0],
            best_sample_used=fell_back,
            braked=braked,
            best=best_traj,
            samples=self.rollout(pose, np.moveaxis(u[:, sub], 0, -1)),
            weights_ess=float(1.0 / np.sum(w**2)),
            cost=self.cost_terms(nominal[0], self.u_nom),
            moving=self.moving if self.tracker is not None else None,
            evaluated=u.shape[1],
        )
        self.u_nom = np.vstack([self.u_nom[1:], self.u_nom[-1:]])
        cmd = self.drive(obs, float(u0[0]), float(u0[1]))
        self.compensation.record(obs, cmd)
        return cmd


__all__ = ["MPPI", "MPPIInfo", "MPPIParams"]
