"""The batched controller path (Controller.compute_batch, SimConfig.batch): the same commands,
trajectories and outcomes as computing the agents one by one."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

import sidestep
from sidestep.controllers.arrival import arrive, arrive_batch
from sidestep.controllers.base import ObservationBatch
from sidestep.controllers.field.potential_field import PotentialField
from sidestep.core import kernels
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.sensors.range import RangeFinder, ScanBatch
from sidestep.sim.loop import Agent, SimConfig, Simulator
from sidestep.world.geometry import Circle, rectangle
from sidestep.world.obstacles import World


def _world() -> World:
    shapes = [
        rectangle((0.0, 0.0), (1.0, 1.0), 0.3),
        rectangle((-1.3, 1.6), (0.6, 1.0), 0.4),
        Circle((2.0, -2.0), 0.4),
        Circle((-2.0, -1.5), 0.3),
    ]
    return World.from_shapes(shapes, margin=0.05)


def _crowd(
    batch: bool,
    record_scans: bool = False,
    params: list[dict] | None = None,
    steps: int = 240,
    n: int = 8,
) -> Simulator:
    rng = np.random.default_rng(3)
    agents = []
    for i in range(n):
        a = 2 * np.pi * i / n
        start = np.array([3.5 * np.cos(a), 3.5 * np.sin(a)])
        p = {"sensing": "scan", **(params[i] if params else {})}
        agents.append(
            Agent(
                sidestep.make("potential_field", **p),
                start=[*start, rng.uniform(-3, 3)],
                goal=-start + rng.normal(0, 0.3, 2),
                radius=0.2,
                name=f"a{i}",
                goal_tolerance=0.3,
                sensors={"scan": RangeFinder(n_beams=90, max_range=3.0, noise_std=0.01)},
            )
        )
    cfg = SimConfig(
        dt=0.05, t_max=steps * 0.05, record_scans=record_scans, record_info=True, batch=batch
    )
    return Simulator(_world(), agents, cfg, seed=4)


def _same_episodes(a, b, tol=1e-9):
    assert [e.status for e in a] == [e.status for e in b]
    assert [e.reason for e in a] == [e.reason for e in b]
    for ea, eb in zip(a, b):
        assert ea.x.shape == eb.x.shape
        np.testing.assert_allclose(ea.x, eb.x, rtol=0, atol=tol)
        np.testing.assert_allclose(ea.u, eb.u, rtol=0, atol=1e-7)
        np.testing.assert_allclose(ea.clearance, eb.clearance, rtol=0, atol=tol)


def test_batched_crowd_follows_the_same_trajectories():
    sim = _crowd(True)
    a = sim.run()
    b = _crowd(False).run()
    _same_episodes(a, b)
    # the run is not trivial: robots moved, some ended before the time limit
    assert min(np.hypot(*(e.x[-1, :2] - e.x[0, :2])) for e in a) > 1.0
    assert {e.status for e in a} & {"reached", "collided", "stuck"}
    # info rows: the same fields as from compute, step by step
    for ea, eb in zip(a, b):
        assert len(ea.info) == len(eb.info) == len(ea.u)
        for ia, ib in zip(ea.info[::17], eb.info[::17]):
            assert type(ia) is type(ib)
            for f in fields(ia):
                np.testing.assert_allclose(
                    getattr(ia, f.name), getattr(ib, f.name), rtol=1e-9, atol=1e-9
                )


def test_the_crowd_is_computed_in_one_batch(monkeypatch):
    sim = _crowd(True)
    calls = []
    original = PotentialField.vectorised_compute.__func__

    def counting(cls, ctrls, obs):
        calls.append(len(ctrls))
        return original(cls, ctrls, obs)

    monkeypatch.setattr(PotentialField, "vectorised_compute", classmethod(counting))
    sim.step()
    sim.step()
    assert calls == [8, 8]
    off = _crowd(False)
    assert not off._plan(off.tracks).batches and len(off._plan(off.tracks).singles) == 8


def test_batch_groups_by_parameters_and_records_scans():
    params = [{"k_rep": 0.5}] * 4 + [{"k_rep": 0.8}] * 3 + [{"heading_gate": False}]
    sim = _crowd(True, record_scans=True, params=params, steps=60)
    plan = sim._plan(sim.tracks)
    assert sorted(len(b.tracks) for b in plan.batches) == [3, 4]
    assert [tr.index for tr in plan.singles] == [7]  # alone: its parameters are its own
    a = sim.run()
    b = _crowd(False, record_scans=True, params=params, steps=60).run()
    _same_episodes(a, b)
    for ea, eb in zip(a, b):
        assert len(ea.scans) == len(eb.scans) == len(ea.u)
        np.testing.assert_allclose(ea.scans[-1].ranges, eb.scans[-1].ranges, rtol=0, atol=1e-9)


def test_replaced_compute_or_a_monitor_is_computed_alone():
    sim = _crowd(True, steps=10)
    c = sim.agents[2].controller
    c.compute = c.compute  # an instance's own compute: the batch would bypass it
    sim.agents[5].controller = sidestep.make("potential_field", sensing="scan", monitor=True)
    sim.reset()
    plan = sim._plan(sim.tracks)
    assert [tr.index for tr in plan.singles] == [2, 5]
    assert [len(b.tracks) for b in plan.batches] == [6]


class _Raising(PotentialField):
    """A vectorised law that fails: the simulator computes the agents one by one instead."""

    @classmethod
    def vectorised_compute(cls, controllers, obs):
        raise RuntimeError("no batch today")


class _OneNaN(PotentialField):
    """The row of a ``broken`` controller is not finite: that agent alone ends 'error'."""

    broken = False

    @classmethod
    def vectorised_compute(cls, controllers, obs):
        u = super().vectorised_compute(controllers, obs)
        u[[c.broken for c in controllers]] = np.nan
        return u


def _with(cls: type, steps: int = 40) -> Simulator:
    sim = _crowd(True, steps=steps)
    for a in sim.agents:
        a.controller = cls(a.controller.params)
    sim.reset()
    return sim


def test_a_failing_batch_falls_back_to_one_by_one():
    a = _with(_Raising).run()
    b = _crowd(False, steps=40).run()
    _same_episodes(a, b)


def test_a_non_finite_row_ends_its_agent_only():
    sim = _with(_OneNaN)
    sim.agents[1].controller.broken = True
    eps = sim.run()
    assert eps[1].status == "error" and "non-finite" in eps[1].reason
    assert len(eps[1].u) == 0
    assert all(e.status != "error" for i, e in enumerate(eps) if i != 1)
    assert min(len(e.u) for i, e in enumerate(eps) if i != 1) > 10


def _observations(rng: np.random.Generator, n: int, beams: int = 36):
    pose = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    goal = pose[:, :2] + rng.normal(0, 1.0, (n, 2))
    goal[0] = pose[0, :2] + [0.02, 0.0]  # inside the tolerance
    goal[1] = pose[1, :2] - 0.3 * np.array([np.cos(pose[1, 2]), np.sin(pose[1, 2])])  # behind
    ranges = rng.uniform(0.1, 2.0, (n, beams))
    hit = rng.random((n, beams)) < 0.3
    hit[2] = False  # a scan without a return
    ranges[~hit] = 2.0
    angles = np.linspace(-np.pi, np.pi, beams, endpoint=False)
    vel = rng.uniform(-1, 1, (n, 2))
    tol = rng.uniform(0.05, 0.3, n)
    return ObservationBatch(
        t=1.0,
        pose=pose,
        velocity=vel,
        goal=goal,
        dt=0.05,
        scan=ScanBatch(angles, ranges, 2.0, hit),
        goal_tolerance=tol,
    )


@pytest.mark.parametrize("backend", ["numpy", "auto"])
@pytest.mark.parametrize("params", [{}, {"heading_gate": False, "k_rep": 2.0, "rho_0": 1.5}])
def test_compute_batch_rows_are_compute(params, backend, monkeypatch):
    monkeypatch.setattr(kernels, "_env_backend", lambda: backend)
    rng = np.random.default_rng(0)
    obs = _observations(rng, 40)
    dyn = Unicycle(max_speed=0.8, max_omega=1.5)
    ctrls = []
    for i in range(len(obs)):
        c = sidestep.make("potential_field", sensing="scan", **params)
        c.reset(obs.goal[i], RobotModel(dyn, radius=0.1 + 0.01 * (i % 5)))
        ctrls.append(c)
    u = PotentialField.compute_batch(ctrls, obs)
    assert u.shape == (len(obs), 2)
    infos = [c.info for c in ctrls]
    for i, c in enumerate(ctrls):
        ui = c.compute(obs.observation(i))
        np.testing.assert_allclose(u[i], ui, rtol=0, atol=1e-12)
        for f in fields(c.info):
            np.testing.assert_allclose(
                getattr(infos[i], f.name), getattr(c.info, f.name), rtol=1e-12, atol=1e-12
            )
    assert u[0, 0] == 0.0  # arrived: the arrival law stops it
    assert infos[2].obstacle_points.shape == (0, 2) and infos[2].u_rep == 0.0
    assert infos[3].obstacle_points.shape == (1, 2)


def test_compute_batch_of_mixed_controllers_is_one_by_one():
    rng = np.random.default_rng(1)
    obs = _observations(rng, 6)
    ctrls = [
        sidestep.make("potential_field", sensing="scan", k_att=1.0 + (i % 2)) for i in range(6)
    ]
    for i, c in enumerate(ctrls):
        c.reset(obs.goal[i], RobotModel(Unicycle(), radius=0.2))
    assert PotentialField.batch_key(ctrls[0]) != PotentialField.batch_key(ctrls[1])
    u = PotentialField.compute_batch(ctrls, obs)
    for i, c in enumerate(ctrls):
        np.testing.assert_array_equal(u[i], c.compute(obs.observation(i)))


def test_a_class_without_a_vectorised_law_has_no_batch_key():
    c = sidestep.make("goal")
    c.reset(np.zeros(2), RobotModel(Unicycle()))
    assert type(c).batch_key(c) is None
    p = sidestep.make("potential_field", sensing="scan")
    p.reset(np.zeros(2), RobotModel(sidestep.DifferentialDrive()))
    assert type(p).batch_key(p) is None  # not a unicycle


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_arrive_batch_is_arrive_row_by_row(backend):
    rng = np.random.default_rng(2)
    n = 400
    dyn = Unicycle(max_speed=1.2, min_speed=-0.3, max_omega=1.7, max_accel=0.6)
    pose = np.column_stack([rng.uniform(-1, 1, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    goal = pose[:, :2] + rng.normal(0, 0.5, (n, 2)) * rng.choice([0.01, 0.2, 1.0], (n, 1))
    tol = rng.uniform(0.0, 0.3, n)
    u = dyn.clip(np.column_stack([rng.uniform(-0.3, 1.2, n), rng.uniform(-1.7, 1.7, n)]))
    out = arrive_batch(dyn, pose, goal, tol, u, backend=backend)
    ref = np.array([arrive(dyn, pose[i], goal[i], tol[i], u[i]) for i in range(n)])
    np.testing.assert_allclose(out, ref, rtol=0, atol=1e-12)
    assert (out[:, 0] != u[:, 0]).sum() > 50  # the law acted on many rows
    # checked: a row not finite or out of bounds passes as it is, the others are arrived
    bad = u.copy()
    bad[3] = [np.nan, 0.0]
    bad[4] = [5.0, 0.0]
    out2 = arrive_batch(dyn, pose, goal, tol, bad, checked=True, backend=backend)
    np.testing.assert_array_equal(out2[3:5], bad[3:5])
    keep = np.r_[0:3, 5:n]
    np.testing.assert_allclose(out2[keep], ref[keep], rtol=0, atol=1e-12)
    with pytest.raises(TypeError):
        arrive_batch(sidestep.SingleIntegrator(), pose, goal, tol, u)


def test_scan_batch_rows_are_measure():
    world = _world()
    rf = RangeFinder(n_beams=30, max_range=3.0)
    poses = np.array([[3.0, 0.0, 0.5], [0.0, -3.0, 2.0]])
    sb = rf.cast_batch(world.geometry(), poses)
    assert len(sb) == 2
    for i, p in enumerate(poses):
        s = rf.measure(world, p)
        np.testing.assert_array_equal(sb.scan(i).ranges, s.ranges)
        np.testing.assert_array_equal(sb.scans()[i].hit, s.hit)
    np.testing.assert_array_equal(sb.take(np.array([1])).ranges[0], sb.ranges[1])


def test_compiled_field_is_the_numpy_field():
    pytest.importorskip("numba")
    rng = np.random.default_rng(5)
    obs = _observations(rng, 30, beams=72)
    for params in ({}, {"heading_gate": False, "k_att": 0.3, "rho_0": 2.5}):
        ctrls = []
        for i in range(len(obs)):
            c = sidestep.make("potential_field", sensing="scan", **params)
            c.reset(obs.goal[i], RobotModel(Unicycle(min_speed=-0.2), radius=0.15))
            ctrls.append(c)
        u_np = PotentialField.vectorised_compute(ctrls, obs, backend="numpy")
        info_np = [c.info for c in ctrls]
        u_jit = PotentialField.vectorised_compute(ctrls, obs, backend="numba")
        np.testing.assert_allclose(u_jit, u_np, rtol=0, atol=1e-12)
        for a, c in zip(info_np, ctrls):
            for f in fields(a):
                np.testing.assert_allclose(
                    getattr(c.info, f.name), getattr(a, f.name), rtol=1e-12, atol=1e-12
                )


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_disc_clearance_leaves_its_own_disc_out(backend):
    from sidestep.world.geometry import disc_clearance

    rng = np.random.default_rng(7)
    c = rng.uniform(-2, 2, (9, 2))
    cr = rng.uniform(0.1, 0.3, 9)
    own = np.array([0, 3, -1, 8])
    p = c[[0, 3, 5, 8]] + 0.01
    r = np.array([0.2, 0.1, 0.3, 0.15])
    out = disc_clearance(p, r, own, c, cr, backend=backend)
    for k in range(len(p)):
        ref = min(np.hypot(*(p[k] - c[j])) - cr[j] - r[k] for j in range(9) if j != own[k])
        assert out[k] == pytest.approx(ref, abs=1e-12)
    assert out[2] < 0  # no disc left out: disc 5, 0.01 m away, overlaps
    assert disc_clearance(p, r, own, np.zeros((0, 2)), np.zeros(0), backend=backend)[0] == np.inf


def test_clearance_skipping_far_polygons_changes_nothing():
    pytest.importorskip("numba")
    from sidestep.world import _clearance_jit as clearance_jit
    from sidestep.world.geometry import clearance

    rng = np.random.default_rng(8)
    shapes = [
        rectangle(rng.uniform(-5, 5, 2), rng.uniform(0.2, 1.5, 2), float(rng.uniform(0, 3)))
        for _ in range(15)
    ] + [Circle((1.0, 1.0), 0.5)]
    for margin in (0.0, 0.1):
        g = World.from_shapes(shapes, margin=margin).geometry(inflated=True)
        p = rng.uniform(-6, 6, (3000, 2))
        with_boxes = clearance(p, g, backend="numba")
        without = clearance_jit.clearance_compiled(
            p, g.segments, g.seg_margin, g.seg_groups[0], g.circles, g.circle_margin
        )
        np.testing.assert_array_equal(with_boxes, without)
        np.testing.assert_allclose(with_boxes, clearance(p, g, backend="numpy"), rtol=0, atol=1e-12)
        assert (with_boxes < 0).sum() > 100  # points inside polygons were tested


@pytest.mark.parametrize("backend", ["numpy", "auto"])
def test_unicycle_steps_are_unicycle_step_row_by_row(backend):
    from sidestep.robot.dynamics import unicycle_steps

    rng = np.random.default_rng(9)
    n = 300
    x = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    x[0, 2] = np.pi  # on the seam
    u = np.column_stack(
        [rng.uniform(-1, 1, n), rng.choice([0.0, 1e-12, 1.0], n) * rng.uniform(-3, 3, n)]
    )
    out = unicycle_steps(x, u, 0.1, backend=backend)
    ref = np.array([Unicycle().step(x[i], u[i], 0.1) for i in range(n)])
    np.testing.assert_allclose(out[:, :2], ref[:, :2], rtol=0, atol=1e-12)
    dth = np.abs((out[:, 2] - ref[:, 2] + np.pi) % (2 * np.pi) - np.pi)
    assert dth.max() < 1e-12
    assert np.all(out[:, 2] <= np.pi) and np.all(out[:, 2] > -np.pi)


class _Halved(PotentialField):
    """A vectorised law that is not the class's compute: ω halved."""

    @classmethod
    def vectorised_compute(cls, controllers, obs, backend=None):
        u = super().vectorised_compute(controllers, obs, backend)
        if u is not None:
            u[:, 1] *= 0.5
        return u


def test_the_contract_check_compares_the_batch_with_compute():
    assert sidestep.check_controller("potential_field", {"sensing": "scan"})["unicycle"] == "ok"
    with pytest.raises(sidestep.ContractViolation, match="compute_batch"):
        sidestep.check_controller(_Halved, {"sensing": "scan"})


class _Rounding(RangeFinder):
    """A range finder that shapes its scans (ranges to the centimetre)."""

    def measure_batch(self, geom, poses, rng=None, agent_ids=None):
        from sidestep.sensors.range import Scan

        return [
            Scan(s.angles, np.round(s.ranges, 2), s.max_range, s.hit)
            for s in super().measure_batch(geom, poses, rng, agent_ids)
        ]


def test_a_range_finder_with_its_own_measure_batch_is_asked_for_its_scans():
    sims = []
    for batch in (True, False):
        sim = _crowd(batch, record_scans=True, steps=30)
        for a in sim.agents[:3]:
            a.sensors = {"scan": _Rounding(n_beams=90, max_range=3.0, noise_std=0.01)}
        sim.reset()
        sims.append(sim)
    plan = sims[0]._plan(sims[0].tracks)
    assert [tr.index for tr in plan.singles] == [0, 1, 2]
    a, b = sims[0].run(), sims[1].run()
    _same_episodes(a, b)
    r = a[0].scans[5].ranges
    np.testing.assert_array_equal(r, np.round(r, 2))
