"""MPPI's samples and rollouts (Williams et al. 2017): the Gaussian noise ε ~ N(0, Σ) by the
Box–Muller transform, and the unicycle rolled out over T steps of ``model_dt``, vectorised over
the samples (:class:`~.mppi.MPPI`). With numba (``SIDESTEP_KERNELS``, :mod:`sidestep.core.kernels`)
the float32 rollouts are one compiled pass (:mod:`._mppi_jit`) and the uniforms are made from
the generator's 64-bit outputs (the same numbers); the transform stays numpy's (its vectorised
float32 logarithm, sine and cosine are faster than numba's scalar ones). Where the robot's
acceleration limits are held (``respect_accel``), each sequence is rate-limited from the
current velocity before it is rolled out (:meth:`Sampling.rate_limit`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.kernels import compiled

if TYPE_CHECKING:
    from .mppi_params import MPPIParams


class Sampling:
    """The noise and the rollouts of :class:`~.mppi.MPPI` (a part of it: it reads the
    controller's parameters and its generator ``rng``)."""

    if TYPE_CHECKING:
        params: MPPIParams
        rng: np.random.Generator
        u_nom: np.ndarray
        u_prev: np.ndarray

    # the input's largest change (2 steps, 2 channels): row 0 the first input's from the
    # current velocity, a·dt over the control period; row 1 every later one's, a·model_dt
    # (inf: no limit; :meth:`rate_limit`)
    rate: np.ndarray = np.full((2, 2), np.inf)

    def rate_limit(self, u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """``u`` (2, K, T), in place and returned: each sequence rate-limited from the current
        velocity u_{−1} = ``u_prev``,

            u_t ← clip(u_{t−1} + clip(u_t − u_{t−1}, −r_t, r_t), lo, hi),

        r_0 = ``rate[0]``, r_t = ``rate[1]`` after it, a step at a time over the K samples (the
        compiled pass does the same per sample, :func:`._mppi_jit.sampled_inputs`); a channel
        whose rate is infinite is left as it is."""
        for c in range(2):
            if not np.isfinite(self.rate[1, c]):
                continue
            prev: Any = float(self.u_prev[c])
            if u.shape[1] == 1:  # one sequence (the nominal): the same arithmetic on floats
                r0, r1, a, b = (float(x) for x in (self.rate[0, c], self.rate[1, c], lo[c], hi[c]))
                row = u[c, 0].tolist()
                for t, x in enumerate(row):
                    r = r0 if t == 0 else r1
                    prev = row[t] = min(max(prev + min(max(x - prev, -r), r), a), b)
                u[c, 0] = row
                continue
            for t in range(u.shape[2]):
                r = self.rate[0 if t == 0 else 1, c]
                d = u[c, :, t] - prev
                np.clip(d, -r, r, out=d)
                d = prev + d
                np.clip(d, lo[c], hi[c], out=u[c, :, t])
                prev = u[c, :, t]
        return u

    def rollout(self, pose: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Positions and headings (K, T+1, 3) of the unicycle under inputs u (K, T, 2)."""
        x, y, th = self._positions(pose, u[..., 0], u[..., 1], np.float64)
        z = np.zeros(u.shape[:1] + (1,))
        return np.stack(
            [
                np.concatenate([z + pose[0], x], axis=1),
                np.concatenate([z + pose[1], y], axis=1),
                np.concatenate([z + pose[2], th], axis=1),
            ],
            axis=-1,
        )

    def _positions(
        self, pose: np.ndarray, v: np.ndarray, w: np.ndarray, dtype: Any = np.float32
    ) -> tuple:
        """x_t, y_t, θ_t for t = 1 … T (each (K, T)) under speeds v and turn rates ω (K, T):
        θ_t = θ_0 + Σ_{s<t} ω_s h,  p_t = p_0 + Σ_{s<t} v_s h (cos θ_s, sin θ_s)  (h = ``model_dt``).
        Compiled, the float32 arrays are the workspace's, overwritten at the next call."""
        dt = self.params.model_dt
        jit = compiled("sidestep.controllers.mpc._mppi_jit") if dtype is np.float32 else None
        if jit is not None:
            x, y, th = (self.workspace(n, v.shape, np.float32) for n in ("x", "y", "th"))
            jit.positions(np.asarray(pose, dtype=float), v, w, dt, x, y, th)
            return x, y, th
        wdt = w.astype(dtype) * dtype(dt)
        th = np.cumsum(wdt, axis=1)
        th += dtype(pose[2])
        heading = th - wdt  # θ_{t−1}, the heading of step t
        step = v.astype(dtype) * dtype(dt)
        x = np.cumsum(step * np.cos(heading), axis=1)
        y = np.cumsum(step * np.sin(heading), axis=1)
        x += dtype(pose[0])
        y += dtype(pose[1])
        return x, y, th

    def workspace(self, name: str, shape: tuple[int, ...], dtype: Any = np.float64) -> np.ndarray:
        """A buffer of the controller's own, kept from step to step and overwritten by the next
        use: the K·T arrays of a step are not allocated (and their pages not faulted in) anew."""
        work: dict[str, np.ndarray] = self.__dict__.setdefault("_work", {})
        buf = work.get(name)
        if buf is None or buf.shape != shape or buf.dtype != dtype:
            buf = work[name] = np.empty(shape, dtype=dtype)
        return buf

    def perturbed(self, K: int, T: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """u = clip(ū + ε) (2, K, T), float64, ε from :meth:`noise`; the array is the
        controller's workspace ``"u"``, overwritten at the next step."""
        u = self.workspace("u", (2, K, T))
        np.add(
            self.u_nom.T[:, None, :],
            self._noise(K, T, self.workspace("eps32", (2, K * T), np.float32)),
            out=u,
        )
        for c in range(2):
            np.clip(u[c], lo[c], hi[c], out=u[c])
        return u

    def noise(self, K: int, T: int) -> np.ndarray:
        """ε (2, K, T), ε_c ~ N(0, σ_c²): the Box–Muller transform of the generator's uniforms,
        r = √(−2 ln(1 − a)), (r cos 2πb, r sin 2πb) (float32)."""
        return self._noise(K, T, np.empty((2, K * T), dtype=np.float32))

    def _uniforms(self, out: np.ndarray) -> None:
        """``out`` (float32) ← the generator's next uniforms on [0, 1), as
        ``rng.random(out.shape, dtype=np.float32, out=out)`` draws them; compiled, from the
        64-bit outputs of its PCG64 (:func:`._mppi_jit.uniforms`): the same numbers and the
        generator left in the same state."""
        jit = compiled("sidestep.controllers.mpc._mppi_jit")
        bits = self.rng.bit_generator
        if (
            jit is not None
            and isinstance(bits, np.random.PCG64)
            and out.size % 2 == 0
            and out.flags.c_contiguous
            and not bits.state["has_uint32"]  # no 32-bit half left over from an odd draw
        ):
            jit.uniforms(bits.random_raw(out.size // 2), out.reshape(-1))
        else:
            self.rng.random(out.shape, dtype=np.float32, out=out)

    def _noise(self, K: int, T: int, out: np.ndarray) -> np.ndarray:
        """:meth:`noise` into ``out`` (2, K·T) float32, the intermediate arrays in the
        workspace; the same draws and arithmetic."""
        ab = self.workspace("uniform", (2, K * T), np.float32)
        self._uniforms(ab)
        a, b = ab
        r = self.workspace("radius", (K * T,), np.float32)
        np.negative(a, out=r)
        np.log1p(r, out=r)
        np.multiply(np.float32(-2.0), r, out=r)
        np.sqrt(r, out=r)
        b *= np.float32(2 * np.pi)
        sd = np.asarray(self.params.std, dtype=np.float32)
        trig = self.workspace("trig", (K * T,), np.float32)
        np.cos(b, out=trig)
        np.multiply(r, sd[0], out=out[0])
        out[0] *= trig
        np.sin(b, out=trig)
        np.multiply(r, sd[1], out=out[1])
        out[1] *= trig
        return out.reshape(2, K, T)


__all__ = ["Sampling"]
