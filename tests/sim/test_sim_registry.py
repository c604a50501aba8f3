from __future__ import annotations

import pytest

from activeobs.scenario import Scenario
from activeobs.sim import LibrarySim, make
from activeobs.sim.registry import SimRegistry, names


def test_library_is_registered(library_scenario: Scenario) -> None:
    assert "library" in names()
    sim = make("library", library_scenario)
    assert isinstance(sim, LibrarySim)
    assert sim.now_s == 0.0


def test_unknown_and_duplicate_names(library_scenario: Scenario) -> None:
    registry = SimRegistry()
    with pytest.raises(ValueError, match=r"unknown simulator 'gazebo' \(known: none\)"):
        registry.make("gazebo", library_scenario)
    registry.register("mine", LibrarySim)
    with pytest.raises(ValueError, match="already registered"):
        registry.register("mine", LibrarySim)
    registry.register("mine", LibrarySim, replace=True)
    assert registry.names() == ("mine",)
    with pytest.raises(ValueError, match=r"known: library"):
        make("gazebo", library_scenario)
