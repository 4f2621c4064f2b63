"""The schema of a scenario file: one pydantic model per key (see :mod:`sidestep.core.params`);
``sidestep schema scenario`` prints it as JSON Schema."""

from __future__ import annotations

from typing import Annotated, Any, Literal

import pydantic

from ..controllers.safety import SafetyParams
from ..core.params import Spec, param, params_model
from ..sim.loop import SimConfig

Vec2 = tuple[float, float]
Box = tuple[float, float, float, float]
Positive = Annotated[float, pydantic.Field(gt=0)]
MAX_DISCS = 10_000  # random discs per entry: more is a typo, and placing them would hang


# --------------------------------------------------------------------------------- schema
@params_model
class RectangleSpec(Spec):
    center: Vec2 = param(..., "centre (m)")
    size: tuple[Positive, Positive] = param((1.0, 1.0), "width and height (m)")
    angle: float = param(0.0, "rotation about the centre (rad)")


@params_model
class PolygonSpec(Spec):
    vertices: tuple[Vec2, ...] = param(..., "vertices [[x, y], ...] (m), convex or not", min_length=3)


@params_model
class CircleSpec(Spec):
    center: Vec2 = param(..., "centre (m)")
    radius: float = param(0.5, "radius (m)", gt=0)


@params_model
class MotionSpec(Spec):
    velocity: Vec2 | None = param(None, "constant velocity (m/s)")
    waypoints: tuple[Vec2, ...] | None = param(None, "a loop of offsets from the start (m)",
                                               min_length=1)
    speed: float = param(0.0, "speed along the waypoint loop (m/s)", ge=0)


@params_model
class ObstacleSpec(Spec):
    rectangle: RectangleSpec | None = param(None, "a rectangle")
    polygon: PolygonSpec | None = param(None, "a polygon")
    circle: CircleSpec | None = param(None, "a circle")
    margin: float | None = param(None, "safety margin (m); none: the world's", ge=0)
    motion: MotionSpec | None = param(None, "how it moves; none: static")


@params_model
class RandomDiscsSpec(Spec):
    count: int = param(20, "number of discs", ge=0, le=MAX_DISCS)
    radius: tuple[Positive, Positive] = param((0.15, 0.35), "radius range [low, high] (m)")
    region: Box = param((-3.0, -3.0, 3.0, 3.0), "region [xmin, ymin, xmax, ymax] (m)")
    seed: int | None = param(None, "seed of the draw; none: from the run's seed", ge=0)
    clearance: float = param(0.5, "free radius kept around every start and goal (m)", ge=0)
    min_gap: float = param(0.05, "smallest free gap between two discs (m)", ge=0)


@params_model
class BarnSpec(Spec):
    file: str = param(..., "a BARN .npz file, relative to the scenario file")
    index: int = param(0, "the world's position in the file", ge=0)


@params_model
class WorldSpec(Spec):
    margin: float = param(0.0, "default safety margin (m)", ge=0)
    bounds: Box | None = param(None, "[xmin, ymin, xmax, ymax] (m)")
    obstacles: tuple[ObstacleSpec, ...] = param((), "static and moving obstacles")
    random_discs: tuple[RandomDiscsSpec, ...] = param((), "random disc forests")
    barn: BarnSpec | None = param(None, "obstacles of a BARN world")


@params_model
class ControllerSpec(Spec):
    name: str = param("potential_field", "a registered controller (sidestep controllers)")
    params: dict[str, Any] = param({}, "its parameters (sidestep controllers NAME)")


@params_model
class AgentFileSpec(Spec):
    start: tuple[float, ...] = param(..., "[x, y] or [x, y, θ] (m, rad)", min_length=2,
                                     max_length=3)
    goal: Vec2 = param(..., "[x, y] (m)")
    name: str = param("", "agent name; default robot, robot0, robot1, ...")
    radius: float = param(0.2, "body radius (m)", gt=0)
    goal_tolerance: float = param(0.1, "goal reached within this distance (m)", gt=0)
    dynamics: dict[str, Any] = param({}, "model: unicycle | single_integrator | "
                                     "differential_drive | bicycle, and its limits")
    sensors: dict[str, dict[str, Any] | None] = param(
        {}, "scan*: a RangeFinder, proximity*: a ProximitySensor")
    controller: ControllerSpec | None = param(None, "this agent's controller; none: the file's")
    map: Literal["world"] | None = param(
        None, "'world': the static obstacles are known in advance and given as Observation.map"
    )


@params_model
class ScenarioFile(Spec):
    agents: tuple[AgentFileSpec, ...] = param(..., "the robots", min_length=1)
    name: str = param("", "scenario name; default the file's stem")
    description: str = param("", "one line")
    world: WorldSpec = param(WorldSpec(), "the obstacles")
    controller: ControllerSpec = param(ControllerSpec(), "default controller of every agent")
    sim: SimConfig = param(SimConfig(), "simulation settings")
    safety: SafetyParams | None = param(
        None, "a collision monitor over every agent's controller ({} for its defaults; "
        "sidestep schema scenario lists its keys); none: off")
