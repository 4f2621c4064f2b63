"""``sidestep tune``: a controller's parameters searched with Optuna on training worlds, and
judged on validation worlds the tuner never saw.

    sidestep tune dwa barn --worlds 1-60 --trials 30 --out results/tune_dwa

The search space is what the controller's parameter model marks tunable (:mod:`.space`), the
worlds are split by a fixed rule and the objective is the BARN score or the success rate
(:mod:`.split`), the trials are asked and told one at a time and their runs go through the
benchmark's runner (:mod:`.study`; its progress line and best trial: :mod:`.progress`), and OUT
receives ``best.yaml``, ``summary.md`` and Optuna's figures (:mod:`.report`). Optuna is imported
by :mod:`.study`, :mod:`.progress` and :mod:`.report` only, when a tune runs (``pip install
'sidestep[tune]'``).

>>> from sidestep.tune import default_space
>>> [d.name for d in default_space("potential_field")]
['k_att', 'k_rep', 'rho_0', 'k_v', 'k_omega']

Layer: an adapter above bench. May import: every layer up to bench.
"""

from __future__ import annotations

from .space import Dim, default_space, read_space
from .split import OBJECTIVES, Split, split, world_key, world_u

__all__ = [
    "OBJECTIVES",
    "Dim",
    "Split",
    "default_space",
    "read_space",
    "split",
    "world_key",
    "world_u",
]
