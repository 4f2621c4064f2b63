"""The bottom layer: the parameter model (``param()``, ``Spec``, validation, the JSON Schema,
the ``[target.]key=value`` grammar), the errors every layer raises, and the switch between
compiled and numpy kernels (``SIDESTEP_KERNELS``).

May import: numpy, pydantic, PyYAML, the standard library. Nothing of sidestep's.
"""

from __future__ import annotations

from .errors import ParameterError, ScenarioError, SidestepError

__all__ = ["ParameterError", "ScenarioError", "SidestepError"]
