"""The library domain for the default scenario, a straight-line travel model, a planner."""

from __future__ import annotations

import pytest

from activeobs.domain.interface import Travel
from activeobs.domains.definition import DomainDefinition
from activeobs.domains.library.synthetic import straight_line_travel
from activeobs.domains.pddl import PddlDomain
from activeobs.domains.registry import domain_folder, make_domain
from activeobs.planning import FastDownwardPlanner
from activeobs.scenario import Scenario


@pytest.fixture(scope="session")
def definition() -> DomainDefinition:
    return DomainDefinition.load(domain_folder("library"))


@pytest.fixture(scope="session")
def library(library_scenario: Scenario) -> PddlDomain:
    return make_domain(library_scenario)


@pytest.fixture(scope="session")
def travel(library_scenario: Scenario) -> Travel:
    return straight_line_travel(library_scenario)


@pytest.fixture(scope="session")
def planner() -> FastDownwardPlanner:
    return FastDownwardPlanner()
