"""Planning problems for the engine tests, built with the library domain."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest
from unified_planning.model import Problem

from activeobs.domains.definition import DomainDefinition
from activeobs.domains.library import LibraryDomain, PlanningState, library_domain_dir
from activeobs.domains.library.synthetic import straight_line_travel, synthetic_library
from activeobs.scenario import Scenario, default_scenario_path, load_scenario


@pytest.fixture(scope="session")
def definition() -> DomainDefinition:
    return DomainDefinition.load(library_domain_dir())


def default_library_problem() -> Problem:
    """The default scenario's three deliveries from its prior knowledge (also for scripts)."""
    scenario = load_scenario(default_scenario_path())
    domain = LibraryDomain.from_scenario(scenario)
    return domain.build_problem(domain.initial_state(), straight_line_travel(scenario))


@pytest.fixture(scope="session")
def library_problem(library_scenario: Scenario, definition: DomainDefinition) -> Problem:
    """The default scenario's three deliveries from its prior knowledge."""
    domain = LibraryDomain(definition, library_scenario)
    return domain.build_problem(domain.initial_state(), straight_line_travel(library_scenario))


SyntheticProblem = Callable[[int], Problem]


@pytest.fixture(scope="session")
def synthetic_problem(definition: DomainDefinition) -> SyntheticProblem:
    """Deliveries of n books in a generated library, from its prior knowledge."""

    def build(n_books: int) -> Problem:
        scenario = synthetic_library(n_books, seed=1)
        domain = LibraryDomain(definition, scenario)
        return domain.build_problem(domain.initial_state(), straight_line_travel(scenario))

    return build


@pytest.fixture(scope="session")
def unsolvable_problem(library_scenario: Scenario, definition: DomainDefinition) -> Problem:
    """book_1 to deliver with no path anywhere: every trip's travel time is infinite."""
    domain = LibraryDomain(definition, library_scenario)
    state = PlanningState(
        robot_at="here",
        holding=None,
        book_places={"book_1": "shelf_1"},
        goals={"book_1": "table_4"},
    )
    return domain.build_problem(state, lambda origin, destination: math.inf)
