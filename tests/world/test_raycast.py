"""Both ray casters (numpy, and the compiled kernel where numba is installed) against the
brute-force cast of every ray against every primitive, to 1e-9 m, on random worlds, sensors and
beam sets of any spacing and order; the backend switch and its errors."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sidestep.core.errors import ParameterError
from sidestep.core.kernels import numba_available
from sidestep.world.geometry import Circle, Geometry, Polygon, rectangle
from sidestep.world.raycast import cast_rays, cast_scan

BACKENDS = [
    "numpy",
    pytest.param(
        "numba",
        marks=pytest.mark.skipif(
            not numba_available(), reason="numba is not installed (the fast extra)"
        ),
    ),
]


def brute(origins, headings, beams, max_range, geom, agent_ids=None) -> np.ndarray:
    """Every beam of every sensor against every primitive (:func:`cast_rays`)."""
    out = []
    for i, (o, h) in enumerate(zip(origins, headings)):
        ray_agent = None if agent_ids is None else np.full(len(beams), agent_ids[i])
        out.append(
            cast_rays(np.repeat(o[None], len(beams), 0), h + beams, max_range, geom, ray_agent)
        )
    return np.array(out)


def world(rng: np.random.Generator, n_agents: int = 0) -> tuple[Geometry, np.ndarray]:
    """Discs and boxes (inflated by random margins) and ``n_agents`` agent discs."""
    shapes = [
        Circle(tuple(rng.uniform(-5, 5, 2)), float(rng.uniform(0.05, 0.8))) for _ in range(10)
    ]
    shapes += [
        rectangle(rng.uniform(-5, 5, 2), rng.uniform(0.05, 2, 2), float(rng.uniform(0, 3)))
        for _ in range(6)
    ]
    shapes.append(
        Polygon(np.array([[0, 0], [2, 0], [2, 2], [1, 0.8], [0, 2]]) + rng.uniform(-4, 4, 2))
    )
    g = Geometry.build(
        shapes, margins=rng.uniform(0, 0.3, len(shapes)) * (rng.random(len(shapes)) < 0.5)
    )
    pos = rng.uniform(-6, 6, (n_agents, 2))
    if n_agents:
        g = Geometry.concat(
            [g, Geometry.discs(pos, rng.uniform(0.1, 0.4, n_agents), np.arange(n_agents))]
        )
    return g, pos


def beam_set(rng: np.random.Generator, kind: int) -> np.ndarray:
    """Beams of every shape a caster must take: uniform over 2π, a 270° lidar, random
    non-uniform sorted, unsorted, spanning more than 2π (wrapping), or a single beam."""
    n = int(rng.integers(2, 200))
    if kind == 0:
        return np.linspace(-np.pi, np.pi, n, endpoint=False)
    if kind == 1:
        return np.linspace(-0.75 * np.pi, 0.75 * np.pi, n)
    if kind == 2:
        return np.sort(rng.uniform(-np.pi, np.pi, n))
    if kind == 3:
        return rng.uniform(-4, 4, n)
    if kind == 4:
        return np.sort(rng.uniform(0, 3 * np.pi, n)) - rng.uniform(0, 7)
    return rng.uniform(-4, 4, 1)


@pytest.mark.parametrize("backend", BACKENDS)
@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), kind=st.integers(0, 5), n_agents=st.integers(0, 4))
def test_cast_scan_equals_brute_force(backend, seed, kind, n_agents):
    rng = np.random.default_rng(seed)
    g, pos = world(rng, n_agents)
    beams = beam_set(rng, kind)
    origins = rng.uniform(-6, 6, (5, 2))
    origins[: len(pos)] = pos[:5]  # sensors on the agents (which do not see their own body)
    headings = rng.uniform(-4, 4, 5)
    ids = np.array([i if i < n_agents else -1 for i in range(5)])
    max_range = float(rng.uniform(0.5, 12))
    ours = cast_scan(origins, headings, beams, max_range, g, ids, backend=backend)
    assert ours.shape == (5, len(beams))
    np.testing.assert_allclose(
        ours, brute(origins, headings, beams, max_range, g, ids), rtol=0, atol=1e-9
    )


@pytest.mark.parametrize("backend", BACKENDS)
def test_awkward_sensors(backend):
    """Inside a disc (every beam 0), on a segment's line just off it (a span of nearly π), at a
    segment's end, on a vertex of the beams' seam at ±π, and level with a disc's tangent."""
    g = Geometry.build(
        [
            Circle((3.0, 0.0), 1.0),
            Polygon(np.array([[-2, -1], [2, -1], [2, -3], [-2, -3]])),
            Circle((-3.0, 2.0), 0.5),
        ]
    )
    beams = np.linspace(-np.pi, np.pi, 360, endpoint=False)
    origins = np.array(
        [
            [3.2, 0.1],
            [0.3, -1 + 1e-13],
            [2.0, -1.0],
            [-6.0, 2.0],
            [0.0, 1.0 - 1e-12],
            [0.7, -1 - 1e-14],
        ]
    )
    headings = np.array([0.3, 0.0, np.pi, -np.pi, 0.0, np.pi / 2])
    ours = cast_scan(origins, headings, beams, 8.0, g, backend=backend)
    assert np.all(ours[0] == 0.0)
    np.testing.assert_allclose(ours, brute(origins, headings, beams, 8.0, g), rtol=0, atol=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_large_world_and_many_sensors(backend):
    """Past the k-d tree threshold of the numpy path, 30 sensors at once."""
    rng = np.random.default_rng(7)
    g = Geometry.build([Circle(tuple(c), 0.1) for c in rng.uniform(-20, 20, (1800, 2))])
    origins, headings = rng.uniform(-20, 20, (30, 2)), rng.uniform(-np.pi, np.pi, 30)
    beams = np.linspace(-0.75 * np.pi, 0.75 * np.pi, 90)
    ours = cast_scan(origins, headings, beams, 6.0, g, backend=backend)
    np.testing.assert_allclose(ours, brute(origins, headings, beams, 6.0, g), rtol=0, atol=1e-9)


def test_order_of_the_beams_is_kept_and_an_array_changed_in_place_is_seen():
    rng = np.random.default_rng(3)
    g, _ = world(rng)
    beams = np.linspace(-2.0, 2.0, 50)
    o, h = np.array([[0.5, -0.2]]), np.array([0.4])
    first = cast_scan(o, h, beams, 9.0, g)
    perm = rng.permutation(50)
    np.testing.assert_array_equal(cast_scan(o, h, beams[perm], 9.0, g), first[:, perm])
    beams[:] = beams[::-1] + 0.1  # the same array object, new values
    np.testing.assert_allclose(
        cast_scan(o, h, beams, 9.0, g), brute(o, h, beams, 9.0, g), atol=1e-9
    )


@pytest.mark.skipif(not numba_available(), reason="numba is not installed (the fast extra)")
def test_both_backends_agree_on_a_barn_like_forest():
    rng = np.random.default_rng(11)
    g = Geometry.build(
        [
            Circle(tuple(c), float(r))
            for c, r in zip(rng.uniform(-2.25, 2.25, (240, 2)), rng.uniform(0.05, 0.15, 240))
        ]
    )
    poses = rng.uniform(-2.25, 2.25, (20, 3))
    lidar = np.linspace(-0.75 * np.pi, 0.75 * np.pi, 720)
    a = cast_scan(poses[:, :2], poses[:, 2], lidar, 30.0, g, backend="numba")
    b = cast_scan(poses[:, :2], poses[:, 2], lidar, 30.0, g, backend="numpy")
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_one_heading_and_one_agent_id_per_sensor(backend):
    g = Geometry.build([Circle((1.0, 0.0), 0.2)])
    with pytest.raises(ValueError, match="2 origins, 1 headings: one each per sensor"):
        cast_scan([[0, 0], [1, 1]], [0.0], np.zeros(3), 5.0, g, backend=backend)
    with pytest.raises(ValueError, match="2 origins, 2 headings, 1 agent ids"):
        cast_scan([[0, 0], [1, 1]], [0.0, 1.0], np.zeros(3), 5.0, g, agent_ids=[0], backend=backend)


def test_unknown_backend_is_an_error_naming_it():
    g = Geometry.build([Circle((1.0, 0.0), 0.2)])
    with pytest.raises(ParameterError, match="backend 'cuda'.*auto, numba, numpy"):
        cast_scan([[0, 0]], [0.0], np.zeros(1), 5.0, g, backend="cuda")


def _python(code: str, **env: str) -> str:
    src = os.path.join(os.path.dirname(__file__), "..", "..", "src")
    e = {k: v for k, v in os.environ.items() if k != "SIDESTEP_KERNELS"}
    e.update(PYTHONPATH=os.path.abspath(src), **env)
    return subprocess.run(
        [sys.executable, "-c", code], env=e, capture_output=True, text=True, check=True
    ).stdout.strip()


CAST = (
    "import sys, numpy as np\nfrom sidestep.world.geometry import Circle, Geometry\n"
    "from sidestep.world.raycast import cast_scan\n"
    "g = Geometry.build([Circle((1.0, 0.0), 0.2)])\n"
    "r = cast_scan([[0, 0]], [0.0], np.linspace(-1, 1, 9), 5.0, g)\n"
)


def test_import_sidestep_and_the_numpy_path_do_not_import_numba():
    assert _python("import sys, sidestep; print('numba' in sys.modules)") == "False"
    out = _python(
        CAST + "print('numba' in sys.modules, round(float(r[0, 4]), 9))", SIDESTEP_KERNELS="numpy"
    )
    assert out == "False 0.8"


@pytest.mark.skipif(not numba_available(), reason="numba is not installed (the fast extra)")
def test_auto_uses_the_compiled_kernel():
    assert _python(CAST + "print('numba' in sys.modules, round(float(r[0, 4]), 9))") == "True 0.8"


def test_bad_environment_variable_is_named():
    out = _python(
        CAST.replace("r = cast_scan", "try:\n    cast_scan")
        + "except Exception as e:\n    print(e)\n",
        SIDESTEP_KERNELS="fortran",
    )
    assert out.startswith("environment variable SIDESTEP_KERNELS: unknown kernel backend 'fortran'")
