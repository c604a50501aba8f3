"""The capacity-1 delivery router: valid routes, their costs, optimality on small cases,
determinism, and how it reports what it cannot do."""

from __future__ import annotations

import itertools
import math
import random
import subprocess
import sys
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import pytest
from unified_planning.model import Problem

from activeobs.domains.library.synthetic import straight_line_travel, synthetic_library
from activeobs.domains.registry import make_domain
from activeobs.planning import FastDownwardPlanner
from activeobs.planning.routing import (
    HeldItem,
    Request,
    RouteResult,
    RouteStatus,
    Visit,
    VisitKind,
    routing_available,
    solve_deliveries,
)

pytestmark = pytest.mark.skipif(not routing_available(), reason="ortools is not installed")

Matrix = dict[tuple[str, str], float]


def _random_instance(n: int, seed: int) -> tuple[list[Request], Matrix]:
    """n requests between random points of a plane; travel time = distance."""
    rng = random.Random(seed)
    points = {"start": (rng.uniform(0, 50), rng.uniform(0, 50))}
    requests = []
    for k in range(n):
        pickup, drop = f"p{k}", f"d{k}"
        points[pickup] = (rng.uniform(0, 50), rng.uniform(0, 50))
        points[drop] = (rng.uniform(0, 50), rng.uniform(0, 50))
        requests.append(Request(f"item{k}", pickup, drop))
    matrix = {
        (a, b): math.dist(pa, pb) for (a, pa), (b, pb) in itertools.permutations(points.items(), 2)
    }
    return requests, matrix


def _route_cost(
    start: str,
    visits: Sequence[Visit],
    travel_s: Mapping[tuple[str, str], float],
    service_s: Callable[[Visit], float],
) -> int:
    """The route's cost recomputed from the matrix: every leg and visit rounded to deciseconds."""
    cost, here = 0, start
    for visit in visits:
        if visit.location != here:
            cost += round(travel_s[(here, visit.location)] * 10)
        cost += round(service_s(visit) * 10)
        here = visit.location
    return cost


def _assert_valid_route(
    result: RouteResult, requests: Sequence[Request], held: HeldItem | None = None
) -> None:
    """Each request picked up then dropped right after (capacity 1), exactly once, at its
    places; a held item dropped first."""
    assert result.status is RouteStatus.SOLVED, result.message
    visits = list(result.visits)
    if held is not None:
        assert visits[0] == Visit(VisitKind.DROP, held.item, held.drop)
        visits = visits[1:]
    assert len(visits) == 2 * len(requests)
    by_item = {r.item: r for r in requests}
    seen = []
    for pickup, drop in zip(visits[::2], visits[1::2], strict=True):
        request = by_item[pickup.item]
        assert pickup == Visit(VisitKind.PICKUP, request.item, request.pickup)
        assert drop == Visit(VisitKind.DROP, request.item, request.drop)
        seen.append(request.item)
    assert sorted(seen) == sorted(by_item)


def _service(visit: Visit) -> float:
    return 2.5 if visit.kind is VisitKind.PICKUP else 1.2


def test_a_route_is_valid_and_its_cost_is_the_sum_along_it() -> None:
    requests, matrix = _random_instance(25, seed=3)
    result = solve_deliveries("start", requests, matrix, service_s=_service)
    _assert_valid_route(result, requests)
    assert result.cost == _route_cost("start", result.visits, matrix, _service)
    assert result.solver == "ortools-routing" and not result.hit_time_limit
    assert result.solve_time_s > 0.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_small_routes_are_optimal(seed: int) -> None:
    requests, matrix = _random_instance(6, seed)
    result = solve_deliveries("start", requests, matrix, service_s=_service)
    _assert_valid_route(result, requests)
    best = min(
        _route_cost(
            "start",
            [
                v
                for r in order
                for v in (
                    Visit(VisitKind.PICKUP, r.item, r.pickup),
                    Visit(VisitKind.DROP, r.item, r.drop),
                )
            ],
            matrix,
            _service,
        )
        for order in itertools.permutations(requests)
    )
    assert result.cost == best


def test_a_held_item_is_dropped_first() -> None:
    requests, matrix = _random_instance(5, seed=4)
    held = HeldItem("carried", "d0")  # dropped where item0 goes too
    result = solve_deliveries("start", requests, matrix, held=held, service_s=_service)
    _assert_valid_route(result, requests, held)
    assert result.cost == _route_cost("start", result.visits, matrix, _service)


def test_the_same_problem_gives_the_same_route() -> None:
    requests, matrix = _random_instance(60, seed=5)
    first = solve_deliveries("start", requests, matrix, service_s=_service)
    second = solve_deliveries("start", requests, matrix, service_s=_service)
    assert first.visits == second.visits and first.cost == second.cost
    assert not first.hit_time_limit


def test_the_same_route_in_another_process() -> None:
    script = (
        "from tests.planning.test_routing import _random_instance, _service\n"
        "from activeobs.planning.routing import solve_deliveries\n"
        "requests, matrix = _random_instance(40, seed=6)\n"
        "r = solve_deliveries('start', requests, matrix, service_s=_service)\n"
        "print(r.cost, *(v.item for v in r.visits))\n"
    )
    root = Path(__file__).resolve().parents[2]
    run = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=root, check=True
    )
    requests, matrix = _random_instance(40, seed=6)
    here = solve_deliveries("start", requests, matrix, service_s=_service)
    assert run.stdout.split() == [str(here.cost), *(v.item for v in here.visits)]


def test_a_leg_without_a_path_is_never_taken() -> None:
    requests, matrix = _random_instance(6, seed=7)
    free = solve_deliveries("start", requests, matrix)
    # Forbid the leg the free route takes after its first drop.
    first_drop, next_pickup = free.visits[1].location, free.visits[2].location
    blocked = {**matrix, (first_drop, next_pickup): math.inf}
    result = solve_deliveries("start", requests, blocked)
    _assert_valid_route(result, requests)
    legs = list(itertools.pairwise(v.location for v in result.visits))
    assert (first_drop, next_pickup) not in legs
    assert free.cost is not None and result.cost is not None and result.cost >= free.cost


def test_a_request_without_a_path_is_infeasible() -> None:
    requests, matrix = _random_instance(3, seed=8)
    del matrix[("p1", "d1")]  # a missing pair is no path
    result = solve_deliveries("start", requests, matrix)
    assert result.status is RouteStatus.INFEASIBLE
    assert "item1" in result.message and result.visits == () and result.cost is None


def test_no_order_serving_all_is_infeasible() -> None:
    requests = [Request("a", "pa", "da"), Request("b", "pb", "db")]
    # From the start only pa is reachable, and from da nothing: b can never be served.
    matrix = {("start", "pa"): 1.0, ("pa", "da"): 1.0, ("pb", "db"): 1.0, ("db", "pa"): 1.0}
    result = solve_deliveries("start", requests, matrix)
    assert result.status is RouteStatus.INFEASIBLE
    assert result.visits == ()


def test_nothing_to_route() -> None:
    assert solve_deliveries("start", [], {}).visits == ()
    held = solve_deliveries("start", [], {("start", "t"): 1.5}, held=HeldItem("x", "t"))
    assert held.visits == (Visit(VisitKind.DROP, "x", "t"),)
    assert held.cost == 15


def test_a_tight_time_limit_is_reported() -> None:
    requests, matrix = _random_instance(150, seed=9)
    result = solve_deliveries("start", requests, matrix, time_limit_s=0.001)
    assert result.hit_time_limit
    if result.solved:
        _assert_valid_route(result, requests)
    else:
        assert result.status is RouteStatus.TIMEOUT


def test_bad_calls_are_rejected() -> None:
    requests, matrix = _random_instance(2, seed=10)
    with pytest.raises(ValueError, match="one request"):
        solve_deliveries("start", [*requests, requests[0]], matrix)
    with pytest.raises(ValueError, match="one request"):
        solve_deliveries("start", requests, matrix, held=HeldItem(requests[0].item, "d1"))
    with pytest.raises(ValueError, match="time_limit_s"):
        solve_deliveries("start", requests, matrix, time_limit_s=0.0)
    with pytest.raises(ValueError, match=">= 0 or inf"):
        solve_deliveries("start", requests, {**matrix, ("p0", "d0"): -1.0})


def test_the_router_matches_the_planner_on_library_deliveries() -> None:
    """Same costs as the library's PDDL (travel per trip and fetch/place durations, in
    deciseconds): the route costs what an optimal plan costs, and no more than the default
    planner's plan."""
    scenario = synthetic_library(5, seed=2)
    domain = make_domain(scenario)
    state, travel = domain.initial_state(), straight_line_travel(scenario)
    problem: Problem = domain.build_problem(state, travel)[0]
    durations = {VisitKind.PICKUP: "fetch", VisitKind.DROP: "place"}

    def service_s(visit: Visit) -> float:
        return domain.task_specs[durations[visit.kind]].nominal_duration_s or 0.0

    where = {f.args[0]: f.args[1] for f in state.facts if f.predicate == "on"}
    requests = [Request(g.args[0], where[g.args[0]], g.args[1]) for g in state.goals]
    route = solve_deliveries(
        "here", requests, lambda a, b: travel([(a, b)])[0], service_s=service_s
    )
    optimal = FastDownwardPlanner("optimal").solve(problem, 60.0)
    default = FastDownwardPlanner().solve(problem, 60.0)
    assert route.cost is not None and optimal.cost is not None and default.cost is not None
    assert route.cost == optimal.cost
    assert route.cost <= default.cost
