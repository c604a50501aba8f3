"""Planning time and plan cost on synthetic libraries, first plan and replan, per planner.

For each size, two states: `first` (every delivery, from the scenario's prior knowledge) and
`replan` (the same library with the first deliveries of the best route done and the robot at
the last table, as after a replan mid-run). For each planner configuration: the wall time of
one call (median and p99 over the repeats; build the problem and solve it, as the task decision
agent does), the plan's cost in deciseconds (travel per trip plus the fetch and place
durations, the PDDL's cost) and its excess over the best known cost: the lowest any
configuration found, including a long OR-Tools run (guided local search for 1,000 solutions).

Configurations: Fast Downward `unit-first` (the default), `anytime` (the old default),
`greedy`, `lama-first`, and the OR-Tools router (`activeobs.planning.routing`) on the same
deliveries. A call has `--timeout` seconds (a run's first plan has 10 s); one that times out,
or takes longer than `--slow` seconds, is not repeated.

    python benchmarks/bench_planning.py [--repeats 5] [--books 3 10 30 40 50 100 200] [--seed 0]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

from activeobs.domains.library import HERE, LibraryDomain, PlanningState, TravelCost
from activeobs.domains.library.synthetic import straight_line_travel, synthetic_library
from activeobs.planning import FastDownwardPlanner
from activeobs.planning.routing import (
    HeldItem,
    Request,
    RouteResult,
    Visit,
    VisitKind,
    routing_available,
    solve_deliveries,
)

FD_CONFIGS = ("unit-first", "anytime", "greedy", "lama-first")
ROUTER = "ortools-routing"
REPLAN_DONE = 3  # deliveries done before the replan


def percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    index = min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))
    return ordered[index]


@dataclass
class Row:
    label: str
    times_s: list[float]
    cost: int | None
    note: str = ""


def route(
    domain: LibraryDomain,
    state: PlanningState,
    travel: TravelCost,
    *,
    timeout_s: float,
    improve_solutions: int = 100,
) -> RouteResult:
    """The router on the deliveries of `state`, with the PDDL's costs."""
    durations = {VisitKind.PICKUP: "fetch", VisitKind.DROP: "place"}

    def service_s(visit: Visit) -> float:
        return domain.task_specs[durations[visit.kind]].nominal_duration_s or 0.0

    located = state.located()
    requests = [
        Request(b, located[b], state.goals[b]) for b in state.planned_books() if b in located
    ]
    held = None if state.holding is None else HeldItem(state.holding, state.goals[state.holding])
    return solve_deliveries(
        state.robot_at,
        requests,
        travel,
        held=held,
        service_s=service_s,
        time_limit_s=timeout_s,
        improve_solutions=improve_solutions,
    )


def replan_state(state: PlanningState, best: RouteResult) -> PlanningState:
    """`state` after the first deliveries of `best`, the robot at the last table."""
    drops = [v for v in best.visits if v.kind is VisitKind.DROP]
    done = drops[: max(1, min(REPLAN_DONE, len(drops) - 1))]
    delivered = {v.item for v in done}
    return PlanningState(
        robot_at=done[-1].location,
        holding=None,
        book_places={b: p for b, p in state.book_places.items() if b not in delivered},
        goals={b: t for b, t in state.goals.items() if b not in delivered},
    )


def measure(
    call: Callable[[], tuple[bool, int | None, str]], repeats: int, slow_s: float
) -> tuple[list[float], int | None, str]:
    times_s: list[float] = []
    cost: int | None = None
    note = ""
    for _ in range(repeats):
        start = time.perf_counter()
        solved, cost, note = call()
        times_s.append(time.perf_counter() - start)
        if not solved or times_s[-1] > slow_s:
            break
    return times_s, cost, note


def bench_state(
    domain: LibraryDomain,
    state: PlanningState,
    travel: TravelCost,
    planners: dict[str, FastDownwardPlanner],
    args: argparse.Namespace,
) -> list[Row]:
    rows = []
    for label, planner in planners.items():

        def fd_call(planner: FastDownwardPlanner = planner) -> tuple[bool, int | None, str]:
            result, _ = domain.plan(state, travel, planner, timeout_s=args.timeout, plan_id="b")
            return result.solved, result.cost, "" if result.solved else str(result.status)

        times_s, cost, note = measure(fd_call, args.repeats, args.slow)
        rows.append(Row(label, times_s, cost, note))
    if routing_available():

        def route_call() -> tuple[bool, int | None, str]:
            result = route(domain, state, travel, timeout_s=args.timeout)
            return result.solved, result.cost, "" if result.solved else str(result.status)

        times_s, cost, note = measure(route_call, args.repeats, args.slow)
        rows.append(Row(ROUTER, times_s, cost, note))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--books", type=int, nargs="+", default=[3, 10, 30, 40, 50, 100, 200])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds per call")
    parser.add_argument("--slow", type=float, default=5.0, help="no repeats past this")
    args = parser.parse_args()

    planners = {f"fd {config}": FastDownwardPlanner(config) for config in FD_CONFIGS}
    print(
        f"synthetic library seed {args.seed}, straight-line travel; {args.repeats} calls each "
        f"(1 when one fails or takes > {args.slow:g} s), {args.timeout:g} s per call; 2 cores"
    )
    print("cost: deciseconds (travel + fetch + place); +%: over the best known for that state")
    header = f"{'books':>5} {'state':<6} {'planner':<16} {'median s':>9} {'p99 s':>8} "
    print(header + f"{'n':>2} {'cost':>8} {'+%':>6}  note")
    for n_books in args.books:
        scenario = synthetic_library(n_books, seed=args.seed)
        domain = LibraryDomain.from_scenario(scenario)
        travel = straight_line_travel(scenario)
        first = domain.initial_state()
        assert first.robot_at == HERE
        reference = route(domain, first, travel, timeout_s=60.0, improve_solutions=1000)
        states = [("first", first), ("replan", replan_state(first, reference))]
        for name, state in states:
            rows = bench_state(domain, state, travel, planners, args)
            best_ref = route(domain, state, travel, timeout_s=60.0, improve_solutions=1000).cost
            known = [c for c in (best_ref, *(r.cost for r in rows)) if c is not None]
            best = min(known) if known else None
            for row in rows:
                med, p99 = statistics.median(row.times_s), percentile(row.times_s, 0.99)
                cost = "-" if row.cost is None else f"{row.cost:,}"
                excess = (
                    "-" if row.cost is None or not best else f"{100 * (row.cost / best - 1):.1f}"
                )
                print(
                    f"{n_books:>5} {name:<6} {row.label:<16} {med:>9.3f} {p99:>8.3f} "
                    f"{len(row.times_s):>2} {cost:>8} {excess:>6}  {row.note}",
                    flush=True,
                )
            print(f"{n_books:>5} {name:<6} {'(best known)':<16} {'':>9} {'':>8} {'':>2} {best:>8,}")


if __name__ == "__main__":
    main()
