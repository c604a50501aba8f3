"""Simulators by name, so a scenario can choose one ("world" is built in)."""

from __future__ import annotations

from collections.abc import Callable

from activeobs.scenario.schema import Scenario
from activeobs.sim.backend import SimBackend
from activeobs.sim.world_sim import WorldSim

SimFactory = Callable[[Scenario], SimBackend]


class SimRegistry:
    """Name -> factory. Use your own instance to keep a test's registrations isolated."""

    def __init__(self) -> None:
        self._factories: dict[str, SimFactory] = {}

    def register(self, name: str, factory: SimFactory, *, replace: bool = False) -> None:
        if name in self._factories and not replace:
            raise ValueError(f"a simulator named {name!r} is already registered")
        self._factories[name] = factory

    def make(self, name: str, scenario: Scenario) -> SimBackend:
        try:
            factory = self._factories[name]
        except KeyError:
            known = ", ".join(sorted(self._factories)) or "none"
            raise ValueError(f"unknown simulator {name!r} (known: {known})") from None
        return factory(scenario)

    def names(self) -> tuple[str, ...]:
        return tuple(sorted(self._factories))


DEFAULT_REGISTRY = SimRegistry()
DEFAULT_REGISTRY.register("world", WorldSim)


def register(name: str, factory: SimFactory, *, replace: bool = False) -> None:
    """Register `factory` under `name` in the default registry."""
    DEFAULT_REGISTRY.register(name, factory, replace=replace)


def make(name: str, scenario: Scenario) -> SimBackend:
    """Build the simulator registered as `name` for `scenario`."""
    return DEFAULT_REGISTRY.make(name, scenario)


def names() -> tuple[str, ...]:
    return DEFAULT_REGISTRY.names()
