"""Whole active runs on generated buildings: a 200-place library and a 1,000-place building.

Each world runs in a fresh process, with readers having moved some of the wanted books to
other shelves 15 minutes before the run, so the robot verifies, searches and replans. For each
world it prints the set-up time (imports, world generation, map, simulator, domain and planner,
paid once per process), the run's wall time, simulated over wall time for the run alone (x run)
and for the whole process as a user's `activeobs run` would see it (x total), the planner's
time per call (median and maximum), the path planner's time per uncached query (median and
p99: a query from a pose it has not seen, such as the moving robot's), and the peak memory of
the process.

    python benchmarks/bench_scale.py [--worlds places-200 library-200 building-1000]
        [--schemes active reactive accompanying oracle] [--planner NAME]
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
    "places-200": (200, None, 3, 1),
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


# (header, result key, width, format)
COLUMNS = (
    ("world", "world", -14, ""),
    ("scheme", "scheme", -13, ""),
    ("objs", "objects", 5, ""),
    ("tasks", "tasks", 5, ""),
    ("setup s", "setup_s", 7, ".2f"),
    ("run s", "wall_s", 7, ".2f"),
    ("sim s", "sim_s", 7, ".0f"),
    ("x run", "x_real", 6, ".0f"),
    ("x total", "x_total", 7, ".0f"),
    ("plans", "plans", 5, ""),
    ("plan med s", "plan_median_s", 10, ".3f"),
    ("plan max s", "plan_max_s", 10, ".3f"),
    ("queries", "queries", 7, ""),
    ("q med ms", "query_median_ms", 8, ".2f"),
    ("q p99 ms", "query_p99_ms", 8, ".2f"),
    ("peak MiB", "peak_mib", 8, ".0f"),
)


def _cell(value: Any, width: int, spec: str) -> str:
    """Right-aligned in `width`, left-aligned in `-width`."""
    return f"{value:{'<' if width < 0 else '>'}{abs(width)}{spec}}"


def percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))]


def one_world(name: str, planner: str, scheme: str) -> dict[str, Any]:
    """Runs in the child process: one active run, measured."""
    start = time.perf_counter()
    from activeobs.domains.library.buildings import grid_building
    from activeobs.experiments.run import RunContext, run_scenario
    from activeobs.world.paths import PathPlanner

    queries = _Timer([])
    PathPlanner._plan_uncached = queries.wrap(PathPlanner._plan_uncached)  # type: ignore[method-assign]

    places, books, tasks, moved = WORLDS[name]
    scenario = grid_building(places, seed=SEED, n_books=books, n_tasks=tasks, moved=moved)
    context = RunContext.for_scenario(scenario, planner=planner)
    # What a process pays once, before its first run: the simulator first, whose path
    # planner the agents' map then shares.
    context.simulator()
    _ = context.services, context.domain, context.planner
    setup_s = time.perf_counter() - start
    run = run_scenario(
        scenario, scheme, context=context, trace_feedback=False, max_time_s=MAX_TIME_S
    )
    wall_s = time.perf_counter() - start - setup_s
    plans = list(run.planning_times_s) or [0.0]
    return {
        "world": name,
        "scheme": scheme,
        "places": places,
        "objects": len(scenario.objects),
        "tasks": len(scenario.tasks),
        "outcome": str(run.metrics.outcome),
        "delivered": f"{run.metrics.deliveries}/{run.metrics.deliveries_planned}",
        "setup_s": setup_s,
        "wall_s": wall_s,
        "sim_s": run.metrics.total_time_s,
        "plans": len(run.planning_times_s),
        "plan_median_s": statistics.median(plans),
        "plan_max_s": max(plans),
        "queries": len(queries.samples_s),
        "query_median_ms": 1e3 * statistics.median(queries.samples_s or [0.0]),
        "query_p99_ms": 1e3 * percentile(queries.samples_s or [0.0], 0.99),
        "peak_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--worlds", nargs="+", choices=sorted(WORLDS), default=list(WORLDS))
    parser.add_argument("--planner", default="ortools-routing")
    parser.add_argument("--schemes", nargs="+", default=["active"])
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(one_world(args.one, args.planner, args.schemes[0])))
        return
    print(f"planner {args.planner}, seed {SEED}, one fresh process per world and scheme")
    print(
        " ".join(_cell(label, width, "") for label, _, width, _ in COLUMNS), " outcome, delivered"
    )
    for name, scheme in ((w, s) for w in args.worlds for s in args.schemes):
        child = subprocess.run(
            [
                sys.executable,
                __file__,
                "--one",
                name,
                "--planner",
                args.planner,
                "--schemes",
                scheme,
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        if child.returncode != 0:
            print(
                f"{name:<14} {scheme:<13} failed: {child.stderr.strip().splitlines()[-1:]}",
                flush=True,
            )
            continue
        r = json.loads(child.stdout.strip().splitlines()[-1])
        r["x_real"] = r["sim_s"] / r["wall_s"]
        r["x_total"] = r["sim_s"] / (r["setup_s"] + r["wall_s"])
        cells = (_cell(r[key], width, spec) for _, key, width, spec in COLUMNS)
        print(" ".join(cells), f" {r['outcome']} {r['delivered']}", flush=True)


if __name__ == "__main__":
    main()
