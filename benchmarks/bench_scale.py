"""Whole active runs on generated buildings: a 200-place library and a 1,000-place building.

Each world runs in a fresh process (imports, map and domain set-up included in the wall time,
as a user's `activeobs run` would), with readers having moved some of the wanted books to
other shelves 15 minutes before the run, so the robot verifies, searches and replans. For each
world it prints the wall time, simulated over wall time, the planner's time per call (median
and maximum), the path planner's time per uncached query (median and p99) and per batched
travel-cost call, and the peak memory of the process.

    python benchmarks/bench_scale.py [--worlds library-200 building-1000] [--planner NAME]
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

# name -> (places, books (None: one per shelf), deliveries, moved books)
WORLDS: dict[str, tuple[int, int | None, int, int]] = {
    "library-200": (200, 100, 60, 10),
    "building-1000": (1000, None, 10, 3),
}
SEED = 1
MAX_TIME_S = 6 * 3600.0  # 60 deliveries across 200 places take longer than the default 2 h cap


@dataclass
class _Timer:
    samples_s: list[float]

    def wrap(self, method: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                self.samples_s.append(time.perf_counter() - start)

        return timed


def percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))]


def one_world(name: str, planner: str) -> dict[str, Any]:
    """Runs in the child process: one active run, measured."""
    start = time.perf_counter()
    from activeobs.domains.library.buildings import grid_building
    from activeobs.experiments.run import RunContext, run_scenario
    from activeobs.world.paths import PathPlanner

    queries, batches = _Timer([]), _Timer([])
    PathPlanner._plan_uncached = queries.wrap(PathPlanner._plan_uncached)  # type: ignore[method-assign]
    PathPlanner._matrix = batches.wrap(PathPlanner._matrix)  # type: ignore[method-assign]

    places, books, tasks, moved = WORLDS[name]
    scenario = grid_building(places, seed=SEED, n_books=books, n_tasks=tasks, moved=moved)
    context = RunContext.for_scenario(scenario, planner=planner)
    run = run_scenario(
        scenario, "active", context=context, trace_feedback=False, max_time_s=MAX_TIME_S
    )
    wall_s = time.perf_counter() - start
    plans = list(run.planning_times_s) or [0.0]
    return {
        "world": name,
        "places": places,
        "objects": len(scenario.objects),
        "tasks": len(scenario.tasks),
        "outcome": str(run.metrics.outcome),
        "delivered": f"{run.metrics.deliveries}/{run.metrics.deliveries_planned}",
        "wall_s": wall_s,
        "sim_s": run.metrics.total_time_s,
        "plans": len(run.planning_times_s),
        "plan_median_s": statistics.median(plans),
        "plan_max_s": max(plans),
        "queries": len(queries.samples_s),
        "query_median_ms": 1e3 * statistics.median(queries.samples_s or [0.0]),
        "query_p99_ms": 1e3 * percentile(queries.samples_s or [0.0], 0.99),
        "batches": len(batches.samples_s),
        "batch_median_ms": 1e3 * statistics.median(batches.samples_s or [0.0]),
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--worlds", nargs="+", choices=sorted(WORLDS), default=list(WORLDS))
    parser.add_argument("--planner", default="ortools-routing")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one_world(args.one, args.planner)))
        return
    print(f"active scheme, planner {args.planner}, seed {SEED}, one fresh process per world")
    print(
        f"{'world':<14} {'objs':>5} {'tasks':>5} {'wall s':>7} {'sim s':>7} {'x real':>7} "
        f"{'plans':>5} {'plan med s':>10} {'plan max s':>10} {'queries':>7} "
        f"{'q med ms':>8} {'q p99 ms':>8} {'batch ms':>8} {'peak MiB':>8}  outcome, delivered"
    )
    for name in args.worlds:
        child = subprocess.run(
            [sys.executable, __file__, "--one", name, "--planner", args.planner],
            capture_output=True,
            text=True,
            check=False,
        )
        if child.returncode != 0:
            print(f"{name:<14} failed: {child.stderr.strip().splitlines()[-1:]}", flush=True)
            continue
        r = json.loads(child.stdout.strip().splitlines()[-1])
        print(
            f"{name:<14} {r['objects']:>5} {r['tasks']:>5} {r['wall_s']:>7.1f} {r['sim_s']:>7.0f} "
            f"{r['sim_s'] / r['wall_s']:>7.0f} {r['plans']:>5} {r['plan_median_s']:>10.3f} "
            f"{r['plan_max_s']:>10.3f} {r['queries']:>7} {r['query_median_ms']:>8.2f} "
            f"{r['query_p99_ms']:>8.2f} {r['batch_median_ms']:>8.1f} {r['peak_mib']:>8.0f}  "
            f"{r['outcome']} {r['delivered']}",
            flush=True,
        )


if __name__ == "__main__":
    main()
