"""Path planner scale: set-up and query times on generated buildings of 6 to 1,000 places.

    python benchmarks/bench_paths.py [--sizes 6,24,96,200,1000] [--queries 400] [--seed 0]

For each building (`activeobs.domains.library.buildings.grid_building`) it prints the set-up
time of the planner alone and of `FloorPlanServices.from_scenario` (floor plan, planner and
coverage viewpoints, as agents build them, with every place's viewpoints asked for: they are made
on first use); `plan()` from random free poses to random free poses with every cache cleared
(cold), the same pairs again (memoised), and from fresh random poses to up to 100 places once each
place's search tree exists (what an agent on the move asks); and the travel-cost table between
those places' access poses in one batched call.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import time
from collections.abc import Callable, Sequence

# BLAS threads spinning after a call would only steal the second core from the measurement.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from activeobs.agents.map_services import FloorPlanServices
from activeobs.domains.library.buildings import grid_building
from activeobs.scenario import check_scenario
from activeobs.world.floorplan import XY, FloorPlan
from activeobs.world.paths import NoPathError, PathPlanner

TABLE_PLACES = 100


def free_points(planner: PathPlanner, plan: FloorPlan, count: int, seed: int) -> list[XY]:
    rng = np.random.default_rng(seed)
    _, _, width_m, height_m = plan.room.bounds
    points: list[XY] = []
    while len(points) < count:
        xy = (float(rng.uniform(0.0, width_m)), float(rng.uniform(0.0, height_m)))
        if planner.is_free(xy):
            points.append(xy)
    return points


def timed_ms(call: Callable[[], object]) -> float:
    t0 = time.perf_counter()
    with contextlib.suppress(NoPathError):  # a failed query is timed like any other
        call()
    return (time.perf_counter() - t0) * 1e3


def summary(samples_ms: Sequence[float]) -> str:
    p99 = float(np.percentile(samples_ms, 99))
    return f"median {statistics.median(samples_ms):6.3f} ms, p99 {p99:6.3f} ms"


def bench(n_places: int, queries: int, seed: int) -> None:
    scenario = grid_building(n_places, seed=seed)
    problems = check_scenario(scenario)
    assert not problems, problems
    t0 = time.perf_counter()
    plan = FloorPlan.from_scenario(scenario)
    planner = PathPlanner(plan, scenario.robot.radius_m)
    planner_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    services = FloorPlanServices.from_scenario(scenario)
    _ = [services.viewpoints(place) for place in plan.places]
    services_s = time.perf_counter() - t0
    width_m, height_m = scenario.world.room.width_m, scenario.world.room.height_m
    print(
        f"{n_places:5d} places ({width_m:.0f} x {height_m:.0f} m, {len(scenario.world.walls)} "
        f"walls): {planner.node_count} nodes, {len(planner.edges)} edges"
    )
    print(
        f"      set-up: planner {planner_s:6.3f} s, "
        f"FloorPlanServices.from_scenario {services_s:6.3f} s"
    )

    points = free_points(planner, plan, 2 * queries, seed)
    pairs = list(zip(points[::2], points[1::2], strict=True))

    def cold(a: XY, b: XY) -> float:
        planner.cache_clear()
        planner.forget_searches()
        return timed_ms(lambda: planner.plan(a, b))

    cold_ms = [cold(a, b) for a, b in pairs]
    for a, b in pairs:  # memoise every pair
        with contextlib.suppress(NoPathError):
            planner.plan(a, b)
    cached_ms = [timed_ms(lambda a=a, b=b: planner.plan(a, b)) for a, b in pairs]
    print(f"      plan() cold, random pose to random pose:   {summary(cold_ms)}")
    print(f"      plan() memoised, the same pairs:           {summary(cached_ms)}")

    # Up to 100 places: their search trees all stay cached.
    table = [p.access_pose.xy() for p in plan.places.values()][:TABLE_PLACES]
    for goal in table:
        with contextlib.suppress(NoPathError):
            planner.plan(plan.start_pose.xy(), goal)
    moving = free_points(planner, plan, queries, seed + 1)
    targets = [table[k % len(table)] for k in range(len(moving))]
    moving_ms = [
        timed_ms(lambda a=a, b=b: planner.plan(a, b)) for a, b in zip(moving, targets, strict=True)
    ]
    print(f"      plan() new pose to a place (trees built):  {summary(moving_ms)}")

    planner.cache_clear()
    planner.forget_searches()
    t0 = time.perf_counter()
    lengths = planner.length_matrix(table, table)
    table_cold_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    planner.length_matrix(table, table)
    table_warm_s = time.perf_counter() - t0
    assert np.isfinite(lengths).all()
    print(
        f"      length_matrix {len(table)} x {len(table)} places: {table_cold_s * 1e3:7.1f} ms "
        f"cold, {table_warm_s * 1e3:7.1f} ms with searches cached"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="6,24,96,200,1000")
    parser.add_argument("--queries", type=int, default=400)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for n_places in (int(s) for s in args.sizes.split(",")):
        bench(n_places, args.queries, args.seed)


if __name__ == "__main__":
    main()
