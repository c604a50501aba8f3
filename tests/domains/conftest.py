"""The library domain for the default scenario, a straight-line travel model, a planner."""

from __future__ import annotations

import pytest

from activeobs.domains.definition import DomainDefinition
from activeobs.domains.library import LibraryDomain, TravelCost, library_domain_dir
from activeobs.domains.library.synthetic import straight_line_travel
from activeobs.planning import FastDownwardPlanner
from activeobs.scenario import Scenario


@pytest.fixture(scope="session")
def definition() -> DomainDefinition:
    return DomainDefinition.load(library_domain_dir())


@pytest.fixture(scope="session")
def library(definition: DomainDefinition, library_scenario: Scenario) -> LibraryDomain:
    return LibraryDomain(definition, library_scenario)


@pytest.fixture(scope="session")
def travel(library_scenario: Scenario) -> TravelCost:
    return straight_line_travel(library_scenario)


@pytest.fixture(scope="session")
def planner() -> FastDownwardPlanner:
    return FastDownwardPlanner()
