"""MPPI's scoring (Williams et al. 2017; :class:`~.mppi.MPPI`): the K sampled sequences
rolled out and scored,

    S^k = Σ_t [c(x^k_t) + w_e ‖u^k_t‖² + w_s ‖u^k_t − u^k_{t−1}‖² + γ ū_tᵀ Σ⁻¹ ε^k_t] + c_T(x^k_T)
          (+ the terms computed on the rollouts, ``moving`` and a user's),

with c and c_T the tabulated state costs (:mod:`.mppi_memory`), and the path-integral update's
weighted noise Σ_k w^k ε^k. :meth:`Scoring.sampled` is a step's: numpy's noise (Box–Muller,
:mod:`.mppi_sampling`), then either the numpy path (saturation, the rollouts, one gather from
the cost fields, each rollout term on the (2, K, T) arrays) or, with numba (``SIDESTEP_KERNELS``),
one compiled pass per sample over its T steps that does all of it for the terms above, the
samples split over the cores (:func:`._mppi_jit.sampled_scores`); the same inputs and noise
bit for bit and the same S to float32 rounding of the rollouts
(``tests/controllers/mpc/test_mppi_kernels.py``). Within a ``time_budget``,
:meth:`Scoring._within_budget` scores an eighth of K at a time."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.kernels import compiled
from .mppi_costs import ControlCost, EffortCost, RolloutContext, SmoothCost

if TYPE_CHECKING:
    from ...perception import MovingObstacles
    from ...robot.dynamics import RobotModel
    from .mppi_costs import MPPICost, StateCost
    from .mppi_params import MPPIParams

JIT = "sidestep.controllers.mpc._mppi_jit"


def _at(
    px: np.ndarray, py: np.ndarray, value: np.ndarray, f: Callable[..., np.ndarray]
) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """``f`` with its value at the points (px, py) known: those points are not looked up again."""
    return lambda a, b: value if a is px and b is py else f(a, b)


class Scoring:
    """The scoring of :class:`~.mppi.MPPI` (a part of it: it reads the controller's
    parameters, cost terms, cost fields, noise and rollouts)."""

    if TYPE_CHECKING:
        params: MPPIParams
        robot: RobotModel
        critics: list[MPPICost]
        moving: MovingObstacles
        u_nom: np.ndarray
        u_prev: np.ndarray
        _D: np.ndarray
        _grid: np.ndarray
        _origin: np.ndarray
        _stage_field: np.ndarray | None
        _terminal_field: np.ndarray | None

        def weight(self, name: str) -> float: ...
        def _terms(
            self,
        ) -> tuple[list[tuple[StateCost, float]], list[tuple[MPPICost, float]]]: ...
        def _cells(self, x: np.ndarray, y: np.ndarray) -> np.ndarray: ...
        def _clearance(self, xy: np.ndarray) -> np.ndarray: ...
        def _positions(
            self, pose: np.ndarray, v: np.ndarray, w: np.ndarray, dtype: Any = np.float32
        ) -> tuple: ...
        def workspace(
            self, name: str, shape: tuple[int, ...], dtype: Any = np.float64
        ) -> np.ndarray: ...
        def perturbed(self, K: int, T: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray: ...
        def rate_limit(self, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray: ...

        rate: np.ndarray

        def noise(self, K: int, T: int) -> np.ndarray: ...
        def _noise(self, K: int, T: int, out: np.ndarray) -> np.ndarray: ...

    def sampled(
        self, pose: np.ndarray, lo: np.ndarray, hi: np.ndarray, anc: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The step's K sequences u = clip(ū + ε) within [lo, hi] (and the ancillary ones
        ``anc`` (2, A, T), clipped, after them), rate-limited where ``rate`` is finite
        (:meth:`~.mppi_sampling.Sampling.rate_limit`), rolled out from ``pose`` and scored: u, the
        noise actually applied ε = u − ū (both (2, K + A, T), the controller's workspace,
        overwritten at the next step) and S (K + A,)."""
        p = self.params
        K, T = p.samples, p.time_steps
        jit = compiled(JIT)
        if jit is None:
            return self._sampled_numpy(pose, lo, hi, anc)
        noise = self._noise(K, T, self.workspace("eps32", (2, K * T), np.float32))
        extra = np.zeros((2, 0, T)) if anc is None else np.ascontiguousarray(anc, dtype=float)
        n = K + extra.shape[1]
        u, eps = self.workspace("u", (2, n, T)), self.workspace("eps", (2, n, T))
        f32 = [self.workspace(name, (n, T), np.float32) for name in ("x", "y", "th", "ds")]
        x, y, heading, step = f32
        parts, S = self.workspace("parts", (3, n)), self.workspace("S", (n,))
        u_nom = np.ascontiguousarray(self.u_nom, dtype=float)
        rows = {EffortCost: jit.EFFORT, SmoothCost: jit.SMOOTH, ControlCost: jit.CONTROL}
        order, weights, rest = [], [], []
        ctrl = np.zeros((2, T))
        for c, w in self._terms()[1]:
            row = rows.get(type(c))
            if row is None:
                rest.append((c, w))
                continue
            order.append(row)
            weights.append(1.0 if row == jit.CONTROL else w)
            if row == jit.CONTROL:  # as ControlCost.cost: γ Σ⁻¹ū_t, the weight inside
                sig_inv = 1.0 / np.square(np.asarray(p.std, dtype=float))
                ctrl = np.ascontiguousarray(w * u_nom.T * sig_inv[:, None])
        inputs, scored, _ = jit.passes(p.threads)
        before = jit.set_threads(p.threads)
        pose = np.asarray(pose, dtype=float)
        inputs(
            u_nom, noise, extra, np.asarray(lo, dtype=float), np.asarray(hi, dtype=float),
            p.model_dt, float(pose[2]), np.asarray(self.u_prev, dtype=float), ctrl,
            np.ascontiguousarray(self.rate, dtype=float), u, eps, heading, step, parts,
        )  # fmt: skip
        # the headings' sine and cosine by numpy's vectorised functions (the numpy path's own)
        cos, sin = x, y  # the positions overwrite them, element by element after reading
        np.cos(heading, out=cos)
        np.sin(heading, out=sin)
        none = np.zeros(0, dtype=np.float32)
        stage, terminal = self._stage_field, self._terminal_field
        nx, ny = self._grid.shape
        scored(
            step, cos, sin, float(pose[0]), float(pose[1]),
            float(self._origin[0]), float(self._origin[1]), 1.0 / p.resolution, nx, ny,
            none if stage is None else stage, none if terminal is None else terminal,
            np.array(order, dtype=np.int64), np.array(weights, dtype=float), parts, x, y, S,
        )  # fmt: skip
        jit.set_threads(before)
        if rest:
            ctx = self._context(x, y, u, eps)
            for c, w in rest:
                S += c.cost(ctx, w)
        return u, eps, S

    def _sampled_numpy(
        self, pose: np.ndarray, lo: np.ndarray, hi: np.ndarray, anc: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`sampled` on numpy's arrays, a pass per operation (the reference)."""
        p = self.params
        u_nom = self.u_nom.T[:, None, :]  # (2, 1, T)
        u = self.perturbed(p.samples, p.time_steps, lo, hi)  # clip(ū + ε), channel first
        if anc is not None:
            extra = anc.astype(u.dtype)
            for c in range(2):
                np.clip(extra[c], lo[c], hi[c], out=extra[c])
            u = np.concatenate([u, extra], axis=1)
        self.rate_limit(u, lo, hi)
        # the noise actually applied, after saturation and the rate limit
        eps = np.subtract(u, u_nom, out=self.workspace("eps", u.shape))
        x, y, _ = self._positions(pose, u[0], u[1])
        return u, eps, self._scores(x, y, u, eps)[0]

    def weighted_noise(self, w: np.ndarray, eps: np.ndarray) -> np.ndarray:
        """Σ_k w^k ε^k_t (T, 2) of the weights w (K,) and the noise ε (2, K, T)."""
        jit = compiled(JIT)
        if jit is None or eps.dtype != np.float64 or not eps.flags.c_contiguous:
            return np.einsum("k,ckt->tc", w, eps)
        out = np.empty((eps.shape[2], 2))
        average = jit.passes(self.params.threads)[2]
        before = jit.set_threads(self.params.threads)
        average(np.ascontiguousarray(w, dtype=float), eps, out)
        jit.set_threads(before)
        return out

    def scores(
        self, traj: np.ndarray, u: np.ndarray, eps: np.ndarray
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """S^k of every rollout (K,) from its states (K, T+1, ≥2), inputs and noise (K, T, 2),
        and its terms: the state costs sampled from the cost fields, effort, smoothness, control."""
        return self._scores(
            traj[:, 1:, 0], traj[:, 1:, 1], np.moveaxis(u, -1, 0), np.moveaxis(eps, -1, 0)
        )

    def _context(
        self, x: np.ndarray, y: np.ndarray, u: np.ndarray, eps: np.ndarray
    ) -> RolloutContext:
        return RolloutContext(
            x,
            y,
            u,
            eps,
            self.u_prev,
            self.u_nom,
            self.params,
            self.robot.radius,
            self.moving,
            goal_cost_at=lambda px, py: self._D.ravel()[self._cells(px, py)],
            clearance_at=lambda px, py: self._clearance(np.stack([px, py], axis=-1)),
        )

    def _scores(self, x: np.ndarray, y: np.ndarray, u: np.ndarray, eps: np.ndarray) -> tuple:
        """The same from positions (K, T) and channel-first inputs and noise (2, K, T): the
        tabulated state terms by one gather ("state", "terminal"), then every other term."""
        terms: dict[str, np.ndarray] = {}
        stage, terminal = self._stage_field, self._terminal_field
        jit = compiled(JIT)
        if jit is not None and x.dtype == np.float32 and y.dtype == np.float32:
            s_sum, t_end = np.zeros(len(x)), np.zeros(len(x))
            none = np.zeros(0, dtype=np.float32)
            nx, ny = self._grid.shape
            jit.field_sums(
                x, y, float(self._origin[0]), float(self._origin[1]),
                1.0 / self.params.resolution, nx, ny,
                none if stage is None else stage, none if terminal is None else terminal,
                s_sum, t_end,
            )  # fmt: skip
            if stage is not None:
                terms["state"] = s_sum
            if terminal is not None:
                terms["terminal"] = t_end
        elif stage is not None or terminal is not None:
            cells = self._cells(x, y)
            if stage is not None:
                terms["state"] = stage.take(cells).sum(axis=1, dtype=np.float64)
            if terminal is not None:
                terms["terminal"] = terminal.take(cells[:, -1]).astype(np.float64)
        rollout = self._terms()[1]
        if rollout:
            ctx = self._context(x, y, u, eps)
            for c, w in rollout:
                terms[c.name] = c.cost(ctx, w)
        S = sum(terms.values()) if terms else np.zeros(len(x))
        return S, terms

    def _within_budget(
        self,
        pose: np.ndarray,
        u_nom: np.ndarray,
        anc: np.ndarray | None,
        lo: np.ndarray,
        hi: np.ndarray,
        t0: float,
        budget: float,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The sequences round ``u_nom`` (2, 1, T) sampled, rolled out and scored an eighth of
        K at a time (the ancillary ones ``anc`` with the first) while the compute begun at
        ``t0`` (perf_counter s) has time for the next within ``budget`` s, its time taken as
        the last one's: the inputs and noise (2, k, T) of those scored and their S (k,)."""
        p = self.params
        chunk = max(-(-p.samples // 8), 1)
        us: list[np.ndarray] = []
        es: list[np.ndarray] = []
        ss: list[np.ndarray] = []
        k = 0
        while k < p.samples:
            ts = time.perf_counter()
            u = u_nom + self.noise(min(chunk, p.samples - k), p.time_steps)
            k += u.shape[1]
            if anc is not None and not us:
                u = np.concatenate([anc.astype(u.dtype), u], axis=1)
            for c in range(2):
                np.clip(u[c], lo[c], hi[c], out=u[c])
            self.rate_limit(u, lo, hi)
            eps = u - u_nom
            x, y, _ = self._positions(pose, u[0], u[1])
            us.append(u)
            es.append(eps)
            ss.append(self._scores(x, y, u, eps)[0])
            now = time.perf_counter()
            if now - t0 + (now - ts) > budget:
                break
        return np.concatenate(us, axis=1), np.concatenate(es, axis=1), np.concatenate(ss)

    def cost_terms(self, traj: np.ndarray, u: np.ndarray) -> dict[str, float]:
        """The cost of one rollout (T+1, 3) under inputs u (T, 2) by term, each term at the
        rollout's points (the state terms read D and ρ directly, looked up once for all of
        them; for ``info``)."""
        px, py = traj[None, 1:, 0], traj[None, 1:, 1]
        D = self._D.ravel()[self._cells(px, py)]
        rho = self._clearance(traj[None, 1:, :2])
        ctx = self._context(px, py, u.T[:, None, :], np.zeros((2, 1, len(u))))
        ctx = dataclasses.replace(
            ctx,
            goal_cost_at=_at(px, py, D, ctx.goal_cost_at),
            clearance_at=_at(px, py, rho, ctx.clearance_at),
        )
        return {c.name: float(c.cost(ctx, self.weight(c.name))[0]) for c in self.critics}


__all__ = ["Scoring"]
