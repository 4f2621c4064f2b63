"""Errors that name what is wrong: the file, the key path, the parameter."""

from __future__ import annotations


class SidestepError(Exception):
    """Base class: a user-facing error reported as one line, without a traceback."""


class ScenarioError(SidestepError):
    """A scenario file that does not validate; names the file and the key path."""

    def __init__(self, source: str, key: str, message: str) -> None:
        self.source, self.key, self.message = source, key, message
        where = f"{source}: {key}" if key else source
        super().__init__(f"{where}: {message}")


class ParameterError(SidestepError):
    """An unknown controller, an unknown parameter, or a parameter of the wrong type."""


class DependencyError(SidestepError, ImportError):
    """An optional dependency that is not installed; says which extra installs it."""


def require(module: str, extra: str, what: str) -> None:
    """Import ``module`` or raise :class:`DependencyError`: ``what`` needs it, and
    ``pip install "sidestep[extra]"`` installs it."""
    import importlib

    try:
        importlib.import_module(module)
    except ImportError as e:
        raise DependencyError(
            f"{what} needs {module}, which cannot be imported ({e}): "
            f'pip install "sidestep[{extra}]"'
        ) from None
