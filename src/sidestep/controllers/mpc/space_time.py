"""``spacetime``: a receding-horizon space-time planner among moving obstacles.

At every control step the robot searches the unicycle's motion primitives over a horizon of H
s from its current pose against the moving discs predicted ahead and the static returns it
remembers, and applies the first primitive's command (:mod:`.space_time_search`: the lattice of
the oracle's hybrid A* in space-time, time-expanded as in Phillips & Likhachev's SIPP, ICRA
2011; each disc predicted on the arc of its heading rate, CTRV after Schubert, Richter &
Wanielik, FUSION 2008, and grown with the look-ahead, a velocity obstacle for an uncertain
velocity after Fiorini & Shiller, IJRR 1998: :mod:`.space_time_discs`). What it knows is MPPI's (:class:`~.mppi.MPPI`,
whose memory it shares): the scans folded into the rolling costmap, cleared along the beams;
the discs tracked moving in the scans (``perception``: ``tracks``, ``kalman``, or the
simulator's ``ground_truth`` as a comparison point) predicted, their returns left out of the
memory; the cost-to-go D to the goal over the remembered returns (Dijkstra on the inflated
costmap, the navigation function NF1 of Latombe 1991), read at the horizon's end. Under a
plant that declares a latency L the search starts, as MPPI's rollouts do, from the state the
command will act on at t + L (:mod:`..latency`), the discs moved on by L at their velocities.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np

from ...core.params import param, params_model
from ...perception import (
    KalmanTracker,
    MovingObstacles,
    ObstacleTracker,
    poly_acceleration,
    poly_velocity,
    turn_rate,
)
from ..base import Observation, register
from .mppi import MPPI
from .mppi_params import MPPIParams
from .space_time_search import Discs, Fields, Plan, SearchSettings, search


@dataclass(frozen=True, eq=False, kw_only=True)
class SpaceTimeInfo:
    """``controller.info`` of :class:`SpaceTime` at one step."""

    predicted: np.ndarray  # (n + 1, 3) the chosen path's poses at its primitives' ends
    controls: np.ndarray  # (n, 2) its (v, ω)
    arrives: bool  # the path reaches the goal within the horizon
    survived: int  # its primitives found free (fewer than n: no free path to the horizon)
    expanded: int  # nodes expanded
    moving: MovingObstacles | None = None  # the discs predicted


@params_model
class SpaceTimeParams(MPPIParams):
    horizon: float = param(3.0, "H: the search's horizon (s)", gt=0, tune=(1.5, 5.0))
    step: float = param(0.2, "τ: each motion primitive's duration (s)", gt=0)
    substeps: int = param(4, "collision bins per primitive", gt=0)
    beam: int = param(120, "B: nodes kept per time step of the search", gt=0, tune=(30, 300))
    cell: float = param(0.25, "nodes in one cell (m), heading and time step are merged", gt=0)
    margin: float = param(0.05, "m_0: each predicted disc grows by this (m)", ge=0, tune=(0.0, 0.3))
    growth: float = param(
        0.1,
        "α: each predicted disc grows by α·speed·t at t s ahead (a velocity off by this "
        "fraction of the disc's speed)",
        ge=0,
        tune=(0.0, 0.5),
    )
    prediction: Literal["velocity", "turn", "acceleration", "turn_acceleration"] = param(
        "turn",
        "each predicted disc's motion: 'velocity', constant velocity (CV, as before); 'turn', "
        "a constant turn rate and velocity (CTRV: on the arc of its heading rate, within "
        "max_turn); 'acceleration', a constant acceleration (CA) held for accel_hold s; "
        "'turn_acceleration', CTRV with the acceleration along the velocity held so",
    )
    accel_hold: float = param(
        1.0,
        "with prediction=acceleration or turn_acceleration, a disc's acceleration is held this "
        "long (s) ahead, its velocity constant from then",
        gt=0,
    )
    max_accel: float = param(
        4.0,
        "with prediction=acceleration or turn_acceleration, a disc's acceleration (m/s²) is "
        "taken within this norm (a larger estimate is scaled down to it)",
        gt=0,
    )
    max_turn: float = param(
        1.0,
        "with prediction=turn or turn_acceleration, a disc's heading rate (rad/s) is taken "
        "within ±this; an estimate beyond it (a hairpin, or noise) is taken as 0 (straight)",
        gt=0,
    )
    accel_bound: float = param(
        0.0,
        "a_max (m/s²): each predicted disc also grows by ½·a_max·t² at t s ahead, the reach of "
        "a disc whose acceleration is bounded by a_max (0: no such growth)",
        ge=0,
    )
    static_clearance: float = param(
        0.05, "c_s: the least clearance (m) kept from remembered static returns", ge=0
    )
    moving_weight: float = param(5.0, "w_m: weight of the proximity cost to predicted discs", ge=0)
    moving_band: float = param(
        0.4, "d_m: the proximity cost to predicted discs starts this far (m) outside them", gt=0
    )
    static_weight: float = param(5.0, "w_s: weight of the proximity cost to static returns", ge=0)
    static_band: float = param(
        0.2, "d_s: the proximity cost to static returns starts this far (m) from the limit", gt=0
    )
    turn_weight: float = param(0.02, "w_t: cost (s⁻¹) of turning, per primitive second", ge=0)
    evade: bool = param(
        True,
        "where every path is struck within the horizon, follow the one whose first contact is "
        "latest (then the widest margin), not the least-cost of those that survive longest",
    )
    evade_within: float = param(
        2.0,
        "with evade, the evasive search runs only where the least-cost path's first contact "
        "is within this many seconds (s)",
        gt=0,
    )
    young_tracks: bool = param(
        True,
        "with perception=tracks, also predict the tracks seen twice or more but not yet "
        "often enough to count as moving, at their slope's velocity",
    )
    coast: bool = param(
        True,
        "with perception=tracks, also predict the moving tracks not seen in this scan "
        "(occluded) from their last sighting, for as long as the tracker keeps them",
    )
    track_forget: float = param(
        1.5,
        "with perception=tracks, a track unseen this long (s) is dropped; until then it "
        "coasts (coast)",
        gt=0,
    )
    velocity_fit: Literal["slope", "quadratic"] = param(
        "quadratic",
        "with perception=tracks, each disc's velocity: the least-squares slope of its "
        "centres, or the derivative of their least-squares quadratic at the last sighting",
    )
    split_merged: bool = param(
        True,
        "with perception=tracks, a scan cluster that fits no one circle is tried as two discs "
        "seen as one (cylinders overlapping in the scan), cut where both pieces fit circles",
    )
    split_radius: float = param(
        0.3,
        "with split_merged, a cut is kept only where both pieces are discs at least this wide "
        "(m): DynaBARN's cylinders are 0.5 m, the pieces of BARN's blocks' outlines under 0.2 m",
        gt=0,
    )
    track_history: int = param(
        8,
        "the tracker's centres per disc for its velocity; a disc counts as moving from half "
        "of them (at least 3)",
        ge=2,
    )


@register
class SpaceTime(MPPI):
    """A receding-horizon space-time search over motion primitives among predicted discs."""

    name = "spacetime"
    summary = "receding-horizon space-time lattice search among predicted moving discs"
    Params = SpaceTimeParams
    params: SpaceTimeParams

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        p = self.params
        if p.track_moving and p.perception == "tracks":
            self.tracker = ObstacleTracker(
                min_speed=p.moving_speed,
                history=p.track_history,
                forget=p.track_forget,
                split=p.split_merged,
                split_radius=p.split_radius,
            )
        elif p.track_moving and p.perception == "kalman":
            self.tracker = KalmanTracker(min_speed=p.moving_speed)
        self._prev_states: tuple[float, np.ndarray] | None = None
        self.settings = SearchSettings(
            step=p.step,
            substeps=p.substeps,
            horizon=p.horizon,
            beam=p.beam,
            cell=p.cell,
            margin=p.margin,
            growth=p.growth,
            accel=p.accel_bound,
            static_clearance=p.static_clearance,
            moving_weight=p.moving_weight,
            moving_band=p.moving_band,
            static_weight=p.static_weight,
            static_band=p.static_band,
            turn_weight=p.turn_weight,
            evade=p.evade,
            evade_within=p.evade_within,
        )

    def stats(self) -> dict[str, float]:
        return {"spacetime_replans": self._replans}

    def _fields(self) -> None:
        """Only the cost-to-go D per cell: the search reads D and the obstacle distances, not
        MPPI's tabulated state costs."""
        self._D = self._goal_field()
        self._stage_field = self._terminal_field = None

    def discs(self, t: float) -> Discs:
        """The discs predicted. From the tracker's tracks (``perception: tracks``): those seen
        now that count as moving; with ``young_tracks`` also those seen now with at least two
        but fewer centres than a track needs to count as moving (a disc that starts to be
        tracked as it closes in is avoided from its second sighting, not its fifth); with
        ``coast``, the moving tracks not seen now (occluded, or merged into another cluster)
        but within the tracker's memory (``track_forget``), predicted on from their last
        sighting along its prediction (c_j + u_j (t − t_j) at constant velocity). Each at the
        velocity of ``velocity_fit``: the least-squares slope of its centres (``slope``) or the
        derivative of their quadratic fit at the last sighting (``quadratic``,
        :func:`sidestep.perception.poly_velocity`), where its speed is at least
        ``moving_speed``; with ``prediction: turn``, at the heading rate of that quadratic,
        ω = (u × a)/|u|² (:func:`sidestep.perception.turn_rate`; :mod:`.space_time_discs`).
        Otherwise the discs of ``perception``, their heading rates from their velocities'
        change over the last step."""
        m = self.moving
        tracker, p = self.tracker, self.params
        if p.perception != "tracks" or not isinstance(tracker, ObstacleTracker):
            turn, accel = self._rates_of_states(t, m.velocity)
            return Discs(m.centre, m.velocity, m.radius, turn, accel, p.accel_hold)
        tr = tracker.tracks
        n = tr.samples()
        if p.velocity_fit == "quadratic":
            vel = poly_velocity(tr.times, tr.past, 2)
        else:
            vel = tr.velocity
        speed = np.hypot(vel[:, 0], vel[:, 1])
        need = max(3, tr.history // 2)
        fast = speed >= p.moving_speed
        now = tr.seen == t
        pick = now & (n >= need) & fast
        if p.young_tracks:
            pick |= now & (n >= 2) & (n < need) & fast
        if p.coast:
            pick |= ~now & (n >= need) & fast
        ahead = t - tr.seen[pick]
        turn, accel = self._rates(vel[pick], poly_acceleration(tr.times[pick], tr.past[pick]))
        seen = Discs(tr.centre[pick], vel[pick], tr.radius[pick], turn, accel, p.accel_hold)
        if not len(seen):
            return seen
        # from each last sighting to now on its own prediction, its velocity as far on
        c = np.take_along_axis(seen.at(ahead), np.arange(len(seen))[None, :, None], 0)[0]
        u = vel[pick]
        if turn is not None:
            cs, sn = np.cos(turn * ahead), np.sin(turn * ahead)
            u = np.stack([cs * u[:, 0] - sn * u[:, 1], sn * u[:, 0] + cs * u[:, 1]], 1)
        if accel is not None:
            u = u + accel * np.minimum(ahead, p.accel_hold)[:, None]
        return Discs(c, u, tr.radius[pick], turn, accel, p.accel_hold)

    def _rates(
        self, velocity: np.ndarray, accel: np.ndarray
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The heading rates (``prediction: turn``, :func:`sidestep.perception.turn_rate`,
        within ±``max_turn``, else 0: noise) or the accelerations (``acceleration``, scaled
        down to ``max_accel``) of discs of ``velocity`` changing at ``accel`` (M, 2)."""
        p = self.params
        turn = along = None
        if p.prediction in ("turn", "turn_acceleration"):
            w = turn_rate(velocity, accel, p.moving_speed)
            turn = np.where(np.abs(w) <= p.max_turn, w, 0.0)
        if p.prediction == "turn_acceleration":  # the acceleration along the velocity only
            s2 = np.maximum((velocity * velocity).sum(axis=1), 1e-12)
            accel = ((velocity * accel).sum(axis=1) / s2)[:, None] * velocity
        if p.prediction in ("acceleration", "turn_acceleration"):
            norm = np.hypot(accel[:, 0], accel[:, 1])
            along = accel * np.minimum(1.0, p.max_accel / np.maximum(norm, 1e-12))[:, None]
        return turn, along

    def _rates_of_states(
        self, t: float, velocity: np.ndarray
    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """:meth:`_rates` of the simulator's discs (``ground_truth``, always the world's moving
        obstacles in its order), each velocity's change from the previous step, (u − u⁻)/Δt.
        The Kalman tracker's discs, which carry no identity from step to step, and the
        constant-velocity prediction get none."""
        p = self.params
        if p.prediction == "velocity" or p.perception != "ground_truth":
            return None, None
        prev, self._prev_states = self._prev_states, (t, velocity.copy())
        if prev is None or len(prev[1]) != len(velocity) or t <= prev[0]:
            return self._rates(velocity, np.zeros_like(velocity))
        return self._rates(velocity, (velocity - prev[1]) / (t - prev[0]))

    def plan(self, obs: Observation) -> Plan:
        """The search from the observation's pose (after :meth:`remember` and the fields)."""
        d = self.dynamics
        discs = self.discs(obs.t)
        lead = self.compensation.delay  # the search's time 0 is t + L: the discs moved on by L
        if lead > 0 and len(discs):
            discs = replace(discs, centre=discs.centre + discs.velocity * lead)

        fields = Fields(self._distances(), self._D, self._origin, float(self.params.resolution))
        return search(
            np.asarray(obs.pose, dtype=float),
            self.goal,
            float(obs.goal_tolerance),
            float(getattr(d, "max_speed", 1.0)),
            float(getattr(d, "max_omega", 2.0)),
            float(self.robot.radius),
            discs,
            fields,
            self.settings,
        )

    def compute(self, obs: Observation) -> np.ndarray:
        if obs.scan is None:
            raise ValueError("spacetime needs a RangeFinder scan")
        p = self.params
        # as mppi: the search starts from the state the command will act on (..latency:
        # predicted over the plant's declared latency; the observation's own in the ideal
        # loop), the memory reads the scan as it was taken
        start = self.compensation.predict(obs, self.dynamics)
        self.u_prev = np.asarray(start.velocity, dtype=float)[:2]
        self._t = obs.t
        self._route_slack = self.route_slack(obs.plant)
        self.remember(self.compensation.as_scanned(obs))
        if self._dist is None or self._dirty:
            self._refresh(replan=obs.t - self._refreshed_at >= p.replan_period - 1e-9)
        plan = self.plan(start)
        self.info = SpaceTimeInfo(
            predicted=plan.path,
            controls=plan.controls,
            arrives=plan.arrives,
            survived=plan.survived,
            expanded=plan.expanded,
            moving=self.moving if self.tracker is not None else None,
        )
        v, w = plan.controls[0]
        cmd = self.drive(obs, float(v), float(w))
        self.compensation.record(obs, cmd)
        return cmd


__all__ = ["SpaceTime", "SpaceTimeInfo", "SpaceTimeParams"]
