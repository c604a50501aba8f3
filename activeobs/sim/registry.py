"""Simulators by name, so a scenario can choose one ("world" is built in).

A simulator is a factory `Scenario -> SimBackend` (a class such as `WorldSim` is one),
registered as an object or as a `module:attribute` string that is imported on first use: listing
the simulators imports none of them. `activeobs.plugins.check_backend` checks a backend against
the contract the runtime relies on.
"""

from __future__ import annotations

from collections.abc import Callable

from activeobs.core.registry import Registry
from activeobs.scenario.schema import Scenario
from activeobs.sim.backend import SimBackend

SimFactory = Callable[[Scenario], SimBackend]

BUILTIN: dict[str, str | SimFactory] = {"world": "activeobs.sim.world_sim:WorldSim"}


class SimRegistry(Registry[SimFactory]):
    """Name -> factory. Use your own instance to keep a test's registrations isolated (a new
    one is empty; `DEFAULT_REGISTRY` holds the built-in simulators)."""

    def __init__(self, entries: dict[str, str | SimFactory] | None = None) -> None:
        super().__init__("simulator", entries)

    def make(self, name: str, scenario: Scenario) -> SimBackend:
        """A backend for `scenario` from the simulator registered as `name`; ActiveObsError
        naming the known simulators for a name nobody registered."""
        return self.get(name)(scenario)


DEFAULT_REGISTRY = SimRegistry(BUILTIN)


def register(name: str, factory: str | SimFactory, *, replace: bool = False) -> None:
    """Register `factory` (or its `module:attribute`) under `name` in the default registry."""
    DEFAULT_REGISTRY.register(name, factory, replace=replace)


def make(name: str, scenario: Scenario) -> SimBackend:
    """Build the simulator registered as `name` for `scenario`."""
    return DEFAULT_REGISTRY.make(name, scenario)


def names() -> tuple[str, ...]:
    return DEFAULT_REGISTRY.names()
