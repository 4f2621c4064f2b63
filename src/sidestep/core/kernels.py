"""Which implementation the hot kernels run: compiled (numba, the ``fast`` extra) or numpy.
Each kernel with a compiled form has a private twin beside the module it speeds up
(``world/_raycast_jit.py`` beside ``world/raycast.py``, ``planning/_nf1_jit.py`` beside
``planning/nf1.py``, …), imported through :func:`compiled` on first use only, so that
``import sidestep`` never imports numba and one switch reaches every twin. Both forms compute
the same thing (tests hold them to the same reference, within stated rounding).

The choice: a call's ``backend`` argument where it has one, else the ``SIDESTEP_KERNELS``
environment variable (read once, at the first call): ``auto`` (the default: numba where it
imports, numpy otherwise), ``numba`` (an error without it) or ``numpy``. The same switch
reaches the C that the MPC's ``ddp`` solver compiles (``controllers/mpc/ddp_kernels.c`` and the
generated passes): ``numpy`` leaves it interpreted.
"""

from __future__ import annotations

import importlib
import os
from functools import lru_cache
from types import ModuleType

from .errors import ParameterError

BACKENDS = ("auto", "numba", "numpy")
ENV = "SIDESTEP_KERNELS"
_modules: dict[str, ModuleType | None] = {}


@lru_cache(maxsize=1)
def _env_backend() -> str:
    return os.environ.get(ENV, "auto")


def env_backend() -> str:
    """The backend ``$SIDESTEP_KERNELS`` names (read once): ``auto``, ``numba`` or ``numpy``.
    It reaches the C the MPC's ``ddp`` solver compiles too (:mod:`sidestep.controllers.mpc.codegen`):
    ``numpy`` leaves every kernel uncompiled."""
    return _env_backend()


def compiled(module: str, backend: str | None = None) -> ModuleType | None:
    """The compiled twin ``module`` (a full module name, ``"sidestep.world._raycast_jit"``) for
    ``backend``, or None for the numpy path."""
    name = _env_backend() if backend is None else backend
    if name == "numpy":
        return None
    if name not in ("auto", "numba"):
        where = f"environment variable {ENV}" if backend is None else "backend"
        raise ParameterError(
            f"{where}: unknown kernel backend {name!r}; one of {', '.join(BACKENDS)}"
        )
    if module not in _modules:
        try:
            _modules[module] = importlib.import_module(module)
        except ImportError:
            _modules[module] = None
    mod = _modules[module]
    if mod is None and name == "numba":
        raise ParameterError("kernel backend 'numba' needs numba: pip install 'sidestep[fast]'")
    return mod


def numba_available() -> bool:
    """Whether the compiled kernels import (numba installed and working)."""
    return compiled("sidestep.world._raycast_jit", "auto") is not None


__all__ = ["BACKENDS", "ENV", "compiled", "env_backend", "numba_available"]
