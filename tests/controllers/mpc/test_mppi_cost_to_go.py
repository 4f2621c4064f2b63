"""MPPI's cost-to-go (``mppi_memory.Memory._cost_to_go``): the grid graph built once
(``GridGraph``) and the compiled grid Dijkstra (``controllers/mpc/_mppi_memory_jit.py``) give
exactly the distances of the sparse graph rebuilt from the edges at every call and searched
undirected, and hand-worked distances on a small grid."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from sidestep.controllers.mpc.mppi_memory import GridGraph


def _rebuilt(cost: np.ndarray, res: float, goal: int) -> np.ndarray:
    """The graph as it was built at every call: each edge once, searched undirected."""
    nx, ny = cost.shape
    c = cost.ravel()
    ids = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, wts = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        a = ids[max(0, -dx) : nx - max(0, dx), max(0, -dy) : ny - max(0, dy)].ravel()
        b = ids[max(0, dx) : nx + min(0, dx) or None, max(0, dy) : ny + min(0, dy) or None].ravel()
        rows.append(a)
        cols.append(b)
        wts.append(res * np.hypot(dx, dy) * 0.5 * (c[a] + c[b]))
    g = coo_matrix(
        (np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))),
        shape=(nx * ny, nx * ny),
    ).tocsr()
    return dijkstra(g, directed=False, indices=goal).reshape(nx, ny)


def _costs(seed: int, shape: tuple[int, int]) -> np.ndarray:
    rng = np.random.default_rng(seed)
    cost = 1.0 + 2.0 * rng.random(shape)
    cost[rng.random(shape) < 0.15] = 50.0  # lethal cells, dear but not cut out
    return cost


@pytest.mark.parametrize("seed,shape", [(0, (23, 17)), (1, (40, 9)), (2, (1, 12))])
def test_the_graph_built_once_gives_the_same_distances(seed: int, shape) -> None:
    cost = _costs(seed, shape)
    graph = GridGraph(*shape, 0.1)
    for goal in (0, cost.size // 2, cost.size - 1):
        got = dijkstra(graph.graph(cost.ravel()), directed=True, indices=goal)
        np.testing.assert_array_equal(got.reshape(shape), _rebuilt(cost, 0.1, goal))


@pytest.mark.parametrize("seed,shape", [(3, (31, 22)), (4, (7, 50))])
def test_the_compiled_dijkstra_gives_the_same_distances(seed: int, shape) -> None:
    pytest.importorskip("numba")
    from sidestep.controllers.mpc import _mppi_memory_jit as jit

    cost = _costs(seed, shape)
    half = np.array([0.1 * np.hypot(1, 0) * 0.5, 0.1 * np.hypot(1, 1) * 0.5])
    for goal in (0, cost.size // 3, cost.size - 1):
        np.testing.assert_array_equal(jit.cost_to_go(cost, goal, half), _rebuilt(cost, 0.1, goal))


def test_hand_worked_distances_on_a_three_by_three_grid() -> None:
    # 0.1 m cells, cost 1 except the centre's 3; a step weighs its length × ½(c(a) + c(b)).
    # From the corner (0, 0): its edge neighbours 0.1; the centre 0.1√2 · ½(1 + 3) = 0.2√2 by
    # the diagonal (beats 0.1 + 0.1 · ½(1 + 3) = 0.3); the far corner round the centre,
    # (0, 1) → (1, 2) → (2, 2): 0.1 + 0.1√2 + 0.1 (through it: 0.4√2).
    cost = np.ones((3, 3))
    cost[1, 1] = 3.0
    d = GridGraph(3, 3, 0.1).graph(cost.ravel())
    got = dijkstra(d, directed=True, indices=0).reshape(3, 3)
    assert got[0, 1] == pytest.approx(0.1) and got[1, 0] == pytest.approx(0.1)
    assert got[1, 1] == pytest.approx(0.2 * np.sqrt(2))  # the diagonal into the dear centre
    assert got[2, 2] == pytest.approx(0.2 + 0.1 * np.sqrt(2))
    assert got[0, 2] == pytest.approx(0.2)
