"""Pickup-and-delivery with capacity 1, solved as a routing problem by OR-Tools.

A robot that carries one object at a time serves each request as pickup then drop, with
nothing in between: the order of requests is all there is to choose, and the cost of serving
request b after request a is travel(drop of a, pickup of b) plus b's own pickup-to-drop trip
and service times. That is an asymmetric travelling-salesman path from the start, which
OR-Tools' routing solver handles in milliseconds for hundreds of requests where a classical
planner takes minutes (benchmarks/bench_planning.py). The module knows nothing of any domain:
the domain layer turns requests into calls and visits into its own steps.

ortools is imported on the first `solve_deliveries` call that needs it (0.1 s).
"""

from __future__ import annotations

import importlib.util
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import TYPE_CHECKING, Any

from activeobs.core.errors import ActiveObsError
from activeobs.planning.engines import (
    EngineOutcome,
    PddlFiles,
    PlannerUnavailableError,
    TaskPlanner,
)
from activeobs.planning.result import PlanResult

if TYPE_CHECKING:
    from unified_planning.model import Problem

TravelTime = Callable[[str, str], float]
"""Travel time in seconds between two named locations; math.inf: no path."""

SOLVER_NAME = "ortools-routing"


class RoutingUnavailableError(ActiveObsError):
    """The routing solver needs ortools (pip install 'ortools>=9.15', a dependency of activeobs)."""


class RouteStatus(StrEnum):
    SOLVED = "solved"
    INFEASIBLE = "infeasible"  # a trip the route needs has no path, or no order serves all
    TIMEOUT = "timeout"  # the time limit ran out before any route was found


class VisitKind(StrEnum):
    PICKUP = "pickup"
    DROP = "drop"


@dataclass(frozen=True)
class Request:
    """Carry `item` from `pickup` to `drop`."""

    item: str
    pickup: str
    drop: str


@dataclass(frozen=True)
class HeldItem:
    """An item already carried at the start, to be dropped at `drop` before anything else."""

    item: str
    drop: str


@dataclass(frozen=True)
class Visit:
    kind: VisitKind
    item: str
    location: str


@dataclass(frozen=True)
class RouteResult:
    """The outcome of one `solve_deliveries` call.

    `visits` is the route in order (empty unless SOLVED). `cost` is its total in integer cost
    units (1 / `units_per_s` seconds): every leg's travel time and every visit's service time,
    each rounded to units, summed. `hit_time_limit`: the time limit, not the search's own
    limits, ended the search, so the route may differ between calls.
    """

    status: RouteStatus
    visits: tuple[Visit, ...]
    cost: int | None
    solve_time_s: float
    message: str = ""
    solver: str = SOLVER_NAME
    hit_time_limit: bool = False

    @property
    def solved(self) -> bool:
        return self.status is RouteStatus.SOLVED


def routing_available() -> bool:
    """True when ortools is installed."""
    return importlib.util.find_spec("ortools") is not None


def solve_deliveries(
    start: str,
    requests: Sequence[Request],
    travel_s: TravelTime | Mapping[tuple[str, str], float],
    *,
    held: HeldItem | None = None,
    service_s: float | Callable[[Visit], float] = 0.0,
    units_per_s: int = 10,
    time_limit_s: float = 10.0,
    improve_solutions: int = 100,
) -> RouteResult:
    """The cheapest order found to serve `requests` one at a time, starting at `start`.

    `travel_s` is a callable or a mapping (origin, destination) -> seconds; a pair missing from
    the mapping, or an infinite time, means no path. A leg between a location and itself costs
    nothing without asking. `service_s` is each visit's duration (a constant or per visit).
    The route ends at its last drop.

    Search: a first route by local cheapest insertion, then local search (relocate, exchange,
    or-opt, Lin-Kernighan) down to a local optimum, then guided local search for
    `improve_solutions` more solutions (0: none), keeping the best.

    Determinism: the route is a function of the arguments. The first-route heuristic and the
    local search have no randomness and run in one thread, the descent ends at a local optimum
    and guided local search after a fixed number of solutions: nothing depends on the clock.
    OR-Tools' LNS operators, which limit each neighbourhood by time, are off. `time_limit_s`
    is a safety net only; when it ends the search the result says so (`hit_time_limit`).
    """
    if not (math.isfinite(time_limit_s) and time_limit_s > 0.0):
        raise ValueError(f"time_limit_s must be positive and finite, got {time_limit_s}")
    if units_per_s < 1:
        raise ValueError(f"units_per_s must be at least 1, got {units_per_s}")
    if improve_solutions < 0:
        raise ValueError(f"improve_solutions must be >= 0, got {improve_solutions}")
    items = [r.item for r in requests] + ([held.item] if held is not None else [])
    if len(set(items)) != len(items):
        raise ValueError(f"each item needs one request (held or not): {sorted(items)}")
    start_time_s = time.monotonic()
    model = _Costs(travel_s, service_s, units_per_s)

    def done(
        status: RouteStatus,
        visits: Sequence[Visit] = (),
        cost: int | None = None,
        message: str = "",
        hit: bool = False,
    ) -> RouteResult:
        elapsed_s = time.monotonic() - start_time_s
        return RouteResult(status, tuple(visits), cost, elapsed_s, message, SOLVER_NAME, hit)

    prefix: list[Visit] = []
    prefix_cost = 0
    depot = start
    if held is not None:
        leg = model.leg(start, held.drop)
        if leg is None:
            return done(RouteStatus.INFEASIBLE, message=f"no path from {start} to {held.drop}")
        prefix = [Visit(VisitKind.DROP, held.item, held.drop)]
        prefix_cost = leg + model.service(prefix[0])
        depot = held.drop
    inner: list[int] = []  # each request's own cost: pickup service, trip, drop service
    for request in requests:
        trip = model.leg(request.pickup, request.drop)
        if trip is None:
            msg = f"no path from {request.pickup} to {request.drop} for {request.item}"
            return done(RouteStatus.INFEASIBLE, message=msg)
        pickup, drop = _visits(request)
        inner.append(model.service(pickup) + trip + model.service(drop))
    if not requests:
        return done(RouteStatus.SOLVED, prefix, prefix_cost, "nothing to route")

    order, hit, status = _solve_order(
        depot, requests, inner, model, start_time_s + time_limit_s, improve_solutions
    )
    if order is None:
        if status is RouteStatus.TIMEOUT:
            return done(status, message="no route within the time limit", hit=True)
        return done(status, message="no order of the requests has a path for every leg")
    visits = list(prefix)
    cost = prefix_cost
    here = depot
    for index in order:
        request = requests[index]
        leg = model.leg(here, request.pickup)
        assert leg is not None  # the solver only takes legs that have a path
        cost += leg + inner[index]
        visits.extend(_visits(request))
        here = request.drop
    message = "stopped at the time limit; best route so far" if hit else ""
    return done(RouteStatus.SOLVED, visits, cost, message, hit)


def _visits(request: Request) -> tuple[Visit, Visit]:
    return (
        Visit(VisitKind.PICKUP, request.item, request.pickup),
        Visit(VisitKind.DROP, request.item, request.drop),
    )


class _Costs:
    """Travel and service times as integer cost units, each leg and visit rounded once."""

    def __init__(
        self,
        travel_s: TravelTime | Mapping[tuple[str, str], float],
        service_s: float | Callable[[Visit], float],
        units_per_s: int,
    ) -> None:
        self._travel = travel_s
        self._service = service_s
        self._units_per_s = units_per_s
        self._legs: dict[tuple[str, str], int | None] = {}

    def _units(self, what: str, seconds: float) -> int | None:
        if seconds == math.inf:
            return None
        if not (math.isfinite(seconds) and seconds >= 0.0):
            raise ValueError(f"{what} = {seconds}; need >= 0 or inf")
        return round(seconds * self._units_per_s)

    def leg(self, origin: str, destination: str) -> int | None:
        """The leg's cost, or None without a path."""
        if origin == destination:
            return 0
        key = (origin, destination)
        if key not in self._legs:
            if isinstance(self._travel, Mapping):
                seconds = self._travel.get(key, math.inf)
            else:
                seconds = self._travel(origin, destination)
            self._legs[key] = self._units(f"travel_s{key}", seconds)
        return self._legs[key]

    def service(self, visit: Visit) -> int:
        seconds = self._service(visit) if callable(self._service) else self._service
        units = self._units(f"service_s({visit})", seconds)
        if units is None:
            raise ValueError(f"service_s({visit}) is infinite")
        return units


def _ortools() -> tuple[Any, Any, Any]:
    """pywrapcp, routing_enums_pb2 and optional_boolean_pb2, imported on first use."""
    try:
        from ortools.constraint_solver import pywrapcp, routing_enums_pb2
        from ortools.util import optional_boolean_pb2
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise RoutingUnavailableError(
            "the routing solver needs ortools (an activeobs dependency): pip install ortools"
        ) from exc
    return pywrapcp, routing_enums_pb2, optional_boolean_pb2


# Local search operators that suit one route over requests: moves and swaps of nodes and
# chains, Lin-Kernighan. 2-opt reverses segments, which on asymmetric costs is slow for no gain
# here (measured); the pickup-and-delivery, multi-route, optional-node and LNS operators have
# nothing to do or, for LNS, depend on the clock.
_OPERATORS = ("use_relocate", "use_exchange", "use_or_opt", "use_lin_kernighan")
_NO_LIMIT = 2**62


def _solve_order(
    depot: str,
    requests: Sequence[Request],
    inner: Sequence[int],
    model: _Costs,
    deadline_s: float,
    improve_solutions: int,
) -> tuple[list[int] | None, bool, RouteStatus]:
    """The order of requests (indices), whether the time limit ended the search, a status."""
    pywrapcp, enums, optional = _ortools()
    n = len(requests)
    # Nodes: 0 the depot, 1..n the requests, n + 1 the end (reached from anywhere for free).
    ends = [depot, *(r.drop for r in requests)]
    matrix = [[0] * (n + 2) for _ in range(n + 2)]
    forbidden: list[tuple[int, int]] = []
    for i in range(n + 1):
        for j in range(1, n + 1):
            if i == j:
                continue
            leg = model.leg(ends[i], requests[j - 1].pickup)
            if leg is None:
                forbidden.append((i, j))
            else:
                matrix[i][j] = leg + inner[j - 1]
    manager = pywrapcp.RoutingIndexManager(n + 2, 1, [0], [n + 1])
    routing = pywrapcp.RoutingModel(manager)
    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitMatrix(matrix))
    for i, j in forbidden:
        routing.NextVar(manager.NodeToIndex(i)).RemoveValue(manager.NodeToIndex(j))

    def parameters(metaheuristic: int, solution_limit: int) -> Any:
        params = pywrapcp.DefaultRoutingSearchParameters()
        params.first_solution_strategy = enums.FirstSolutionStrategy.LOCAL_CHEAPEST_INSERTION
        params.local_search_metaheuristic = metaheuristic
        operators = params.local_search_operators
        for field in operators.DESCRIPTOR.fields:
            use = field.name in _OPERATORS
            setattr(operators, field.name, optional.BOOL_TRUE if use else optional.BOOL_FALSE)
        params.solution_limit = solution_limit
        left_ms = max(1, int((deadline_s - time.monotonic()) * 1000))
        params.time_limit.FromMilliseconds(left_ms)
        return params

    heuristics = enums.LocalSearchMetaheuristic
    solution = routing.SolveWithParameters(parameters(heuristics.GREEDY_DESCENT, _NO_LIMIT))
    status = routing.status()
    if solution is None:
        if status == enums.RoutingSearchStatus.ROUTING_FAIL_TIMEOUT:
            return None, True, RouteStatus.TIMEOUT
        return None, False, RouteStatus.INFEASIBLE
    # Stopped short of a local optimum: only the time limit stops a descent.
    hit = status == enums.RoutingSearchStatus.ROUTING_PARTIAL_SUCCESS_LOCAL_OPTIMUM_NOT_REACHED
    if improve_solutions > 0 and not hit and time.monotonic() < deadline_s:
        guided = parameters(heuristics.GUIDED_LOCAL_SEARCH, improve_solutions)
        improved = routing.SolveFromAssignmentWithParameters(solution, guided)
        if routing.solver().Solutions() < improve_solutions:
            hit = True  # guided local search never stops on its own before its limit
        if improved is not None and improved.ObjectiveValue() <= solution.ObjectiveValue():
            solution = improved
    order: list[int] = []
    index = routing.Start(0)
    while True:
        index = solution.Value(routing.NextVar(index))
        if routing.IsEnd(index):
            break
        order.append(manager.IndexToNode(index) - 1)
    return order, hit, RouteStatus.SOLVED


class DeliveryRouter(TaskPlanner):
    """A planner for deliveries with capacity 1: the OR-Tools router where a domain can put
    its problem as requests (see `activeobs.domains.routed`), and `fallback`, a PDDL planner,
    for any other problem. As a `TaskPlanner` (`solve` of a PDDL problem) it is the fallback.

    `improve_solutions` bounds the guided local search after the first local optimum (see
    `solve_deliveries`): more is cheaper routes, slower."""

    @property
    def name(self) -> str:
        return SOLVER_NAME

    def __init__(self, fallback: TaskPlanner, *, improve_solutions: int = 100) -> None:
        if not routing_available():
            raise PlannerUnavailableError(
                "ortools-routing needs ortools (an activeobs dependency): pip install ortools"
            )
        self.fallback = fallback
        self.improve_solutions = improve_solutions

    def solve(self, problem: Problem, timeout_s: float) -> PlanResult:
        return self.fallback.solve(problem, timeout_s)

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:
        raise AssertionError("solve goes to the fallback planner")  # never called

    def route(
        self,
        start: str,
        requests: Sequence[Request],
        travel_s: Mapping[tuple[str, str], float],
        *,
        held: HeldItem | None,
        service_s: Callable[[Visit], float],
        units_per_s: int,
        time_limit_s: float,
    ) -> RouteResult:
        return solve_deliveries(
            start,
            requests,
            travel_s,
            held=held,
            service_s=service_s,
            units_per_s=units_per_s,
            time_limit_s=time_limit_s,
            improve_solutions=self.improve_solutions,
        )
