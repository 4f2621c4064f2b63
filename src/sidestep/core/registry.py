"""The registries' machinery: every extension point (controllers, sensors, dynamics models, obstacle
motions, critics, bench suites) is a :class:`Registry` of classes by name.

A registry maps a name to a class that derives from the extension point's base. A user's class
joins one of two ways: by :meth:`Registry.register` (a decorator) in code that runs before it is
named, or by naming it ``package.module:Class`` wherever a name is taken (a scenario file, a
``--set`` item, ``make``), which imports the module and checks the class against the base.
A renamed entry keeps its old name for one release as an alias (``aliases``, old → new): looking
the old name up warns once (:func:`~sidestep.core.deprecation.renamed`) and gives the entry; the
listing (:meth:`Registry.names`) and the mapping show only the new names.

>>> from sidestep.core.registry import Registry
>>> class Critic: name = ""
>>> CRITICS = Registry("critic", Critic)
>>> @CRITICS.register
... class Heading(Critic): name = "heading"
>>> CRITICS.get("heading") is Heading
True
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from typing import Any, Generic, TypeVar

from .deprecation import renamed
from .errors import ParameterError

T = TypeVar("T")


class Registry(Generic[T]):
    """Classes of one extension point by name.

    ``kind`` names the extension point in errors ("controller", "sensor", …); ``base`` is the
    class every entry derives from; ``load`` (optional) imports the built-in entries on first use,
    so that importing the registry stays light; ``aliases`` maps deprecated old names to the new
    ones (:meth:`get` takes both)."""

    def __init__(
        self,
        kind: str,
        base: type[T],
        load: Callable[[], None] | None = None,
        aliases: Mapping[str, str] | None = None,
    ) -> None:
        self.kind = kind
        self.base = base
        self._load = load
        self._loaded = load is None
        self._entries: dict[str, type[T]] = {}
        self.aliases: dict[str, str] = dict(aliases or {})

    def _ensure(self) -> None:
        if not self._loaded:
            self._loaded = True
            assert self._load is not None
            self._load()

    def register(
        self,
        cls: type[T] | None = None,
        *,
        name: str | None = None,
    ) -> type[T] | Callable[[type[T]], type[T]]:
        """Register ``cls`` under ``name`` (default: its ``name`` attribute); usable as
        ``@registry.register`` or ``@registry.register(name="x")``. The same class defined again
        (its module reloaded) replaces itself; another class may not take a taken name."""

        def add(c: type[T]) -> type[T]:
            if not (isinstance(c, type) and issubclass(c, self.base)):
                raise TypeError(f"{c!r}: a {self.kind} derives from {self.base.__qualname__}")
            key = name or getattr(c, "name", "")
            if not key:
                raise TypeError(f"{c.__qualname__}: a {self.kind} needs a name")
            old = self._entries.get(key)
            if old is not None and (old.__module__, old.__qualname__) != (
                c.__module__,
                c.__qualname__,
            ):
                raise TypeError(
                    f"{self.kind} name {key!r} is already registered by "
                    f"{old.__module__}.{old.__qualname__}"
                )
            self._entries[key] = c
            return c

        return add if cls is None else add(cls)

    def resolve(self, name: str) -> str:
        """``name`` as it is registered: a deprecated old name (of :attr:`aliases`) gives its new
        one and warns once per process; any other name is itself."""
        new = self.aliases.get(name)
        return name if new is None else renamed(self.kind, name, new)

    def get(self, name: str) -> type[T]:
        """The class registered as ``name`` (or under a deprecated old name, which warns once),
        or the class ``package.module:Class`` names; an unknown name is an error that lists the
        known ones."""
        if ":" in name:
            return self._import(name)
        name = self.resolve(name)
        self._ensure()
        if name not in self._entries:
            raise ParameterError(
                f"unknown {self.kind} {name!r} (known: {', '.join(self.names())}; "
                f"or a class as package.module:Class)"
            )
        return self._entries[name]

    def _import(self, spec: str) -> type[T]:
        module, _, attr = spec.partition(":")
        try:
            obj = importlib.import_module(module)
        except ImportError as e:
            raise ParameterError(f"{self.kind} {spec!r}: cannot import {module!r} ({e})") from None
        cls: Any = obj
        for part in attr.split("."):
            cls = getattr(cls, part, None)
            if cls is None:
                raise ParameterError(f"{self.kind} {spec!r}: {module!r} has no {attr!r}")
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            raise ParameterError(f"{self.kind} {spec!r}: not a {self.base.__qualname__} class")
        return cls

    def names(self) -> list[str]:
        """Every registered name, sorted."""
        self._ensure()
        return sorted(self._entries)

    def name_of(self, cls: type) -> str | None:
        """The name ``cls`` is registered under, or None."""
        self._ensure()
        return next((k for k, c in self._entries.items() if c is cls), None)

    def pop(self, name: str, default: object = None) -> object:
        """Remove ``name`` (a test's temporary entry); ``default`` where it is not registered."""
        self._ensure()
        return self._entries.pop(name, default)

    def keys(self) -> list[str]:
        return self.names()

    def values(self) -> list[type[T]]:
        return [c for _, c in self.items()]

    def __getitem__(self, name: str) -> type[T]:
        """The class registered as ``name`` (a :class:`KeyError` where none is, as a mapping)."""
        self._ensure()
        return self._entries[name]

    def items(self) -> list[tuple[str, type[T]]]:
        self._ensure()
        return sorted(self._entries.items())

    def __contains__(self, name: object) -> bool:
        self._ensure()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        self._ensure()
        return len(self._entries)


__all__ = ["Registry"]
