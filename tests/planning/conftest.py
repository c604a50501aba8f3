"""Planning problems for the engine tests, built with the library domain."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from unified_planning.model import Problem

from activeobs.domains.definition import DomainDefinition
from activeobs.domains.library import LibraryDomain, PlanningState, library_domain_dir
from activeobs.domains.library.synthetic import straight_line_travel, synthetic_library
from activeobs.scenario import Scenario


@pytest.fixture(scope="session")
def definition() -> DomainDefinition:
    return DomainDefinition.load(library_domain_dir())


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
    """book_1 believed on a table that is not its goal: the domain only fetches from shelves."""
    domain = LibraryDomain(definition, library_scenario)
    state = PlanningState(
        robot_at="here",
        holding=None,
        book_places={"book_1": "table_1"},
        goals={"book_1": "table_4"},
    )
    return domain.build_problem(state, straight_line_travel(library_scenario))
