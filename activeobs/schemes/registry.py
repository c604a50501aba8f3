"""Schemes by name. A user registers their own with `register_scheme`."""

from __future__ import annotations

from collections.abc import Callable

from activeobs.core.errors import ActiveObsError
from activeobs.schemes.active import ActiveScheme
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.baselines import AccompanyingScheme, OracleScheme, ReactiveScheme

SchemeFactory = Callable[[], ObservationScheme]

_BUILTIN: dict[str, SchemeFactory] = {
    "active": ActiveScheme,
    "reactive": ReactiveScheme,
    "accompanying": AccompanyingScheme,
    "oracle": OracleScheme,
}


class SchemeRegistry:
    def __init__(self) -> None:
        self._factories: dict[str, SchemeFactory] = dict(_BUILTIN)

    def register(self, name: str, factory: SchemeFactory) -> None:
        if name in self._factories:
            raise ValueError(f"scheme {name!r} is already registered")
        self._factories[name] = factory

    def get(self, name: str) -> ObservationScheme:
        try:
            return self._factories[name]()
        except KeyError:
            known = ", ".join(sorted(self._factories))
            raise ActiveObsError(f"unknown scheme {name!r}; known schemes: {known}") from None

    def names(self) -> tuple[str, ...]:
        return tuple(sorted(self._factories))


DEFAULT_REGISTRY = SchemeRegistry()


def register_scheme(name: str, factory: SchemeFactory) -> None:
    DEFAULT_REGISTRY.register(name, factory)


def get_scheme(name: str) -> ObservationScheme:
    return DEFAULT_REGISTRY.get(name)


def available_schemes() -> tuple[str, ...]:
    return DEFAULT_REGISTRY.names()
