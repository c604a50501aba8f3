"""Simulator and path-planner speed on the default library scenario.

    python benchmarks/bench_sim.py [--repeats 7] [--queries 2000]

Prints simulated seconds per wall second for a scripted tour (navigate to and scan every shelf and
table), stepping like a runtime (one advance per scheduling tick, with feedback) and stepping
exactly from event to event; then the planner's time per query, cold and cached.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time
from collections.abc import Callable

import numpy as np

from activeobs.robot.skills import NavigateGoal, ScanGoal, SkillState
from activeobs.scenario import Scenario, load_scenario
from activeobs.sim import WorldSim
from activeobs.world.floorplan import FloorPlan
from activeobs.world.paths import NoPathError, PathPlanner
from activeobs.world.viewpoints import Viewpoints
from activeobs.world.visibility import CameraModel


def tour(sim: WorldSim, step: Callable[[WorldSim], object]) -> float:
    """Visit every place in map order: navigate there, then scan it. Returns virtual seconds."""
    sim.reset()
    for place in sim.floorplan.places:
        for goal in (NavigateGoal(place=place), ScanGoal(place)):
            goal_id = sim.send_goal(goal)
            while sim.state(goal_id) is SkillState.ACTIVE:
                step(sim)
            sim.poll()
    return sim.now_s


def bench_tour(scenario: Scenario, repeats: int) -> None:
    tick_s = scenario.scheduling.tick_s

    def by_tick(sim: WorldSim) -> object:
        return sim.step(tick_s)

    def by_event(sim: WorldSim) -> object:
        next_s = sim.next_event_s()
        assert next_s is not None
        return sim.advance(next_s)

    for label, step in ((f"tick {tick_s} s", by_tick), ("event to event", by_event)):
        for cache in ("cold", "warm"):
            ratios, walls, virtual_s = [], [], 0.0
            sim = WorldSim(scenario)
            if cache == "warm":
                tour(sim, step)
            for _ in range(repeats):
                if cache == "cold":
                    sim.planner.cache_clear()
                t0 = time.perf_counter()
                virtual_s = tour(sim, step)
                wall_s = time.perf_counter() - t0
                walls.append(wall_s)
                ratios.append(virtual_s / wall_s)
            print(
                f"tour ({label}, {cache} path cache): {virtual_s:7.1f} s simulated in "
                f"{statistics.median(walls) * 1e3:6.2f} ms wall (median of {repeats}) -> "
                f"{statistics.median(ratios):10,.0f}x real time"
            )


def bench_planner(scenario: Scenario, queries: int) -> None:
    floorplan = FloorPlan.from_scenario(scenario)
    t0 = time.perf_counter()
    planner = PathPlanner(floorplan, scenario.robot.radius_m, cache_size=2 * queries)
    build_ms = (time.perf_counter() - t0) * 1e3
    print(
        f"planner build: {build_ms:.1f} ms ({planner.node_count} nodes, {len(planner.edges)} edges)"
    )
    t0 = time.perf_counter()
    viewpoints = Viewpoints(floorplan, CameraModel.from_scenario(scenario.camera), planner)
    _ = [viewpoints[place] for place in viewpoints]  # computed on first use: all of them
    print(
        f"viewpoints for {len(floorplan.places)} places: {(time.perf_counter() - t0) * 1e3:.1f} ms"
    )

    rng = np.random.default_rng(0)
    room = scenario.world.room
    pairs: list[tuple[tuple[float, float], tuple[float, float]]] = []
    while len(pairs) < queries:
        a = (float(rng.uniform(0, room.width_m)), float(rng.uniform(0, room.height_m)))
        b = (float(rng.uniform(0, room.width_m)), float(rng.uniform(0, room.height_m)))
        if planner.is_free(a) and planner.is_free(b):
            pairs.append((a, b))

    def timed() -> list[float]:
        out = []
        for a, b in pairs:
            t = time.perf_counter()
            with contextlib.suppress(NoPathError):  # a failed query is timed like any other
                planner.plan(a, b)
            out.append((time.perf_counter() - t) * 1e6)
        return out

    planner.cache_clear()
    planner.forget_searches()  # per-goal searches too: every pair is new to the planner
    for label, samples in (("cold", timed()), ("cached", timed())):
        p99 = float(np.percentile(samples, 99))
        print(
            f"plan() {label:6s}: median {statistics.median(samples):7.1f} us, "
            f"p99 {p99:7.1f} us over {len(samples)} random free start/goal pairs"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="library")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--queries", type=int, default=2000)
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    bench_tour(scenario, args.repeats)
    bench_planner(scenario, args.queries)


if __name__ == "__main__":
    main()
