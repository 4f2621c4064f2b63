"""The model-predictive family: the potential-field MPC (:mod:`.mpc`) on its optimal control
problem (:mod:`.problem`, CasADi), transcribed for IPOPT and its kin (:mod:`.ipopt`) or solved
by a Riccati–Newton method (:mod:`.ddp`), and MPPI (:mod:`.mppi`), sampled rollouts on the same
repulsive field."""

from __future__ import annotations

from .mpc import MPC, MPCConstrained, MPCConstrainedParams, MPCInfo, MPCParams
from .mppi import MPPI, MPPIInfo, MPPIParams
from .space_time import SpaceTime, SpaceTimeInfo, SpaceTimeParams

__all__ = [
    "MPC",
    "MPPI",
    "MPCConstrained",
    "MPCConstrainedParams",
    "MPCInfo",
    "MPCParams",
    "MPPIInfo",
    "MPPIParams",
    "SpaceTime",
    "SpaceTimeInfo",
    "SpaceTimeParams",
]
