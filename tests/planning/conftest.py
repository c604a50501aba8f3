"""Planning problems for the engine tests, built with the library domain."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import pytest
from unified_planning.model import Problem

from activeobs.domain.facts import Fact
from activeobs.domain.interface import PlanningState
from activeobs.domains.library.synthetic import straight_line_travel, synthetic_library
from activeobs.domains.pddl import PddlDomain
from activeobs.domains.registry import make_domain
from activeobs.scenario import Scenario, default_scenario_path, load_scenario


def _problem(domain: PddlDomain, state: PlanningState, scenario: Scenario) -> Problem:
    problem, _ = domain.build_problem(state, straight_line_travel(scenario))
    return problem


def default_library_problem() -> Problem:
    """The default scenario's three deliveries from its prior knowledge (also for scripts)."""
    scenario = load_scenario(default_scenario_path())
    domain = make_domain(scenario)
    return _problem(domain, domain.initial_state(), scenario)


@pytest.fixture(scope="session")
def library_domain(library_scenario: Scenario) -> PddlDomain:
    return make_domain(library_scenario)


@pytest.fixture(scope="session")
def library_problem(library_scenario: Scenario, library_domain: PddlDomain) -> Problem:
    """The default scenario's three deliveries from its prior knowledge."""
    return _problem(library_domain, library_domain.initial_state(), library_scenario)


SyntheticProblem = Callable[[int], Problem]


@pytest.fixture(scope="session")
def synthetic_problem() -> SyntheticProblem:
    """Deliveries of n books in a generated library, from its prior knowledge."""

    def build(n_books: int) -> Problem:
        scenario = synthetic_library(n_books, seed=1)
        domain = make_domain(scenario)
        return _problem(domain, domain.initial_state(), scenario)

    return build


def _nowhere(pairs: Sequence[tuple[str, str]]) -> list[float]:
    return [math.inf] * len(pairs)


@pytest.fixture(scope="session")
def unsolvable_problem(library_domain: PddlDomain) -> Problem:
    """book_1 to deliver with no path anywhere: every trip's travel time is infinite."""
    state = PlanningState(
        robot_at="here",
        facts=(Fact("on", ("book_1", "shelf_1")), Fact("hand-empty", ())),
        goals=(Fact("on", ("book_1", "table_4")),),
    )
    problem, _ = library_domain.build_problem(state, _nowhere)
    return problem
