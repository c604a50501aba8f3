"""Replanning time and plan cost on synthetic libraries of 3, 10 and 30 deliveries.

One replanning is what the task decision agent does: build the problem from a state, solve it,
turn the plan into task steps (`LibraryDomain.plan`). Prints median and p99 wall time over the
repeats, the plan cost (travel time in seconds, straight-line), and the time to build the
problem alone.

    python benchmarks/bench_planning.py [--repeats 20] [--books 3 10 30]
"""

from __future__ import annotations

import argparse
import statistics
import time

from activeobs.domains.definition import DomainDefinition
from activeobs.domains.library import COST_UNITS_PER_S, LibraryDomain, library_domain_dir
from activeobs.domains.library.synthetic import straight_line_travel, synthetic_library
from activeobs.planning import FastDownwardPlanner, TaskPlanner, available_planners, make_planner


def percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    index = min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))
    return ordered[index]


def bench(
    definition: DomainDefinition, n_books: int, planner: TaskPlanner, repeats: int
) -> tuple[list[float], float | None, int]:
    scenario = synthetic_library(n_books, seed=1)
    domain = LibraryDomain(definition, scenario)
    state, travel = domain.initial_state(), straight_line_travel(scenario)
    times_s: list[float] = []
    cost: int | None = None
    steps = 0
    for i in range(repeats):
        start = time.perf_counter()
        result, plan = domain.plan(state, travel, planner, timeout_s=60.0, plan_id=f"p{i}")
        times_s.append(time.perf_counter() - start)
        if not result.solved:
            raise SystemExit(f"{planner.name} failed on {n_books} books: {result.message}")
        cost, steps = result.cost, len(plan)
    travel_s = None if cost is None else (cost - 2 * n_books) / COST_UNITS_PER_S
    return times_s, travel_s, steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--books", type=int, nargs="+", default=[3, 10, 30])
    args = parser.parse_args()

    definition = DomainDefinition.load(library_domain_dir())
    planners: list[tuple[str, TaskPlanner]] = [
        (f"fast-downward {config}", FastDownwardPlanner(config))
        for config in ("anytime", "greedy", "lama-first")
    ]
    if "pyperplan" in available_planners():
        planners.append(("pyperplan (no costs)", make_planner("pyperplan")))

    print(f"replanning, {args.repeats} repeats, synthetic library seed 1, 2 cores")
    print(
        f"{'books':>5}  {'planner':<26} {'median s':>9} {'p99 s':>8} {'travel s':>9} {'steps':>5}"
    )
    for n_books in args.books:
        scenario = synthetic_library(n_books, seed=1)
        domain = LibraryDomain(definition, scenario)
        start = time.perf_counter()
        domain.build_problem(domain.initial_state(), straight_line_travel(scenario))
        build_s = time.perf_counter() - start
        for label, planner in planners:
            if label.startswith("pyperplan") and n_books > 10:
                continue  # pure Python: tens of seconds per call at this size
            times_s, travel_s, steps = bench(definition, n_books, planner, args.repeats)
            travel = "-" if travel_s is None else f"{travel_s:.1f}"
            print(
                f"{n_books:>5}  {label:<26} {statistics.median(times_s):>9.3f} "
                f"{percentile(times_s, 0.99):>8.3f} {travel:>9} {steps:>5}"
            )
        print(f"{n_books:>5}  {'(build_problem alone)':<26} {build_s:>9.4f}")


if __name__ == "__main__":
    main()
