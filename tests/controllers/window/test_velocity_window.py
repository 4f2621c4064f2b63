"""The velocity window and the hysteresis on the chosen pair (controllers/window/velocity_window.py)."""

from __future__ import annotations

import numpy as np

from sidestep.controllers.observation import PlantModel, observe
from sidestep.controllers.window.dwa import DynamicWindow
from sidestep.controllers.window.velocity_window import Window, held_choice
from sidestep.sensors.range import Scan


def _window() -> Window:
    v, w = np.meshgrid(np.linspace(0.0, 1.0, 5), np.linspace(-1.0, 1.0, 5), indexing="ij")
    return Window((0, 1, -1, 1), (0, 1, -1, 1), (0.0, 1.0, -1.0, 1.0), v, w)


def test_the_hold_keeps_the_pair_nearest_the_last_command_among_the_near_best():
    win = _window()
    g = np.zeros(win.v.shape)
    g[4, 0] = 1.0  # the best: full speed turning right
    g[4, 4] = 0.99  # 1 % worse: full speed turning left
    g[0, 4] = -np.inf  # inadmissible, though nearest the last command
    last = np.array([0.0, 1.0])  # the command in flight: turning left on the spot
    assert held_choice(win, g, last, 0.0) == (4, 0)  # no hold: the best
    assert held_choice(win, g, last, 0.005) == (4, 0)  # the other is not within 0.5 %
    assert held_choice(win, g, last, 0.02) == (4, 4)  # within 2 %: the arc in flight is kept
    assert held_choice(win, g, np.array([1.0, -1.0]), 0.02) == (4, 0)


def _open_scan() -> Scan:
    n = 61
    return Scan(np.linspace(-1.5, 1.5, n), np.full(n, 4.0), 4.0, np.zeros(n, bool))


def _choice(plant: PlantModel | None, last_w: float) -> tuple[float, float]:
    ctrl = DynamicWindow(hold=0.02)
    ctrl.reset(np.array([5.0, 0.0]))
    first = observe(0.0, [0, 0, 0], [0.5, last_w], [5, 0], 0.1, {"scan": _open_scan()}, plant=plant)
    ctrl.compensation.record(first, np.array([0.5, last_w]))  # the command in flight
    obs = observe(0.1, [0, 0, 0], [0.5, 0.0], [5, 0], 0.1, {"scan": _open_scan()}, plant=plant)
    ctrl.compute(obs)
    g = np.where(ctrl.info.admissible, ctrl.info.objective, -np.inf)
    i, j = ctrl.info.choice_index
    assert g[i, j] >= (1 - ctrl.params.hold) * g.max()  # never worse than the hold allows
    return ctrl.info.choice


def test_a_late_plant_keeps_the_turn_in_flight_and_the_ideal_loop_takes_the_best():
    # the goal straight ahead in the open: the objective is symmetric about ω = 0
    late = PlantModel(latency=0.1)
    left, right = _choice(late, 0.4), _choice(late, -0.4)
    assert left[1] > 0 > right[1]  # each keeps the side of the command in flight
    assert _choice(None, 0.4) == _choice(None, -0.4)  # no plant: the best, whatever was sent
