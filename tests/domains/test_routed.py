"""Deliveries planned by the OR-Tools router: the same task steps a PDDL plan gives, at the
PDDL's cost or less, and Fast Downward for what the router cannot express."""

from __future__ import annotations

from typing import Any

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.domain.behaviors import TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import PlanningState
from activeobs.domains.library.synthetic import straight_line_travel, synthetic_library
from activeobs.domains.pddl import PddlDomain
from activeobs.domains.registry import make_domain
from activeobs.planning.engines import FastDownwardPlanner, make_planner
from activeobs.planning.routing import DeliveryRouter
from activeobs.scenario import Scenario, load_scenario, parse_scenario
from activeobs.scenario.loader import dump_scenario, resolve_scenario_path

TIMEOUT_S = 30.0


@pytest.fixture(scope="module")
def router() -> DeliveryRouter:
    planner = make_planner("ortools-routing")
    assert isinstance(planner, DeliveryRouter)
    return planner


def _scenario(name: str) -> Scenario:
    return load_scenario(resolve_scenario_path(name))


def _calls(steps: tuple[TaskStep, ...]) -> list[str]:
    return [f"{s.behavior}({', '.join(s.args)})" for s in steps]


def _plan(domain: PddlDomain, state: PlanningState, scenario: Scenario, planner: Any) -> Any:
    return domain.plan(
        state, straight_line_travel(scenario), planner, timeout_s=TIMEOUT_S, plan_id="p"
    )


def test_the_library_route_is_the_pddl_plan(library_scenario: Scenario, router: Any) -> None:
    domain = make_domain(library_scenario)
    state = domain.initial_state()
    routed = _plan(domain, state, library_scenario, router)
    planned = _plan(domain, state, library_scenario, FastDownwardPlanner("optimal"))
    assert routed.result.engine == "ortools-routing"
    assert routed.result.cost == planned.result.cost
    assert routed.steps == planned.steps  # the same steps: ids, preconditions, estimates


@pytest.mark.parametrize("n_books", [6, 12])
def test_routes_cost_no_more_than_the_default_planner(n_books: int, router: Any) -> None:
    scenario = synthetic_library(n_books, seed=3)
    domain = make_domain(scenario)
    state = domain.initial_state()
    routed = _plan(domain, state, scenario, router)
    planned = _plan(domain, state, scenario, FastDownwardPlanner())
    assert routed.result.solved and planned.result.solved
    assert routed.result.cost <= planned.result.cost
    # Every delivery once: a fetch at the book's place, then a place at its table.
    where = {f.args[0]: f.args[1] for f in state.facts if f.predicate == "on"}
    fetched = [s.args for s in routed.steps if s.behavior == "fetch"]
    placed = [s.args for s in routed.steps if s.behavior == "place"]
    assert sorted(fetched) == sorted(
        (b, where[b]) for b in where if any(g.args[0] == b for g in state.goals)
    )
    assert sorted(placed) == sorted(g.args for g in state.goals)


def test_a_warehouse_route_drives_to_each_visit(router: Any) -> None:
    scenario = _scenario("warehouse")
    domain = make_domain(scenario)
    routed = _plan(domain, domain.initial_state(), scenario, router)
    assert routed.result.engine == "ortools-routing" and routed.result.solved
    at = domain.here
    for step in routed.steps:
        if step.behavior == "drive":
            assert step.args[0] == at
            at = step.args[1]
        else:
            assert step.target_place == at, step  # picks and drops happen where the robot is


def test_unlocated_books_come_last_as_missing_steps(
    library_scenario: Scenario, router: Any
) -> None:
    domain = make_domain(library_scenario)
    initial = domain.initial_state()
    state = PlanningState(
        initial.robot_at,
        tuple(f for f in initial.facts if f.args[:1] != ("book_3",)),
        initial.goals,
        ("book_3",),
    )
    routed = _plan(domain, state, library_scenario, router)
    planned = _plan(domain, state, library_scenario, FastDownwardPlanner("optimal"))
    assert routed.steps == planned.steps
    missing = [s for s in routed.steps if s.missing]
    assert missing and all(s.missing == ("book_3",) for s in missing)
    assert routed.steps[-len(missing) - 2 :][-1].behavior == "place"
    assert "?" in missing[0].args


def test_a_held_book_is_put_down_first(library_scenario: Scenario, router: Any) -> None:
    domain = make_domain(library_scenario)
    initial = domain.initial_state()
    facts = [f for f in initial.facts if f.args[:1] != ("book_2",) and f.predicate != "hand-empty"]
    state = PlanningState("shelf_3", (*facts, Fact("holding", ("book_2",))), initial.goals)
    routed = _plan(domain, state, library_scenario, router)
    assert _calls(routed.steps)[:2] == ["goto_table(shelf_3, table_2)", "place(book_2, table_2)"]
    assert not any(s.behavior == "fetch" and s.args[0] == "book_2" for s in routed.steps)


def test_what_the_router_cannot_express_goes_to_fast_downward(
    library_scenario: Scenario, router: Any
) -> None:
    domain = make_domain(library_scenario)
    initial = domain.initial_state()
    # A goal that is no delivery: the robot's hand empty at the end.
    state = PlanningState(initial.robot_at, initial.facts, (*initial.goals, Fact("hand-empty", ())))
    outcome = _plan(domain, state, library_scenario, router)
    assert outcome.result.engine == "fast-downward" and outcome.result.solved
    # A domain with no routing section at all.
    hospital = _scenario("hospital")
    ward = make_domain(hospital)
    assert _plan(ward, ward.initial_state(), hospital, router).result.engine == "fast-downward"


def _with_planner(name: str, planner: str) -> str:
    return dump_scenario(_scenario(name)).replace("planner: fast-downward", f"planner: {planner}")


def test_a_scenario_chooses_the_router() -> None:
    scenario = parse_scenario(_with_planner("warehouse", "ortools-routing"))
    assert scenario.planner == "ortools-routing"


@pytest.mark.parametrize(
    ("name", "planner", "expected"),
    [
        (
            "hospital",
            "ortools-routing",
            "planner: ortools-routing plans deliveries, and the hospital domain declares none "
            "(no `routing` in its behaviors.yaml); use fast-downward",
        ),
        ("library", "ortools", "did you mean 'ortools-routing'?"),
    ],
)
def test_a_planner_the_domain_cannot_use_is_refused(name: str, planner: str, expected: str) -> None:
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(_with_planner(name, planner), "s.yaml")
    (problem,) = caught.value.problems
    assert expected in problem and problem.startswith("s.yaml:")
