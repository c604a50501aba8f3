"""Wall time of whole active runs on each packaged domain, and of each replan within them.

For each scenario and planner: the wall time of one run (set-up of the map and the domain
included, the interpreter's imports not), simulated time over wall time, and the wall time of
every planning call of the run (median and p99 over the runs). Each run is in this process,
after one warm-up run that is not counted (the planner's translator server and the path
caches start cold once per process, as in an experiment).

    python benchmarks/bench_domains.py [--runs 3] [--scenarios warehouse hospital library]
"""

from __future__ import annotations

import argparse
import statistics
import time

from activeobs.experiments.run import RunContext, run_scenario
from activeobs.scenario import load_scenario
from activeobs.scenario.loader import resolve_scenario_path


def percentile(samples: list[float], q: float) -> float:
    ordered = sorted(samples)
    return ordered[min(len(ordered) - 1, max(0, round(q * (len(ordered) - 1))))]


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--scenarios", nargs="+", default=["warehouse", "hospital", "library"])
    parser.add_argument(
        "--planners", nargs="+", default=None, help="default: the scenario's, and fast-downward"
    )
    args = parser.parse_args()
    print(f"active scheme, {args.runs} runs each (seeds from the scenario's), after a warm-up run")
    print(
        f"{'scenario':<10} {'planner':<16} {'wall s':>7} {'sim s':>7} {'x real':>7} "
        f"{'plans':>5} {'plan med s':>10} {'plan p99 s':>10} {'planning %':>10}  outcome"
    )
    for name in args.scenarios:
        scenario = load_scenario(resolve_scenario_path(name))
        planners = args.planners or list(dict.fromkeys([scenario.planner, "fast-downward"]))
        for planner in planners:
            run_scenario(
                scenario, "active", context=RunContext.for_scenario(scenario, planner=planner)
            )
            walls, sims, plans, outcomes = [], [], [], []
            for k in range(args.runs):
                start = time.perf_counter()
                context = RunContext.for_scenario(scenario, planner=planner)
                run = run_scenario(scenario, "active", seed=scenario.seed + k, context=context)
                walls.append(time.perf_counter() - start)
                sims.append(run.metrics.total_time_s)
                plans.extend(run.planning_times_s)
                outcomes.append(run.metrics.outcome)
            wall, sim = statistics.median(walls), statistics.median(sims)
            planning_share = 100.0 * sum(plans) / sum(walls)
            print(
                f"{name:<10} {planner:<16} {wall:>7.2f} {sim:>7.0f} {sim / wall:>7.0f} "
                f"{len(plans) / args.runs:>5.1f} {statistics.median(plans):>10.3f} "
                f"{percentile(plans, 0.99):>10.3f} {planning_share:>9.0f}%  "
                f"{','.join(sorted(set(outcomes)))}",
                flush=True,
            )


if __name__ == "__main__":
    main()
