"""The default active run in-process vs with every agent in its own process over Zenoh.

Prints the wall time of the run itself (agents already up), the start-up of the agent
processes, and the number of lockstep calls. Goal: the distributed run within 2x of in-process.

    python benchmarks/bench_distributed.py
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from activeobs.distributed.launcher import launch_run
from activeobs.experiments.run import RunContext, run_scenario
from activeobs.planning.engines import make_planner
from activeobs.scenario import load_scenario


def main(repeats: int = 3) -> None:
    scenario = load_scenario("library")
    context = RunContext.for_scenario(scenario)
    local = []
    for _ in range(repeats):
        # A cold plan memo, as in a freshly started task decision process.
        cold = RunContext(
            scenario,
            services=context.services,
            domain=context.domain,
            planner=make_planner("fast-downward"),
        )
        t0 = time.perf_counter()
        art = run_scenario(scenario, "active", context=cold)
        local.append(time.perf_counter() - t0)
    remote, startup = [], []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            dist, launch = launch_run(scenario, "active", workdir=Path(tmp))
        assert dist.trace == art.trace, "the distributed trace differs from the in-process one"
        remote.append(launch.run_s)
        startup.append(launch.startup_s)
    lo, re_ = statistics.median(local), statistics.median(remote)
    print(f"default active run, {art.metrics.messages} messages, median of {repeats}:")
    print(f"  in-process (cold planner)  {lo:6.3f} s")
    print(f"  10 agent processes, Zenoh  {re_:6.3f} s  ({re_ / lo:.1f}x)")
    print(f"  start-up of the processes  {statistics.median(startup):6.3f} s")
    print("  traces identical: yes")


if __name__ == "__main__":
    main()
