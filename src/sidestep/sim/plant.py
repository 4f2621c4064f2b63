"""The plant of a run: everything between a controller's command and the robot's motion, and
between the robot and what its controller is told — the actuators, the localisation, the
scanner's clock, and whether the controller's compute time costs time.

A :class:`PlantConfig` is one of the named presets (``ideal``, ``jackal``: the YAML files of
``sim/presets/``, each figure beside its source), a user's YAML file of the same keys, and keys
over it. ``ideal`` — the default — is the loop of the papers: the command applies at once, the
pose is exact, the scan is taken in an instant, compute is free; its runs are the runs
sidestep has always made, bit for bit.

    sidestep run corridor --plant jackal --set plant.latency=0.1
    sidestep bench barn -c mppi --plant my_robot.yaml --set plant.pose_noise_xy=0.05

In a scenario file: ``plant: {preset: jackal, latency: 0.1}``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from ..controllers.observation import PlantModel
from ..core.errors import ParameterError
from ..core.overrides import load_yaml
from ..core.params import Spec, param, params_model, validate

INF = float("inf")
# the keys only the mujoco engine reads
PHYSICS = {"mass", "wheel_radius", "track", "friction", "timestep", "motor_gain"}


@params_model
class PlantConfig(Spec):
    """The plant's figures (:mod:`sidestep.sim.plant`); every default is the ideal loop's."""

    name: str = param("ideal", "the preset these figures came from (for the records)")
    time_constant: float = param(
        0.0, "τ of the actuators' first-order response u̇ = (u_cmd − u)/τ (s); 0: none", ge=0
    )
    max_accel: float = param(
        INF, "linear acceleration limit the plant enforces (m/s²)", gt=0, allow_inf=True
    )
    max_angular_accel: float = param(
        INF, "angular acceleration limit the plant enforces (rad/s²)", gt=0, allow_inf=True
    )
    max_jerk: float = param(INF, "linear jerk limit (m/s³)", gt=0, allow_inf=True)
    max_angular_jerk: float = param(INF, "angular jerk limit (rad/s³)", gt=0, allow_inf=True)
    latency: float = param(
        0.0, "command latency (s): a command computed at t applies at t + latency", ge=0
    )
    jitter: float = param(
        0.0,
        "control-period jitter (s): each command applies a further U(0, jitter) s late, so "
        "the periods between commands scatter around dt; less than dt",
        ge=0,
    )
    substep: float = param(
        0.01, "the plant's integration step (s) where the actuators have a response", gt=0
    )
    odom_noise: float = param(
        0.0, "odometry translation error α_d (fraction of the distance, 1σ)", ge=0
    )
    odom_turn_noise: float = param(
        0.0, "odometry rotation error α_θ (fraction of the rotation, 1σ)", ge=0
    )
    pose_noise_xy: float = param(0.0, "white noise σ of the pose estimate's position (m)", ge=0)
    pose_noise_theta: float = param(0.0, "white noise σ of the pose estimate's heading (rad)", ge=0)
    pose_delay: float = param(0.0, "age of the pose estimate the controller gets (s)", ge=0)
    scan_rate: float | None = param(
        None, "every range finder's scan rate (Hz); none: each sensor's own", gt=0
    )
    scan_sweep: bool | None = param(
        None, "every range finder's motion distortion (a rotating sweep); none: each sensor's own"
    )
    scan_noise: float | None = param(
        None, "every range finder's range noise σ (m); none: each sensor's own", ge=0
    )
    scan_dropout: float | None = param(
        None, "every range finder's dropout probability; none: each sensor's own", ge=0, le=1
    )
    charge_compute: bool = param(
        False,
        "a command applies only after the controller's measured compute time, rounded up to "
        "the next step, and the controller computes again only then",
    )

    engine: Literal["kinematic", "mujoco"] = param(
        "kinematic",
        "what moves the robot: kinematic (its dynamics model, exactly) or mujoco (a "
        "differential drive on MuJoCo's physics, sidestep.sim.mujoco_plant; the mujoco extra)",
    )
    # the MuJoCo engine's robot; the defaults are the Clearpath Jackal's (presets/mujoco.yaml)
    mass: float = param(17.0, "the robot's mass (kg; mujoco engine)", gt=0)
    wheel_radius: float = param(0.098, "drive wheel radius r (m; mujoco engine)", gt=0)
    track: float = param(0.37559, "distance b between the drive wheels (m; mujoco engine)", gt=0)
    friction: float = param(
        1.0, "sliding friction coefficient of the wheels on the floor (mujoco engine)", gt=0
    )
    timestep: float = param(
        0.002, "the physics step (s; mujoco engine): dt must be a multiple of it", gt=0
    )
    motor_gain: float = param(
        5.0,
        "k_v of the wheels' velocity actuators, torque = k_v (ω_cmd − ω) (N·m·s/rad; mujoco engine)",
        gt=0,
    )

    @property
    def ideal(self) -> bool:
        """Whether this is the ideal loop (every figure at its default; the physics engine's
        figures count only on that engine)."""
        base = PlantConfig()
        skip = {"name", "substep"} | (PHYSICS if self.engine == "kinematic" else set())
        return all(
            getattr(self, f.name) == getattr(base, f.name)
            for f in dataclasses.fields(self)
            if f.name not in skip
        )

    def model(self) -> PlantModel | None:
        """What this plant declares to its controller (the observation's ``plant``): its
        latency, pose delay, charging, time constant, limits and pose noise; None for the
        ideal loop."""
        if self.ideal:
            return None
        return PlantModel(
            latency=self.latency,
            pose_delay=self.pose_delay,
            charged=self.charge_compute,
            time_constant=self.time_constant,
            max_accel=self.max_accel,
            max_angular_accel=self.max_angular_accel,
            max_jerk=self.max_jerk,
            max_angular_jerk=self.max_angular_jerk,
            substep=self.substep,
            pose_noise_xy=self.pose_noise_xy,
            pose_noise_theta=self.pose_noise_theta,
        )

    def scan_keys(self) -> dict[str, Any]:
        """The range finder settings this plant replaces (its ``scan_*`` keys that are set)."""
        keys = {
            "rate": self.scan_rate,
            "sweep": self.scan_sweep,
            "noise_std": self.scan_noise,
            "dropout": self.scan_dropout,
        }
        return {k: v for k, v in keys.items() if v is not None}


def presets() -> list[str]:
    """The names of the built-in presets."""
    files = resources.files("sidestep.sim").joinpath("presets").iterdir()
    return sorted(f.name.removesuffix(".yaml") for f in files if f.name.endswith(".yaml"))


def preset_values(preset: str) -> dict[str, Any]:
    """The keys of ``preset``: a built-in name or a YAML file's path (its ``plant`` mapping,
    or the whole file). A file may itself start from a preset (``preset: jackal``)."""
    if preset in presets():
        text = resources.files("sidestep.sim").joinpath("presets", f"{preset}.yaml").read_text()
        where, name = f"plant preset {preset!r}", preset
    else:
        p = Path(preset)
        if not p.is_file():
            raise ParameterError(
                f"--plant {preset!r}: neither a preset ({', '.join(presets())}) nor a YAML file"
            )
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise ParameterError(f"--plant {p}: cannot read ({e})") from None
        where, name = f"--plant {p}", p.stem
    try:
        data = load_yaml(text) or {}
    except Exception as e:
        raise ParameterError(f"{where}: not valid YAML ({getattr(e, 'problem', e)})") from None
    if isinstance(data, Mapping) and isinstance(data.get("plant"), Mapping):
        data = data["plant"]
    if not isinstance(data, Mapping):
        raise ParameterError(f"{where}: must be a mapping of plant keys")
    values = dict(data)
    base = values.pop("preset", None)
    if base is not None:
        if base == preset:
            raise ParameterError(f"{where}: preset: {base!r} names itself")
        values = {**preset_values(str(base)), **values}
    values["name"] = data.get("name", name)  # the file's own name, not its base preset's
    return values


def make_plant(
    preset: str | None = None, keys: Mapping[str, Any] | None = None, where: str = "plant"
) -> PlantConfig:
    """The plant of ``preset`` (None: ``ideal``) with ``keys`` over it (a ``preset`` key among
    them names the preset), validated. A preset that cannot be read is a
    :class:`ParameterError`; a bad key an :class:`Invalid` naming ``where`` and the key."""
    keys = dict(keys or {})
    preset = str(keys.pop("preset", None) or preset or "ideal")
    values = {**preset_values(preset), **keys}
    return validate(PlantConfig, values, where)


__all__ = ["PlantConfig", "make_plant", "preset_values", "presets"]
