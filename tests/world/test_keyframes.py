"""The key-framed motion (``keyframes``): Gazebo classic's PoseAnimation, checked against values
worked out by hand from the spline's own formula, and its jump at the period through the
simulator's swept collision check."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from sidestep.cli import main
from sidestep.core.errors import ScenarioError
from sidestep.core.params import Invalid, validate
from sidestep.data import dynabarn_train
from sidestep.scenarios import load
from sidestep.world import MOTIONS, Keyframes
from sidestep.world.keyframes import catmull_rom_tangents

# four frames, open (the last is not the first), held from t = 3 to the period 4
OPEN = ((0.0, 0.0, 0.0), (1.0, 2.0, 0.0), (2.0, 2.0, 2.0), (3.0, 0.0, 2.0))
# the unit square, closed (the fifth frame is the first)
SQUARE = ((0.0, 0.0, 0.0), (1.0, 1.0, 0.0), (2.0, 1.0, 1.0), (3.0, 0.0, 1.0), (4.0, 0.0, 0.0))


def hermite(p0, p1, m0, m1, s):
    h = (2 * s**3 - 3 * s**2 + 1, -2 * s**3 + 3 * s**2, s**3 - 2 * s**2 + s, s**3 - s**2)
    return h[0] * np.array(p0) + h[1] * np.array(p1) + h[2] * np.array(m0) + h[3] * np.array(m1)


def test_registered_and_validated_from_a_mapping():
    assert MOTIONS.get("keyframes") is Keyframes
    m = validate(Keyframes, {"keyframes": [list(k) for k in OPEN], "period": 4})
    assert m.interpolation == "spline" and m.period == 4.0 and m.speed > 0


def test_a_hand_computed_hermite_point_of_a_four_frame_open_loop():
    m = Keyframes(keyframes=OPEN, period=4.0)
    # open spline: m0 = (p1 - p0)/2 = (1, 0), m1 = (p2 - p0)/2 = (1, 1),
    # m2 = (p3 - p1)/2 = (-1, 1), m3 = (p3 - p2)/2 = (-1, 0)
    np.testing.assert_allclose(
        catmull_rom_tangents(np.array(OPEN)[:, 1:]), [[1, 0], [1, 1], [-1, 1], [-1, 0]]
    )
    # t = 0.5, segment 0, s = 1/2: h = (1/2, 1/2, 1/8, -1/8):
    # (0, 0)/2 + (2, 0)/2 + (1, 0)/8 - (1, 1)/8 = (1, -1/8)
    np.testing.assert_allclose(m.position(0.5), [1.0, -0.125], atol=1e-12)
    # t = 1.25, segment 1, s = 1/4: h = (27/32, 5/32, 9/64, -3/64):
    # 27/32 (2, 0) + 5/32 (2, 2) + 9/64 (1, 1) - 3/64 (-1, 1) = (2.1875, 0.40625)
    np.testing.assert_allclose(m.position(1.25), [2.1875, 0.40625], atol=1e-12)
    # the velocity: P'(s)/Δt with P'(1/2) = 1.5 (p1 - p0) - 0.25 (m0 + m1) = (2.5, -0.25)
    np.testing.assert_allclose(m.velocity_at(0.5), [2.5, -0.25], atol=1e-12)
    # offsets are from the first frame (here the origin)
    np.testing.assert_allclose(m.offset(1.25), m.position(1.25))


def test_a_closed_loop_takes_its_end_tangents_across_the_seam():
    m = Keyframes(keyframes=SQUARE, period=4.0)
    # closed: m0 = m4 = (p1 - p3)/2 = (1/2, -1/2), m1 = (p2 - p0)/2 = (1/2, 1/2)
    np.testing.assert_allclose(
        m.position(0.5), hermite((0, 0), (1, 0), (0.5, -0.5), (0.5, 0.5), 0.5), atol=1e-12
    )
    np.testing.assert_allclose(m.position(0.5), [0.5, -0.125], atol=1e-12)
    # smooth across the seam: the same velocity just before and at the period
    np.testing.assert_allclose(m.velocity_at(4.0 - 1e-12), m.velocity_at(0.0), atol=1e-9)
    np.testing.assert_allclose(m.velocity_at(0.0), [0.5, -0.5])
    assert m.jump(3.9, 4.1) is None and not m.jumps


def test_it_passes_through_every_key_frame_of_the_dynabarn_worlds_at_its_time():
    worlds = json.loads(Path(dynabarn_train()).read_text())["worlds"]
    for w in list(worlds.values())[::3]:
        for o in w["obstacles"]:
            k = np.array(o["keyframes"])
            for kind in ("spline", "linear"):
                m = Keyframes(keyframes=o["keyframes"], period=o["period"], interpolation=kind)
                inner = k[:-1]  # the last frame is at t = period, where the loop restarts
                got = m.positions(inner[:, 0])
                np.testing.assert_allclose(got, inner[:, 1:], atol=1e-9)
                np.testing.assert_allclose(m.position(o["period"]), k[0, 1:], atol=1e-9)
                np.testing.assert_allclose(m.position(o["period"] - 1e-9), k[-1, 1:], atol=1e-6)


def test_the_jump_at_the_period_and_the_holds():
    m = Keyframes(keyframes=OPEN, period=4.0)
    np.testing.assert_allclose(m.position(3.0), [0.0, 2.0])
    np.testing.assert_allclose(m.position(3.7), [0.0, 2.0])  # waits at the last frame
    np.testing.assert_allclose(m.velocity_at(3.7), [0.0, 0.0])
    np.testing.assert_allclose(m.offset(4.0), [0.0, 0.0])  # back at the first
    np.testing.assert_allclose(m.offset(4.0 - 1e-12), [0.0, 2.0])
    np.testing.assert_allclose(m.offset(9.25), m.offset(1.25))  # it repeats
    assert m.jumps and m.jump(3.9, 4.0) == 4.0 and m.jump(4.0, 4.1) is None
    assert m.jump(7.95, 8.05) == pytest.approx(8.0)
    np.testing.assert_allclose(m.offset_side(4.0, 4.0, after=False), [0.0, 2.0])
    np.testing.assert_allclose(m.offset_side(4.0, 4.0, after=True), [0.0, 0.0])
    late = Keyframes(
        keyframes=((1.0, 3.0, 0.0), (2.0, 4.0, 0.0)), period=2.0, interpolation="linear"
    )
    np.testing.assert_allclose(late.position(0.5), [3.0, 0.0])  # waits for its first frame
    np.testing.assert_allclose(late.offset(1.5), [0.5, 0.0])


def test_linear_is_exact_between_frames():
    m = Keyframes(keyframes=OPEN, period=4.0, interpolation="linear")
    np.testing.assert_allclose(m.position(0.25), [0.5, 0.0])
    np.testing.assert_allclose(m.position(1.5), [2.0, 1.0])
    np.testing.assert_allclose(m.position(2.75), [0.5, 2.0])
    np.testing.assert_allclose(m.velocity_at(2.75), [-2.0, 0.0])
    assert m.speed == pytest.approx(2.0)


def test_the_fraction_is_of_time_not_of_arc_length():
    """ign-math6's Spline::Interpolate(k, s) evaluates segment k's cubic at s: on frames
    equally spaced on a circle every segment takes its time, but the speed along a segment is
    |P'(s)|/Δt, not constant."""
    n, r, dt = 8, 2.0, 1.0
    a = 2 * np.pi * np.arange(n + 1) / n
    frames = tuple((dt * i, r * np.cos(t), r * np.sin(t)) for i, t in enumerate(a))
    m = Keyframes(keyframes=frames, period=n * dt)
    pts = np.array(frames)[:, 1:]
    tan = catmull_rom_tangents(pts)  # closed: every tangent (p_{i+1} - p_{i-1})/2
    np.testing.assert_allclose(np.hypot(*tan.T), r * np.sin(2 * np.pi / n))
    at_frame = r * np.sin(2 * np.pi / n) / dt
    mid = 1.5 * (pts[1] - pts[0]) - 0.25 * (tan[0] + tan[1])  # P'(1/2)
    assert np.hypot(*m.velocity_at(0.0)) == pytest.approx(at_frame)
    assert np.hypot(*m.velocity_at(0.5)) == pytest.approx(np.hypot(*mid) / dt)
    assert np.hypot(*mid) / dt > 1.02 * at_frame  # faster mid-segment than at the frames
    # the analytic velocity is the derivative of the positions
    ts = np.linspace(0.01, 7.99, 400)
    fd = (m.positions(ts + 1e-6) - m.positions(ts - 1e-6)) / 2e-6
    np.testing.assert_allclose(fd, [m.velocity_at(t) for t in ts], atol=1e-5)


def test_speed_is_the_exact_maximum_along_the_path():
    worlds = json.loads(Path(dynabarn_train()).read_text())["worlds"]
    o = worlds["40"]["obstacles"][3]
    m = Keyframes(keyframes=o["keyframes"], period=o["period"])
    k = np.array(o["keyframes"])[:, 0]
    # every segment finely, from its first frame on (the speed jumps at a key frame: one
    # tangent, two segment times)
    ts = np.concatenate([np.linspace(a, b, 4001)[:-1] for a, b in itertools.pairwise(k)])
    v = np.hypot(*np.array([m.velocity_at(t) for t in ts]).T)
    assert v.max() <= m.speed * (1 + 1e-12) and v.max() >= 0.999 * m.speed
    assert np.allclose(m.positions(ts[::997]), [m.position(t) for t in ts[::997]])


@pytest.mark.parametrize(
    "frames, period, key, words",
    [
        ([[0, 0, 0], [2, 1, 0], [1, 2, 0]], 3, "keyframes", "times must increase: key frame 2"),
        ([[0, 0, 0]], 3, "keyframes", "at least 2"),
        ([[0, 0, 0], [2, 1, 0]], 1.5, "period", "at least the last key frame's time (2 s)"),
        ([[-1, 0, 0], [2, 1, 0]], 3, "keyframes", "≥ 0"),
    ],
)
def test_a_bad_key_frame_is_one_line_naming_the_file_and_key(tmp_path, frames, period, key, words):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(scenario(frames, period)))
    with pytest.raises(ScenarioError) as e:
        load(path)
    text = str(e.value)
    assert "\n" not in text and text.startswith(f"{path}: world.obstacles[0].motion.{key}: ")
    assert words in text


def test_a_shape_away_from_its_first_frame_is_refused(tmp_path):
    data = scenario([[0, 0, 3], [2, 1, 3]], 2)
    data["world"]["obstacles"][0]["circle"]["center"] = [0.5, 3.0]
    path = tmp_path / "off.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=r"motion: starts at \(0.0, 3.0\), not at"):
        load(path)


def scenario(frames, period, kind="spline"):
    x0, y0 = frames[0][1:]
    return {
        "world": {
            "obstacles": [
                {
                    "circle": {"center": [x0, y0], "radius": 0.3},
                    "motion": {
                        "type": "keyframes",
                        "period": period,
                        "keyframes": frames,
                        "interpolation": kind,
                    },
                }
            ]
        },
        "agents": [{"start": [-3, -2, 0], "goal": [3, -2]}],
        "sim": {"dt": 0.1, "t_max": 5},
    }


def test_a_yaml_scenario_loads_validates_against_the_schema_and_runs(tmp_path, capsys):
    data = scenario([[0, -2, 3], [1, 0, 2], [2, 2, 3], [4, -2, 3]], 4)
    data["sim"]["t_max"] = 20
    path = tmp_path / "kf.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["schema", "scenario"]) == 0
    schema = json.loads(capsys.readouterr().out)
    jsonschema.validate(yaml.safe_load(path.read_text()), schema)
    bad = yaml.safe_load(path.read_text())
    bad["world"]["obstacles"][0]["motion"]["interpolation"] = "cubic"
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)
    sc = load(path)
    m = sc.world().obstacles[0].motion
    assert isinstance(m, Keyframes)
    ep = sc.simulator("goal").run()[0]
    assert ep.status == "reached"
    np.testing.assert_allclose(sc.world().geometry(1.0).circles[0, :2], [0.0, 2.0])


# ------------------------------------------------------------------ the jump, swept
def stationary(frames, period, start, kind="spline"):
    data = scenario(frames, period, kind)
    data["agents"] = [
        {"start": [*start, 0.0], "goal": [start[0], start[1] - 5], "dynamics": {"max_speed": 0.001}}
    ]
    return data


def test_the_jump_sweeps_nothing(tmp_path):
    # the loop ends at (4, 0) and starts again at (-4, 0): the teleport crosses the robot at
    # (-3.2, 0), which the path itself never comes near
    data = stationary([[0, -4, 0], [0.5, -4, 3], [1.5, 4, 3], [2, 4, 0]], 2, (-3.2, 0.0))
    path = tmp_path / "cross.yaml"
    path.write_text(yaml.safe_dump(data))
    ep = load(path).simulator("goal").run()[0]
    assert ep.status == "timeout", ep.reason


def test_a_contact_just_before_the_jump_is_found(tmp_path):
    # the cylinder comes down onto the robot and touches it at t = 1.96 s, then jumps away
    # at the period, 2 s, at the end of the same step: far away by the step's end
    data = stationary([[0, 1, 3], [2, 1, 0.45]], 2, (1.0, 0.0), "linear")
    path = tmp_path / "hit.yaml"
    path.write_text(yaml.safe_dump(data))
    ep = load(path).simulator("goal").run()[0]
    assert ep.status == "collided"
    assert "collision at t=1.96" in ep.reason  # contact at 3 - 2.55 t / 2 = 0.5: t = 1.9608


def test_validation_errors_are_invalid_with_the_key():
    with pytest.raises(Invalid) as e:
        validate(
            Keyframes, {"keyframes": [[0, 0, 0], [1, 1, 1]], "period": 2, "interpolation": "cubic"}
        )
    assert e.value.path == "interpolation"
