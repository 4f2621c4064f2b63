"""Newton's method for the potential-field MPC by a Riccati recursion, with control limits.

The problem of :mod:`.problem` (formulation "cost", the unicycle) in single shooting: the states
are the rollout x_{k+1} = f(x_k, u_k) of the inputs u_0 … u_{N−1}, which are the only unknowns,
boxed by u_lo ≤ u_k ≤ u_hi. With the previous input carried in the state, z_k = (x_k, u_{k−1}),
the cost is a sum of stage terms ℓ_k(z_k, u_k) (the chord points between x_k and x_{k+1}, the
input and the input-rate terms) and m(z_N).

Newton step (Dunn & Bertsekas 1989, "Efficient dynamic programming implementations of Newton's
method for unconstrained optimal control problems"): with the costate λ_N = m_x,
λ_k = ℓ_x + f_xᵀ λ_{k+1}, the stage Hessian of the Lagrangian H_k = ∇²(ℓ_k + λ_{k+1}ᵀ f) and the
linearisation A_k = ∂z_{k+1}/∂z_k, B_k = ∂z_{k+1}/∂u_k, the exact Newton step of the reduced
problem solves the LQ problem with these data, by the backward recursion (P_N, s_N = m_zz, m_z)

    Q_zz = H_zz + AᵀPA,  Q_uz = H_uz + BᵀPA,  Q_uu = H_uu + BᵀPB,  q_z = ℓ_z + Aᵀs,  q_u = ℓ_u + Bᵀs
    δu_k = k_k + K_k δz_k
    P ← Q_zz + KᵀQ_uuK + KᵀQ_uz + Q_uzᵀK,   s ← q_z + KᵀQ_uu k + Kᵀq_u + Q_uzᵀ k.

The repulsive field makes H indefinite: where Q_uu is not positive definite it is shifted by
(|λ_min| − λ_min + μ) I (its least eigenvalue mirrored), which is the LQ problem with H_uu
shifted at that stage only, so every step is a descent direction (the Levenberg–Marquardt
μ ≥ 0 grows when a line search fails). At a stationary point where a pivot Q_uu is still
indefinite (a saddle point: a symmetric plan into an obstacle) the iteration steps along that
pivot's eigenvector of negative curvature.

Control limits as in control-limited DDP (Tassa, Mansard & Todorov, ICRA 2014): k_k minimises
½δuᵀQ_uuδu + q_uᵀδu over the box u_lo − ū_k ≤ δu ≤ u_hi − ū_k (solved exactly: the interior
point or the best of the four edges), and the rows of K_k of the inputs it clamps are zero. The
forward pass rolls the nonlinear model out with u_k = clip(ū_k + α k_k + K_k (z_k − z̄_k)) and
backtracks on α until the cost falls (Armijo on the predicted decrease α Σ kᵀq_u + ½α² Σ kᵀQ_uu k).
Where the input rate is bounded too (``respect_accel``), the box of u_k is the input box within
±r_k of u_{k−1}, [max(u_lo, u_{k−1} − r_k), min(u_hi, u_{k−1} + r_k)] (u_{−1} the previous
input): around the current plan's u_{k−1} in the backward pass, around the trial's own in the
forward pass, so every iterate holds it; the limit a state-dependent box, held by projection.
It stops when the projected gradient ‖clip(u − ∇_u V) − u‖_∞ is below the tolerance.

Each iteration is two CasADi SX functions generated once per problem shape (:mod:`.ddp_passes`):
the backward pass (rollout, derivatives, Riccati; it also returns the cost terms and the least
clearance of the chord points) and one forward trial, called through CasADi's buffer interface
on arrays bound once, and optionally compiled to C (``jit``, :mod:`.codegen`). Compiled, the
passes call hand-written C for the chord points' terms (:mod:`.ddp_kernels`, disc obstacles;
the same values as the expressions, which the interpreted solver evaluates).
"""

from __future__ import annotations

import math
import threading
import time

import numpy as np

from . import codegen, ddp_kernels, ddp_passes
from .problem import OcpShape, SolveResult

_CACHE: dict[OcpShape, Ddp] = {}
_ALPHAS = tuple(0.5**i for i in range(11))  # 1 … ~1e-3
_SADDLE_STEPS = tuple(0.5**i for i in range(15))  # of half the input range: 1 … ~6e-5
_ACCEPTABLE = 1e-3  # a stalled line search still counts as a solution below this gradient


def get(shape: OcpShape) -> Ddp:
    if shape not in _CACHE:
        _CACHE[shape] = Ddp(shape)
    return _CACHE[shape]


class Ddp:
    """Generated functions of one problem shape and the Newton iteration around them."""

    def __init__(self, shape: OcpShape) -> None:
        if shape.model != "unicycle" or shape.formulation != "cost":
            raise ValueError("solver 'ddp' handles the unicycle with the repulsion as a cost")
        import casadi as ca

        self.shape = shape
        self.n_x, self.n_u = 3, 2
        self.n_w = (shape.horizon + 1) * 3 + shape.horizon * 2
        self._local = threading.local()
        kern, extra = None, None
        if shape.jit and ddp_kernels.applies(shape):  # the chord points' terms in hand-written C
            extra = ddp_kernels.source(shape, ddp_passes.n_par(ca, shape))
            kern = codegen.kernels(ca, extra, ddp_kernels.names(shape))
        self._direction, self._trial = ddp_passes.build(ca, shape, kern)
        if shape.jit:
            funcs = codegen.compiled(ca, [self._direction, self._trial], extra if kern else None)
            if kern is not None and funcs[0] is self._direction:  # not compiled: the expressions
                funcs = list(ddp_passes.build(ca, shape))
            self._direction, self._trial = funcs

    # the decision-vector layout of the IPOPT problem, so that the controller treats both alike
    def x_index(self, k: int) -> slice:
        return slice(5 * k, 5 * k + 3)

    def u_index(self, k: int) -> slice:
        return slice(5 * k + 3, 5 * k + 5)

    def pack(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        N = self.shape.horizon
        w = np.zeros((N + 1, 5))
        w[:, :3] = X.T
        w[:N, 3:] = U.T
        return w.ravel()[: self.n_w]

    # ------------------------------------------------------------------------------ solve
    def _workspace(self) -> _Workspace:
        ws = getattr(self._local, "ws", None)
        if ws is None:
            ws = self._local.ws = _Workspace(self)
        return ws

    def solve(
        self,
        U0: np.ndarray,
        par: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        max_iter: int,
        tol: float,
        deadline: float | None = None,
        rate: np.ndarray | None = None,
    ) -> SolveResult:
        """Projected Newton iterations from the inputs U0 (N, 2) with the parameter vector
        ``par``; the result holds the decision vector (x_0, u_0, …, x_N), the cost, its terms
        and the least clearance ρ of its chord points. Never raises. ``deadline``
        (``time.perf_counter()`` s): no iteration begins after it, and the iterate reached —
        the best, since every accepted step decreases the cost — is returned ("time budget").
        ``rate`` (N, 2): u_k within ±rate_k of u_{k−1} too (u_{−1} the parameters' previous
        input; None: no such bound)."""
        ws = self._workspace()
        U = np.clip(np.asarray(U0, dtype=float), lo, hi)
        if rate is None:
            ws.rate[:] = np.inf
        else:
            ws.rate[:] = np.asarray(rate, dtype=float).ravel()  # (2, N) column-major, as U
            before = par[5:7]  # OcpParameters' u_prev, after x̂ (3) and the goal (2)
            for k, r in enumerate(rate):  # the guess within the bounds
                U[k] = np.clip(U[k], np.maximum(lo, before - r), np.minimum(hi, before + r))
                before = U[k]
        ws.U[:] = U.ravel()
        ws.par[:] = par
        ws.lo[:], ws.hi[:] = lo, hi
        ws.mu[0] = 0.0
        it, status, slow = 0, "max_iter", 0
        while True:
            ws.backward()
            J, pg = ws.J0.item(0), ws.pg.item(0)  # Python floats: the same doubles, less overhead
            if not (math.isfinite(J) and math.isfinite(pg)):
                return SolveResult(
                    False, "non-finite cost or gradient", it, None, np.inf, clearance=np.nan
                )
            if it >= max_iter:
                break
            if deadline is not None and pg > tol and time.perf_counter() >= deadline:
                status = "time budget"
                break
            if pg <= tol:
                if self._leave_saddle(ws, J):
                    it += 1
                    continue
                status = self._stationary(ws)
                break
            it += 1
            decrease = self._line_search(ws, J)
            if decrease is None:  # no step length decreases the cost: convexify more (LM)
                ws.mu[0] = mu = max(10 * ws.mu.item(0), 1e-4 * (1 + abs(J)))
                if mu > 1e6 * (1 + abs(J)):
                    status = "acceptable" if pg <= _ACCEPTABLE else "line search failed"
                    break
            else:
                slow = slow + 1 if decrease < 1e-10 * (1 + abs(J)) else 0
            if slow >= 3:  # three steps in a row too short to matter
                ws.backward()  # the terms and plan of the point reached
                status = "acceptable" if ws.pg.item(0) <= _ACCEPTABLE else "no progress"
                J = ws.J0.item(0)
                break
        U, X = ws.U.reshape(-1, 2), ws.X.reshape(-1, 3)
        if it >= max_iter and pg <= tol:
            status = self._stationary(ws)
        if not (np.isfinite(U).all() and np.isfinite(X).all()):
            return SolveResult(False, "non-finite plan", it, None, np.inf, clearance=np.nan)
        # the terms are those of the plan returned: the last backward pass was at U
        ok = status in ("success", "acceptable", "saddle point", "time budget")
        return SolveResult(
            ok,
            status,
            it,
            self.pack(X.T, U.T),
            float(J),
            terms=ws.terms.tolist(),
            clearance=ws.clearance.item(0),
        )

    @staticmethod
    def _line_search(ws: _Workspace, J: float) -> float | None:
        """Backtrack on α from the last backward pass until the cost falls by Armijo's rule on
        the predicted decrease α Σ kᵀq_u + ½α² Σ kᵀQ_uu k; take that step (and relax μ) and
        return the decrease, or None when no step length lowers the cost."""
        d1, d2 = ws.dJ1.item(0), ws.dJ2.item(0)
        alpha, forward, Jn_out = ws.alpha, ws.forward, ws.Jn
        for a in _ALPHAS:
            alpha[0] = a
            forward()
            Jn = Jn_out.item(0)
            if Jn < J and J - Jn >= -1e-4 * min(a * d1 + a * a * d2, 0.0):
                ws.U[:] = ws.Un
                mu = ws.mu.item(0)
                ws.mu[0] = mu / 10 if mu > 1e-6 else 0.0
                return J - Jn
        return None

    def _stationary(self, ws: _Workspace) -> str:
        """The status of a stationary point: a minimum, or a saddle point where the model has
        negative curvature in the free inputs."""
        return "success" if ws.curv.min() >= self._neg_curv(ws) else "saddle point"

    @staticmethod
    def _neg_curv(ws: _Workspace) -> float:
        return -1e-6 * (1 + abs(ws.J0.item(0)))

    def _leave_saddle(self, ws: _Workspace, J: float) -> bool:
        """At a stationary point with negative curvature (a symmetric plan into an obstacle,
        say), step along the direction of least curvature of the last stage whose Q_uu has a
        negative eigenvalue, the stages after it following the Riccati feedback — unmodified
        after that stage, so that V's curvature along the step is that eigenvalue — with either
        sign, the step halved until the cost falls."""
        neg = np.flatnonzero(ws.curv < self._neg_curv(ws))
        if neg.size == 0:
            return False
        j = int(neg[-1])
        k_saved = ws.k.copy()
        d = ws.dirs[2 * j : 2 * j + 2] * 0.5 * (ws.hi - ws.lo)
        ws.alpha[0] = 1.0
        best, best_u = J, None
        for tau in _SADDLE_STEPS:
            for sign in (1.0, -1.0):
                ws.k[:] = 0.0
                ws.k[2 * j : 2 * j + 2] = sign * tau * d
                ws.forward()
                if ws.Jn[0] < best:
                    best, best_u = ws.Jn[0], ws.Un.copy()
            if best_u is not None:
                break
        ws.k[:] = k_saved
        if best_u is None:
            return False
        ws.U[:] = best_u
        return True


class _Workspace:
    """Arrays bound to the generated functions' inputs and outputs (CasADi's buffer interface,
    no conversion per call); the backward pass writes the k, K, x̄ the forward trial reads.
    One per thread."""

    def __init__(self, ddp: Ddp) -> None:
        s = ddp.shape
        N, n_par = s.horizon, ddp._direction.nnz_in(1)
        z = np.zeros
        self.U, self.par, self.lo, self.hi, self.mu = z(2 * N), z(n_par), z(2), z(2), z(1)
        self.rate = np.full(2 * N, np.inf)  # (2, N) column-major, as U
        self.J0, self.pg, self.k, self.K, self.X = z(1), z(1), z(2 * N), z(10 * N), z(3 * (N + 1))
        self.dJ1, self.dJ2, self.terms, self.curv, self.dirs = z(1), z(1), z(6), z(N), z(2 * N)
        self.clearance = z(1)
        self.alpha, self.Un, self.Jn, self.Xn = z(1), z(2 * N), z(1), z(3 * (N + 1))
        self._fb, self.backward = ddp._direction.buffer()
        for i, a in enumerate((self.U, self.par, self.lo, self.hi, self.mu, self.rate)):
            self._fb.set_arg(i, a.data)
        for i, a in enumerate(
            (
                self.J0,
                self.pg,
                self.k,
                self.K,
                self.X,
                self.dJ1,
                self.dJ2,
                self.terms,
                self.curv,
                self.dirs,
                self.clearance,
            )
        ):
            self._fb.set_res(i, a.data)
        self._tb, self.forward = ddp._trial.buffer()
        for i, a in enumerate(
            (self.U, self.k, self.K, self.X, self.par, self.lo, self.hi, self.alpha, self.rate)
        ):
            self._tb.set_arg(i, a.data)
        for i, a in enumerate((self.Un, self.Jn, self.Xn)):
            self._tb.set_res(i, a.data)
