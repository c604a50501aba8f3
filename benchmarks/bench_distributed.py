"""The default active run in-process vs with every agent in its own process over Zenoh.

Prints the wall time of the run itself (agents already up), the start-up of the agent
processes (from their start to every host reachable), the lockstep calls made, and how long
each agent process took to build its agent. Goals: the distributed run within 2x of
in-process, start-up within 3 s.

    python benchmarks/bench_distributed.py [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from activeobs.distributed.launcher import launch_run
from activeobs.experiments.run import RunContext, run_scenario
from activeobs.planning.engines import make_planner
from activeobs.scenario import load_scenario


def main(repeats: int) -> None:
    scenario = load_scenario("library")
    context = RunContext.for_scenario(scenario)
    local = []
    for _ in range(repeats):
        # As in a fresh process (and as each agent process starts): a cold plan memo, and a
        # simulator and map services of its own, whose path caches are empty. They are built
        # before the clock starts, as the agent processes build theirs before the run.
        cold = RunContext(scenario, domain=context.domain, planner=make_planner("fast-downward"))
        cold.simulator()
        assert cold.services is not None
        t0 = time.perf_counter()
        art = run_scenario(scenario, "active", context=cold)
        local.append(time.perf_counter() - t0)
    remote, startup, total, calls, deferred = [], [], [], 0, 0
    up: dict[str, list[float]] = {}
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            dist, launch = launch_run(scenario, "active", workdir=Path(tmp))
            total.append(time.perf_counter() - t0)
        for agent, seconds in launch.up_s().items():
            up.setdefault(agent, []).append(seconds)
        if dist.trace != art.trace:
            kept = Path(tempfile.mkdtemp(prefix="bench-distributed-"))
            (kept / "in-process.trace").write_bytes(art.trace)
            (kept / "distributed.trace").write_bytes(dist.trace)
            raise SystemExit(
                f"the distributed trace differs from the in-process one ({kept}); the "
                f"distributed run ended {dist.outcome.outcome}: {dist.outcome.reason}"
            )
        assert not launch.restarts, f"restarts in a run without faults: {launch.restarts}"
        remote.append(launch.run_s)
        startup.append(launch.startup_s)
        calls, deferred = launch.calls, launch.deferred
    lo, re_ = statistics.median(local), statistics.median(remote)
    print(f"default active run, {art.metrics.messages} messages, median of {repeats}:")
    print(f"  in-process (cold caches)   {lo:6.3f} s")
    print(f"  10 agent processes, Zenoh  {re_:6.3f} s  ({re_ / lo:.1f}x)")
    print(f"  start-up of the processes  {statistics.median(startup):6.3f} s")
    print(f"  launch_run, all told       {statistics.median(total):6.3f} s")
    print(f"  lockstep calls             {calls} ({deferred} deliveries held back and batched)")
    print("  traces identical: yes")
    print("  each agent process, from its start to its host reachable (median):")
    for agent in sorted(up):
        print(f"    {agent:26s} {statistics.median(up[agent]):5.2f} s")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    main(parser.parse_args().repeats)
