"""The layout of the MPC's decision vector for the NLP solvers (:mod:`.ipopt`): the states and
inputs of the N stages interleaved, w = (x_0, u_0, x_1, u_1, …, x_N), and its box bounds."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .mpc_params import MPCParams


class VectorLayout:
    """Packing and unpacking of :class:`~.mpc.MPC`'s decision vector (a part of it: it reads
    the controller's ``params.horizon``)."""

    if TYPE_CHECKING:
        params: MPCParams

    def _pack(self, ocp: Any, xs: np.ndarray, us: np.ndarray) -> np.ndarray:
        """The decision vector (x_0, u_0, x_1, u_1, …, x_N) of states (N+1, 3) and inputs (N, 2)."""
        N = self.params.horizon
        w = np.zeros((N + 1, ocp.n_x + ocp.n_u))
        w[:, : ocp.n_x] = xs[:, : ocp.n_x]
        w[:N, ocp.n_x : ocp.n_x + 2] = us
        return w.ravel()[: ocp.n_w]

    def _unpack(self, ocp: Any, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        N = self.params.horizon
        stages = np.concatenate([w, np.zeros(ocp.n_u)]).reshape(N + 1, ocp.n_x + ocp.n_u)
        xs = stages[:, : ocp.n_x]
        if ocp.n_x == 2:
            xs = np.column_stack([xs, np.zeros(N + 1)])
        return xs.copy(), stages[:N, ocp.n_x : ocp.n_x + 2].copy()

    def _box(self, ocp: Any, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        N = self.params.horizon
        lb = np.full((N + 1, ocp.n_x + ocp.n_u), -np.inf)
        ub = np.full((N + 1, ocp.n_x + ocp.n_u), np.inf)
        lb[:N, ocp.n_x : ocp.n_x + 2], ub[:N, ocp.n_x : ocp.n_x + 2] = lo, hi
        if ocp.n_u == 3:
            lb[:N, ocp.n_x + 2] = 0.0
        return lb.ravel()[: ocp.n_w].copy(), ub.ravel()[: ocp.n_w].copy()


__all__ = ["VectorLayout"]
