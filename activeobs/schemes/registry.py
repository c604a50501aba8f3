"""Schemes by name. A user registers their own with `register_scheme`."""

from __future__ import annotations

from collections.abc import Callable

from activeobs.core.errors import ActiveObsError
from activeobs.schemes.active import ActiveScheme
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.baselines import AccompanyingScheme, OracleScheme, ReactiveScheme
from activeobs.schemes.options import canonical_spec, parse_spec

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

    def unregister(self, name: str) -> None:
        self._factories.pop(name, None)

    def get(self, spec: str) -> ObservationScheme:
        """A fresh scheme for `spec`: a registered name, optionally with options (see
        `activeobs.schemes.options`). Its `name` is the spec in canonical form."""
        name, options = parse_spec(spec)
        factory = self._factories.get(name)
        if factory is None:
            known = ", ".join(sorted(self._factories))
            raise ActiveObsError(f"unknown scheme {name!r}; known schemes: {known}")
        scheme = factory()
        options.apply(scheme)
        scheme.name = canonical_spec(name, options)
        return scheme

    def names(self) -> tuple[str, ...]:
        return tuple(sorted(self._factories))


DEFAULT_REGISTRY = SchemeRegistry()


def register_scheme(name: str, factory: SchemeFactory) -> None:
    DEFAULT_REGISTRY.register(name, factory)


def unregister_scheme(name: str) -> None:
    DEFAULT_REGISTRY.unregister(name)


def get_scheme(name: str) -> ObservationScheme:
    return DEFAULT_REGISTRY.get(name)


def available_schemes() -> tuple[str, ...]:
    return DEFAULT_REGISTRY.names()


def scheme_list(text: str, *, option: str = "--schemes") -> list[str]:
    """A comma-separated list of scheme specs, each checked, in canonical form, without
    repeats. Specs with options separate their options with ',' too, so schemes are split at
    ',' followed by a registered name; use ';' to be explicit."""
    parts = [p.strip() for p in text.replace(";", "\0").split("\0")] if ";" in text else None
    if parts is None:
        parts = []
        for piece in (p.strip() for p in text.split(",")):
            if not piece:
                continue
            name = piece.partition(":")[0]
            if parts and "=" in piece and name not in DEFAULT_REGISTRY.names():
                parts[-1] += "," + piece  # another option of the previous spec
            else:
                parts.append(piece)
    specs = []
    for part in filter(None, parts):
        try:
            specs.append(get_scheme(part).name)
        except ActiveObsError as exc:
            raise ActiveObsError(f"{option}: {exc}") from None
    if not specs:
        known = ", ".join(available_schemes())
        raise ActiveObsError(f"{option}: no scheme given; expected a list of: {known}")
    return list(dict.fromkeys(specs))


# What `activeobs experiment --ablation` runs: the paper's rule, the on-the-way heuristic off and
# swept, and the baselines given active's planning, so that the comparison isolates observation.
ABLATION = (
    "active",
    "active:admission=paper",
    "active:on_the_way=false",
    "active:max_detour_s=0",
    "active:max_detour_s=10",
    "active:max_detour_s=18",
    "active:max_detour_s=30",
    "active:max_detour_s=60",
    "reactive",
    "reactive:negative_knowledge=true,replan_missing=true",
    "accompanying",
    "accompanying:negative_knowledge=true,replan_missing=true",
    "oracle",
)
