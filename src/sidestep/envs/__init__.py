"""Gymnasium and PettingZoo environments on sidestep's worlds, and controllers as policies.

Importing this package registers ``sidestep/Navigate-v0`` with Gymnasium (it needs the
``envs`` extra: ``pip install "sidestep[envs]"``); Gymnasium ≥ 1.0 loads no plugins by itself,
so import it first, or name it in the id: ``gymnasium.make("sidestep.envs:sidestep/Navigate-v0")``.

- :class:`NavigateEnv` — one robot, one world (a scenario, a BARN world, a forest);
- :class:`NavigateVectorEnv` — N independent worlds stepped in one batched call;
- :class:`ParallelNavigateEnv` — a PettingZoo ``ParallelEnv`` of a multi-agent scenario;
- :class:`ControllerPolicy` — a registered controller as a policy of these environments.

Observation, action and reward: :mod:`sidestep.envs.spaces`; the worlds, the robot and the
lanes the environments share: :mod:`sidestep.envs.core`.

Layer: an adapter above bench. May import: every layer up to bench.
"""

from __future__ import annotations

from typing import Any

import gymnasium

from .navigate import NavigateEnv
from .policy import ControllerPolicy
from .spaces import ObservationScale, RewardWeights
from .vector import NavigateVectorEnv

ENV_ID = "sidestep/Navigate-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="sidestep.envs.navigate:NavigateEnv",
        vector_entry_point="sidestep.envs.vector:NavigateVectorEnv",
    )


def __getattr__(name: str) -> Any:
    if name == "ParallelNavigateEnv":  # PettingZoo is imported only when asked for
        from .multi import ParallelNavigateEnv

        return ParallelNavigateEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ENV_ID",
    "ControllerPolicy",
    "NavigateEnv",
    "NavigateVectorEnv",
    "ObservationScale",
    "ParallelNavigateEnv",
    "RewardWeights",
]
