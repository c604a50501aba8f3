"""Plugins by name: one registry class for domains, schemes, simulators and planners.

An entry is a `module:attribute` string, imported the first time it is used (so that listing
plugins imports nothing), or an object given directly. Registries are instances, never global
state hidden in a module: the package keeps one per kind, and a test builds its own.
"""

from __future__ import annotations

import importlib
from typing import Generic, TypeVar, cast

from activeobs.core.errors import ActiveObsError

T = TypeVar("T")


class Registry(Generic[T]):
    """Name -> entry. `what` names the kind in messages ("domain", "simulator")."""

    def __init__(
        self, what: str, entries: dict[str, str | T] | None = None, *, lazy: bool = True
    ) -> None:
        """`lazy`: string entries are `module:attribute` to import; otherwise values."""
        self._what = what
        self._lazy = lazy
        self._entries: dict[str, str | T] = dict(entries or {})
        self._loaded: dict[str, T] = {}

    def register(self, name: str, entry: str | T, *, replace: bool = False) -> None:
        if name in self._entries and not replace:
            raise ValueError(f"a {self._what} named {name!r} is already registered")
        self._entries[name] = entry
        self._loaded.pop(name, None)

    def unregister(self, name: str) -> None:
        self._entries.pop(name, None)
        self._loaded.pop(name, None)

    def names(self) -> tuple[str, ...]:
        return tuple(sorted(self._entries))

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def get(self, name: str) -> T:
        """The entry for `name`, imported if it is a `module:attribute` string."""
        if name in self._loaded:
            return self._loaded[name]
        entry = self._entries.get(name)
        if entry is None:
            known = ", ".join(self.names()) or "none"
            raise ActiveObsError(f"unknown {self._what} {name!r}; known: {known}")
        if isinstance(entry, str) and self._lazy:
            value = cast(T, load_entry(entry, what=f"{self._what} {name!r}"))
        else:
            value = cast(T, entry)
        self._loaded[name] = value
        return value


def load_entry(entry: str, *, what: str) -> object:
    """Import `module:attribute`."""
    module_name, sep, attribute = entry.partition(":")
    if not sep or not module_name or not attribute:
        raise ActiveObsError(f"{what}: {entry!r} is not 'module:attribute'")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ActiveObsError(f"{what}: cannot import {module_name}: {exc}") from None
    try:
        return getattr(module, attribute)
    except AttributeError:
        raise ActiveObsError(f"{what}: {module_name} has no {attribute}") from None
