"""The sensors' extension point: the :class:`SensorModel` protocol and the :data:`SENSORS`
registry.

A scenario file names a sensor by its key (``scan``, ``scan_front``, ``proximity``: the
registered name the key starts with) or by ``type`` (a registered name, or a user's class as
``package.module:Class``)::

    sensors:
      scan: {n_beams: 72}
      sonar: {type: mypkg.sensors:Sonar, cones: 8}
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..core.params import Spec, params_model
from ..core.registry import Registry


@params_model
class SensorModel(Spec):
    """Base of every sensor. An entry is a ``@params_model`` class whose fields are its settings
    (validated from the scenario file's mapping), and defines:

    - ``name`` (class attribute): its registered name, which a scenario's sensor key may start
      with (``scan``, ``scan_rear``);
    - ``reading`` (class attribute): the class of what it returns (a frozen dataclass of arrays:
      :class:`~sidestep.sensors.range.Scan`, :class:`~sidestep.sensors.range.Proximity`, …);
    - ``measure(world, pose, t=0.0, rng=None, agent_id=-1)``: the reading from ``pose``
      [x, y, θ] in ``world`` (a :class:`~sidestep.world.obstacles.World`, or the
      :class:`~sidestep.world.geometry.Geometry` of one at time ``t``), drawing any noise from
      ``rng`` (None: noiseless); ``agent_id`` is the measuring agent's own disc in the
      geometry, which it does not see. It returns new arrays: a reading holds no reference to
      the robot, the pose or the world, and the sensor keeps none of them either;
    - ``shape()``: the shape of each array field of its reading (None for a length that varies
      from reading to reading, e.g. the obstacles in range).

    The simulator hands a :class:`~sidestep.sensors.range.Scan` reading to a controller that
    reads ``scan`` and a :class:`~sidestep.sensors.range.Proximity` one to a controller that
    reads ``proximity``. The contract test (``tests/test_registries.py``) checks every entry.
    """

    name: ClassVar[str] = ""
    reading: ClassVar[type] = object

    def measure(
        self,
        world: Any,
        pose: np.ndarray,
        t: float = 0.0,
        rng: np.random.Generator | None = None,
        agent_id: int = -1,
    ) -> Any:
        raise NotImplementedError

    def shape(self) -> dict[str, tuple[int | None, ...]]:
        raise NotImplementedError


SENSORS: Registry[SensorModel] = Registry("sensor", SensorModel)
"""Every sensor by name (``scan``: :class:`~sidestep.sensors.range.RangeFinder`, ``proximity``:
:class:`~sidestep.sensors.range.ProximitySensor`, and those registered with
``@SENSORS.register``)."""


def sensor_for_key(key: str) -> type[SensorModel] | None:
    """The registered sensor a scenario's sensor key names without a ``type``: the longest
    registered name the key starts with, or None."""
    hits = [n for n in SENSORS.names() if key.startswith(n)]
    return SENSORS.get(max(hits, key=len)) if hits else None


__all__ = ["SENSORS", "SensorModel", "sensor_for_key"]
