from __future__ import annotations

import pytest

from activeobs.core.errors import ActiveObsError
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim, make
from activeobs.sim.registry import SimRegistry, names


def test_the_world_simulator_is_registered(library_scenario: Scenario) -> None:
    assert "world" in names()
    assert library_scenario.simulator == "world"
    sim = make(library_scenario.simulator, library_scenario)
    assert isinstance(sim, WorldSim)
    assert sim.now_s == 0.0


def test_unknown_and_duplicate_names(library_scenario: Scenario) -> None:
    registry = SimRegistry()
    with pytest.raises(ActiveObsError, match=r"unknown simulator 'gazebo'; known: none"):
        registry.make("gazebo", library_scenario)
    registry.register("mine", WorldSim)
    with pytest.raises(ValueError, match="already registered"):
        registry.register("mine", WorldSim)
    registry.register("mine", WorldSim, replace=True)
    assert registry.names() == ("mine",)
    with pytest.raises(ActiveObsError, match=r"unknown simulator 'gazebo'; known: world"):
        make("gazebo", library_scenario)
