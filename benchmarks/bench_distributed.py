"""The default active run in-process vs with every agent in its own process.

Prints the wall time of the run itself (agents already up) with the launcher's calls on its
Unix socket (the default) and as Zenoh queries, the start-up of the agent processes (from
their start to every host reachable), the lockstep calls made, and how long each agent process
took to build its agent. Goals: the distributed run within 2x of in-process, start-up within
3 s. The three kinds of run are interleaved, repeat by repeat, so that a slow minute of the
machine does not fall on one of them only.

    python benchmarks/bench_distributed.py [--repeats N]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from activeobs.distributed.launcher import CALL_PATHS, launch_run
from activeobs.experiments.run import RunArtifacts, RunContext, run_scenario
from activeobs.planning.engines import make_planner
from activeobs.scenario import load_scenario
from activeobs.scenario.schema import Scenario


def in_process(scenario: Scenario, context: RunContext) -> tuple[float, RunArtifacts]:
    # As in a fresh process (and as each agent process starts): a cold plan memo, and a
    # simulator and map services of its own, whose path caches are empty. They are built
    # before the clock starts, as the agent processes build theirs before the run.
    cold = RunContext(scenario, domain=context.domain, planner=make_planner("fast-downward"))
    cold.simulator()
    assert cold.services is not None
    t0 = time.perf_counter()
    art = run_scenario(scenario, "active", context=cold)
    return time.perf_counter() - t0, art


def main(repeats: int) -> None:
    scenario = load_scenario("library")
    context = RunContext.for_scenario(scenario)
    local: list[float] = []
    remote: dict[str, list[float]] = {calls: [] for calls in CALL_PATHS}
    startup: list[float] = []
    up: dict[str, list[float]] = {}
    calls_made = deferred = 0
    art = None
    for _ in range(repeats):
        seconds, art = in_process(scenario, context)
        local.append(seconds)
        for calls in CALL_PATHS:
            with tempfile.TemporaryDirectory() as tmp:
                dist, launch = launch_run(scenario, "active", workdir=Path(tmp), calls=calls)
            if dist.trace != art.trace:
                kept = Path(tempfile.mkdtemp(prefix="bench-distributed-"))
                (kept / "in-process.trace").write_bytes(art.trace)
                (kept / "distributed.trace").write_bytes(dist.trace)
                raise SystemExit(
                    f"the distributed trace ({calls}) differs from the in-process one ({kept});"
                    f" the distributed run ended {dist.outcome.outcome}: {dist.outcome.reason}"
                )
            assert not launch.restarts, f"restarts in a run without faults: {launch.restarts}"
            remote[calls].append(launch.run_s)
            if calls == "socket":
                startup.append(launch.startup_s)
                for agent, up_s in launch.up_s().items():
                    up.setdefault(agent, []).append(up_s)
            calls_made, deferred = launch.calls, launch.deferred
    assert art is not None
    lo = statistics.median(local)
    print(f"default active run, {art.metrics.messages} messages, median of {repeats}:")
    rows = [("in-process (cold caches)", lo)]
    rows += [
        (f"10 processes, calls {how}", statistics.median(remote[calls]))
        for calls, how in (("socket", "on a Unix socket"), ("zenoh", "as Zenoh queries"))
    ]
    for label, seconds in rows:
        ratio = "" if seconds is lo else f"  ({seconds / lo:.2f}x)"
        print(f"  {label:40s} {seconds:6.3f} s{ratio}")
    print(f"  {'start-up of the processes':40s} {statistics.median(startup):6.3f} s")
    print(f"  lockstep calls: {calls_made} ({deferred} deliveries held back)")
    print("  traces identical: yes")
    print("  each agent process, from its start to its host reachable (median):")
    for agent in sorted(up):
        print(f"    {agent:26s} {statistics.median(up[agent]):5.2f} s")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    main(parser.parse_args().repeats)
