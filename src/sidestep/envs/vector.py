"""N independent worlds stepped in one batched call: a :class:`gymnasium.vector.VectorEnv`.

Each of the N sub-environments is a lane (:class:`~sidestep.envs.core.Lane`): its own world,
seed, clock and simulator, with exactly the episodes of :class:`~sidestep.envs.NavigateEnv`
made with the same options and seeded alike (``reset(seed=s)`` seeds lane i with s + i, as
:class:`gymnasium.vector.SyncVectorEnv` does). What is batched is what a step spends most on
besides the simulator's own checks: every robot's scan comes from **one** ray cast. The lanes'
sensed worlds are laid side by side along x, lane i moved by its offset o_i, each in a band
that holds its world's extent, its start and goal, and a pad of the sensor's range plus
``SLACK`` m on either side; one :meth:`~sidestep.sensors.range.RangeFinder.measure_batch` casts
every robot's beams from its pose moved by o_i. A robot closer than the sensor's range to
the edge of its band (it wandered over ``SLACK`` m off its world) is cast alone in its own
world, so no beam ever sees another lane. A sensor with noise or dropout is cast lane by lane
from each lane's generator, as the single environment draws it. The observation rows and the
rewards are computed for all lanes at once.

Autoreset (Gymnasium 1.x, ``metadata["autoreset_mode"]``): ``NEXT_STEP`` (the default, as
``SyncVectorEnv``): the step that ends a lane's episode returns its last observation with
``terminated`` or ``truncated``; the next step resets that lane (its action is ignored, its
reward 0, both flags false) and returns the new episode's first observation. ``SAME_STEP``:
the lane is reset in the step that ends it; the returned observation is the new episode's
first, and ``infos["final_obs"]`` and ``infos["final_info"]`` hold the last ones.
"""

from __future__ import annotations

from typing import Any, cast

import gymnasium as gym
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..core.errors import ParameterError
from ..world.geometry import Geometry
from .batch import Layout, step_lanes
from .core import TERMINATED, TRUNCATED, Lane, options_scenario
from .navigate import NavigateEnv
from .spaces import observation_rows, reward

SLACK = 20.0  # m a robot may wander off its world's extent and still be cast with the others


def shifted(g: Geometry, dx: float) -> Geometry:
    """``g`` moved by ``dx`` m along x (every coordinate column of its primitives)."""

    def seg(a: np.ndarray) -> np.ndarray:
        out = a.copy()
        out[:, [0, 2]] += dx
        return out

    def circ(a: np.ndarray) -> np.ndarray:
        out = a.copy()
        out[:, 0] += dx
        return out

    return Geometry(
        segments=seg(g.segments),
        seg_owner=g.seg_owner,
        seg_margin=g.seg_margin,
        circles=circ(g.circles),
        circle_owner=g.circle_owner,
        circle_margin=g.circle_margin,
        ray_segments=seg(g.ray_segments),
        ray_circles=circ(g.ray_circles),
        ray_circle_agent=g.ray_circle_agent,
        circle_agent=g.circle_agent,
        n_owners=g.n_owners,
        is_polygon_owner=g.is_polygon_owner,
    )


class NavigateVectorEnv(VectorEnv):
    """``num_envs`` lanes of :class:`~sidestep.envs.NavigateEnv` (the same keyword options),
    stepped together; ``autoreset_mode`` ``NEXT_STEP`` (default) or ``SAME_STEP``."""

    def __init__(
        self,
        num_envs: int = 8,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ParameterError(f"num_envs: an integer ≥ 1, got {num_envs!r}")
        mode = AutoresetMode(autoreset_mode) if isinstance(autoreset_mode, str) else autoreset_mode
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ParameterError(f"autoreset_mode: NEXT_STEP or SAME_STEP, got {autoreset_mode!r}")
        if render_mode is not None:
            raise ParameterError("NavigateVectorEnv does not render: render one NavigateEnv")
        self.envs = [NavigateEnv(**options) for _ in range(num_envs)]
        self.num_envs = num_envs
        self.metadata = {"render_modes": [], "autoreset_mode": mode}
        self.render_mode = None
        e = self.envs[0]
        self.robot = e.robot
        self.single_observation_space, self.single_action_space = (
            e.observation_space,
            e.action_space,
        )
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self._ended = np.zeros(num_envs, dtype=bool)
        self._merged: tuple[Any, ...] | None = None

    @property
    def lanes(self) -> list[Lane]:
        return [e.lane for e in self.envs]  # type: ignore[misc]

    # ---------------------------------------------------------------------------- resets
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is None or isinstance(seed, int):
            seeds = [None if seed is None else seed + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ParameterError(f"reset: {len(seeds)} seeds for {self.num_envs} environments")
        options_scenario(options)
        if seed is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        infos: dict[str, Any] = {}
        for i, (_env, s) in enumerate(zip(self.envs, seeds)):
            info = self._reset_lane(i, s, options)
            infos = self._add_info(infos, info, i)
        self._ended[:] = False
        return self._observe(), infos

    def _reset_lane(
        self, i: int, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> dict[str, Any]:
        """Reset lane i without sensing (the batched cast follows)."""
        env = self.envs[i]
        gym.Env.reset(env, seed=seed)
        return env._start(seed, options)

    # ---------------------------------------------------------------------------- steps
    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.asarray(actions, dtype=float).reshape(self.num_envs, -1)
        n = self.num_envs
        restart = (
            self._ended.copy()
            if self.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
            else np.zeros(n, dtype=bool)
        )
        started = {i: self._reset_lane(i) for i in np.flatnonzero(restart).tolist()}
        commands = self.robot.command(a)
        if not np.all(np.isfinite(commands)):
            raise ValueError("actions must be finite")
        lanes = self.lanes
        ran = ~restart
        before = np.array([lane.distance[0] for lane in lanes])
        step_lanes(lanes, commands, ran, self._layout(end_of_step=True))
        tracks = [lane.sim.tracks[0] for lane in lanes]
        x = np.array([tr.x for tr in tracks])
        goal = np.array([tr.agent.goal for tr in tracks])
        d = np.hypot(goal[:, 0] - x[:, 0], goal[:, 1] - x[:, 1])
        for lane, dk in zip(lanes, d):
            lane.distance = dk[None]
        progress = np.where(ran, before - d, 0.0)
        status = np.array([tr.status for tr in tracks], dtype=object)
        reasons = np.array([tr.reason for tr in tracks], dtype=object)
        terminated = np.array([s in TERMINATED for s in status]) & ran
        truncated = np.array([s in TRUNCATED for s in status]) & ran
        dt = np.array([lane.sim.config.dt for lane in lanes])
        w = self.envs[0].weights
        rewards = reward(w, progress, list(status), ran, 0.0) - np.where(ran, w.time * dt, 0.0)
        ended = terminated | truncated
        # the infos SyncVectorEnv gathers: each lane's step info, or its reset info where the
        # lane was reset (the step info then moves to final_info in SAME_STEP mode)
        infos: dict[str, Any] = {
            "status": status,
            "_status": np.ones(n, dtype=bool),
            "reason": reasons,
            "_reason": np.ones(n, dtype=bool),
        }
        metrics = {int(i): lanes[i].metrics()[0] for i in np.flatnonzero(ended)}
        if self.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP and ended.any():
            final_obs = self._observe()
            infos["final_obs"] = np.array(
                [final_obs[i] if e else None for i, e in enumerate(ended)], dtype=object
            )
            infos["_final_obs"] = ended.copy()
            final_info: dict[str, Any] = {}
            for i, m in metrics.items():
                final_info = self._add_info(
                    final_info, {"status": status[i], "reason": reasons[i], "metrics": m}, i
                )
                started[i] = self._reset_lane(i)
            infos["final_info"], infos["_final_info"] = final_info, ended.copy()
            self._ended[:] = False
        else:
            for i, m in metrics.items():
                infos = self._add_info(infos, {"metrics": m}, i)
            self._ended = ended
        for i, info in started.items():
            infos = self._add_info(infos, info, i)
        return self._observe(), rewards, terminated, truncated, infos

    # ---------------------------------------------------------------------------- sensing
    def _observe(self) -> np.ndarray:
        self._sense()
        lanes = self.lanes
        tracks = [lane.sim.tracks[0] for lane in lanes]
        ranges = np.vstack([cast(np.ndarray, lane.last_scan) for lane in lanes])  # _sense made them
        poses = np.array([tr.x for tr in tracks])
        goals = np.array([tr.agent.goal for tr in tracks])
        vw = np.array([tr.vw for tr in tracks])
        return observation_rows(
            ranges,
            self.robot.sensor.max_range,
            poses,
            goals,
            vw,
            self.robot.scales,
            self.envs[0].scale.goal_range,
        )

    def _sense(self) -> None:
        """Every lane's scan: one cast over the lanes side by side (see the module)."""
        lanes = self.lanes
        sensor = self.robot.sensor
        if sensor.noise_std > 0 or sensor.dropout > 0:
            for lane in lanes:
                lane.sense()
            return
        layout = self._layout()
        geometry, offsets, bands = layout.sensed, layout.offsets, layout.bands
        poses = np.array([lane.sim.tracks[0].x for lane in lanes])
        x = poses[:, 0] + offsets
        R = sensor.max_range
        inside = (x - R >= bands[:, 0]) & (x + R <= bands[:, 1])
        poses[:, 0] = x
        scans = sensor.measure_batch(geometry, poses[inside], None, None)
        for lane, scan in zip((lane for lane, ok in zip(lanes, inside) if ok), scans):
            lane.last_scans, lane.last_scan = [scan], scan.ranges[None]
        for lane, ok in zip(lanes, inside):
            if not ok:
                lane.sense()

    def _layout(self, end_of_step: bool = False) -> Layout:
        """The lanes' worlds side by side at each lane's time (``end_of_step``: one ``dt`` on,
        for the checks that follow a step)."""
        lanes = self.lanes
        key = (tuple(lane.serial for lane in lanes), end_of_step)
        moving = any(lane.moving for lane in lanes)
        if self._merged is not None and self._merged[0][0] == key[0] and not moving:
            return self._merged[1]
        pad = self.robot.sensor.max_range + SLACK
        n = len(lanes)
        sensed, true, offsets, bands = [], [], np.zeros(n), np.zeros((n, 2))
        edge = 0.0
        for i, lane in enumerate(lanes):
            if lane.span is None:
                x0, _, x1, _ = lane.world.extent()
                xs = [x0, x1, *lane.goals[:, 0], *lane.poses()[:, 0]]
                lane.span = (min(xs), max(xs))
            lo, hi = lane.span[0] - pad, lane.span[1] + pad
            offsets[i] = edge - lo
            bands[i] = (edge, edge + hi - lo)
            edge += hi - lo
            t = round((lane.sim.k + 1) * lane.sim.config.dt, 12) if end_of_step else lane.t
            cached = lane.shifted
            if lane.moving or cached is None or cached[0] != offsets[i]:
                cached = lane.shifted = (
                    offsets[i],
                    shifted(lane.world.geometry(t, inflated=True), offsets[i]),
                    shifted(lane.world.geometry(t, inflated=False), offsets[i]),
                )
            sensed.append(cached[1])
            true.append(cached[2])
        # which lane each true circle belongs to: clearances in disc worlds lane by lane
        circle_lane = np.repeat(np.arange(n), [len(g.circles) for g in true])
        out = Layout(Geometry.concat(sensed), Geometry.concat(true), offsets, bands, circle_lane)
        self._merged = (key, out)
        return out

    def close_extras(self, **kwargs: Any) -> None:
        for e in self.envs:
            e.close()


__all__ = ["SLACK", "NavigateVectorEnv", "shifted"]
