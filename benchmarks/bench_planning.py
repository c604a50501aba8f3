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

from activeobs.domain.interface import PlanningState, Travel
from activeobs.domains.library.synthetic import HERE, straight_line_travel, synthetic_library
from activeobs.domains.pddl import PddlDomain
from activeobs.domains.registry import make_domain
from activeobs.planning import FastDownwardPlanner, TaskPlanner
from activeobs.planning.result import PlanResult
from activeobs.planning.routing import DeliveryRouter, routing_available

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


def plan(
    domain: PddlDomain, state: PlanningState, travel: Travel, planner: TaskPlanner, timeout_s: float
) -> tuple[PlanResult, tuple[str, ...]]:
    """One planning call as the task decision agent makes it: the result and its steps."""
    outcome = domain.plan(state, travel, planner, timeout_s=timeout_s, plan_id="b")
    return outcome.result, tuple(f"{s.behavior}({','.join(s.args)})" for s in outcome.steps)


def replan_state(domain: PddlDomain, state: PlanningState, steps: tuple[str, ...]) -> PlanningState:
    """`state` after the first deliveries of `steps` (a plan for it), the robot where the last
    of them put its book down."""
    drops = [s for s in steps if s.startswith("place(")]
    done = drops[: max(1, min(REPLAN_DONE, len(drops) - 1))]
    delivered = {d[len("place(") : -1].split(",")[0] for d in done}
    last_table = done[-1][len("place(") : -1].split(",")[1]
    return PlanningState(
        robot_at=last_table,
        facts=tuple(f for f in state.facts if f.args[:1] not in {(b,) for b in delivered}),
        goals=tuple(g for g in state.goals if g.args[0] not in delivered),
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
    domain: PddlDomain,
    state: PlanningState,
    travel: Travel,
    planners: dict[str, TaskPlanner],
    args: argparse.Namespace,
) -> list[Row]:
    rows = []
    for label, planner in planners.items():

        def call(planner: TaskPlanner = planner) -> tuple[bool, int | None, str]:
            result, _ = plan(domain, state, travel, planner, args.timeout)
            return result.solved, result.cost, "" if result.solved else str(result.status)

        times_s, cost, note = measure(call, args.repeats, args.slow)
        rows.append(Row(label, times_s, cost, note))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--books", type=int, nargs="+", default=[3, 10, 30, 40, 50, 100, 200])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds per call")
    parser.add_argument("--slow", type=float, default=5.0, help="no repeats past this")
    args = parser.parse_args()

    planners: dict[str, TaskPlanner] = {
        f"fd {config}": FastDownwardPlanner(config) for config in FD_CONFIGS
    }
    best_router = None
    if routing_available():
        planners[ROUTER] = DeliveryRouter(FastDownwardPlanner())
        best_router = DeliveryRouter(FastDownwardPlanner(), improve_solutions=1000)
    print(
        f"synthetic library seed {args.seed}, straight-line travel; {args.repeats} calls each "
        f"(1 when one fails or takes > {args.slow:g} s), {args.timeout:g} s per call; 2 cores"
    )
    print("cost: deciseconds (travel + fetch + place); +%: over the best known for that state")
    header = f"{'books':>5} {'state':<6} {'planner':<16} {'median s':>9} {'p99 s':>8} "
    print(header + f"{'n':>2} {'cost':>8} {'+%':>6}  note")
    for n_books in args.books:
        scenario = synthetic_library(n_books, seed=args.seed)
        domain = make_domain(scenario)
        travel = straight_line_travel(scenario)
        first = domain.initial_state()
        assert first.robot_at == HERE
        reference_planner = best_router or FastDownwardPlanner()
        _, reference = plan(domain, first, travel, reference_planner, 60.0)
        states = [("first", first), ("replan", replan_state(domain, first, reference))]
        for name, state in states:
            rows = bench_state(domain, state, travel, planners, args)
            best_ref = plan(domain, state, travel, reference_planner, 60.0)[0].cost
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
