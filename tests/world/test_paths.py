from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from activeobs.scenario import Scenario
from activeobs.world.floorplan import XY, FloorPlan
from activeobs.world.paths import NoPathError, Path, PathPlanner

RADIUS_M = 0.3


def densify(waypoints: tuple[XY, ...], step_m: float = 0.01) -> np.ndarray:
    points = [np.asarray(waypoints[0])]
    for a, b in itertools.pairwise(waypoints):
        n = max(1, math.ceil(math.dist(a, b) / step_m))
        t = np.linspace(0.0, 1.0, n + 1)[1:, None]
        points.append(np.asarray(a) + t * (np.asarray(b) - np.asarray(a)))
    return np.vstack(points)


def assert_collision_free(plan: FloorPlan, waypoints: tuple[XY, ...], radius_m: float) -> None:
    pts = densify(waypoints)
    geoms = shapely.points(pts)
    for obstacle in plan.obstacles:
        clearance = shapely.distance(obstacle.polygon, geoms)
        assert clearance.min() >= radius_m - 1e-6, obstacle.name
    minx, miny, maxx, maxy = plan.room.bounds
    assert pts[:, 0].min() >= minx + radius_m - 1e-6
    assert pts[:, 1].min() >= miny + radius_m - 1e-6
    assert pts[:, 0].max() <= maxx - radius_m + 1e-6
    assert pts[:, 1].max() <= maxy - radius_m + 1e-6


xs = st.floats(0.0, 16.0, allow_nan=False)
ys = st.floats(0.0, 10.0, allow_nan=False)


@settings(max_examples=100, deadline=None)
@given(sx=xs, sy=ys, gx=xs, gy=ys)
def test_paths_never_enter_furniture_or_walls(
    library_plan: FloorPlan,
    library_planner: PathPlanner,
    sx: float,
    sy: float,
    gx: float,
    gy: float,
) -> None:
    start, goal = (sx, sy), (gx, gy)
    assume(library_planner.is_free(start))
    try:
        path = library_planner.plan(start, goal)
    except NoPathError as exc:
        # The only way to fail in the library: the goal itself is blocked.
        assert not library_planner.is_free(goal)
        assert exc.reason.startswith(f"goal ({gx:.2f}, {gy:.2f}) is ")
        return
    assert path.waypoints[0] == start and path.waypoints[-1] == goal
    assert path.length_m == pytest.approx(
        sum(math.dist(a, b) for a, b in zip(path.waypoints, path.waypoints[1:], strict=False))
    )
    assert path.length_m >= math.dist(start, goal) - 1e-9
    assert_collision_free(library_plan, path.waypoints, RADIUS_M)


def test_straight_line_when_nothing_is_in_the_way(library_planner: PathPlanner) -> None:
    path = library_planner.plan((6.0, 1.0), (9.0, 1.5))
    assert path.waypoints == ((6.0, 1.0), (9.0, 1.5))
    assert path.length_m == pytest.approx(math.dist((6.0, 1.0), (9.0, 1.5)))


def test_path_goes_around_a_table_tightly(library_planner: PathPlanner) -> None:
    # Straight through table_1 ([9.4, 10.6] x [3.1, 3.9]) is blocked; around it costs a little.
    start, goal = (10.0, 2.2), (10.0, 4.8)
    path = library_planner.plan(start, goal)
    assert len(path.waypoints) == 4
    # Via the inflated corners at (9.1 or 10.9, 2.8 and 4.2), plus the node margin.
    expected_m = math.dist(start, (10.9, 2.8)) + 1.4 + math.dist((10.9, 4.2), goal)
    assert path.length_m == pytest.approx(expected_m, abs=0.01)


def test_goal_inside_inflated_furniture_names_it(library_planner: PathPlanner) -> None:
    with pytest.raises(NoPathError) as info:
        library_planner.plan((8.0, 0.8), (2.8, 4.8))
    assert str(info.value) == "goal (2.80, 4.80) is inside table_2 (inflated by the robot radius)"
    assert isinstance(info.value, ValueError)
    # Just outside the furniture but within the radius is still inside the inflated shape.
    with pytest.raises(NoPathError, match="inside table_2"):
        library_planner.plan((8.0, 0.8), (2.8, 5.2 + RADIUS_M - 0.01))
    with pytest.raises(NoPathError, match=r"goal \(15\.90, 5\.00\) is outside the room"):
        library_planner.plan((8.0, 0.8), (15.9, 5.0))
    with pytest.raises(NoPathError, match=r"^start \(2\.80, 4\.80\) is inside table_2"):
        library_planner.plan((2.8, 4.8), (8.0, 0.8))


def test_enclosed_goal_has_no_path(make_small_room: Callable[..., Scenario]) -> None:
    box = [
        ((5.0, 5.0), (7.0, 5.0)),
        ((7.0, 5.0), (7.0, 7.5)),
        ((7.0, 7.5), (5.0, 7.5)),
        ((5.0, 7.5), (5.0, 5.0)),
    ]
    scenario = make_small_room(
        world={
            "room": {"width_m": 10.0, "height_m": 8.0},
            "walls": [{"start": a, "end": b, "thickness_m": 0.1} for a, b in box],
            "places": [],
        },
        objects=[],
    )
    planner = PathPlanner(FloorPlan.from_scenario(scenario), RADIUS_M)
    assert planner.is_free((6.0, 6.2))
    assert not planner.reachable((2.0, 1.0), (6.0, 6.2))
    with pytest.raises(
        NoPathError,
        match=r"^no collision-free path from \(2\.00, 1\.00\) to "
        r"\(6\.00, 6\.20\)$",
    ):
        planner.plan((2.0, 1.0), (6.0, 6.2))
    # Inside the box the robot can still move.
    assert planner.plan((5.5, 5.6), (6.5, 6.9)).length_m == pytest.approx(
        math.dist((5.5, 5.6), (6.5, 6.9))
    )


def test_queries_are_memoised(library_scenario: Scenario, library_plan: FloorPlan) -> None:
    planner = PathPlanner(library_plan, library_scenario.robot.radius_m, cache_size=2)
    first = planner.plan((8.0, 0.8), (1.2, 7.0))
    again = planner.plan((8.0, 0.8), (1.2, 7.0))
    assert again is first
    info = planner.cache_info()
    assert (info.hits, info.misses, info.maxsize) == (1, 1, 2)
    planner.plan((8.0, 0.8), (1.2, 2.5))
    planner.plan((8.0, 0.8), (3.6, 8.1))
    assert planner.cache_info().currsize == 2  # bounded


def test_path_through_drops_repeated_points() -> None:
    path = Path.through([(0.0, 0.0), (0.0, 0.0), (3.0, 4.0)])
    assert path.waypoints == ((0.0, 0.0), (3.0, 4.0))
    assert path.length_m == 5.0
    assert Path.through([(1.0, 1.0), (1.0, 1.0)]).waypoints == ((1.0, 1.0), (1.0, 1.0))


def test_graph_nodes_lie_just_outside_the_inflated_obstacles(
    library_planner: PathPlanner,
) -> None:
    assert library_planner.node_count > 0
    for index in range(library_planner.node_count):
        xy = library_planner.node_xy(index)
        point = shapely.Point(xy)
        for _, inflated in library_planner.inflated_obstacles:
            assert not inflated.contains(point)
        assert library_planner.free_space.contains(point)


# -- batched queries, caches and determinism ----------------------------------------------------

points = st.tuples(st.floats(0.0, 16.0), st.floats(0.0, 10.0))


def _plan_or_none(planner: PathPlanner, start: XY, goal: XY) -> Path | None:
    try:
        return planner.plan(start, goal)
    except NoPathError:
        return None


@settings(max_examples=40, deadline=None)
@given(
    starts=st.lists(points, min_size=1, max_size=6), goals=st.lists(points, min_size=1, max_size=6)
)
def test_batched_tables_equal_single_plans(
    library_plan: FloorPlan, starts: list[XY], goals: list[XY]
) -> None:
    # A fresh planner per example: the table must not depend on what plan() cached before.
    planner = PathPlanner(library_plan, RADIUS_M)
    paths = planner.path_matrix(starts, goals)
    lengths = planner.length_matrix(starts, goals)
    assert lengths.shape == (len(starts), len(goals))
    for i, start in enumerate(starts):
        assert planner.lengths_from(start, goals).tolist() == lengths[i].tolist()
        for j, goal in enumerate(goals):
            single = _plan_or_none(PathPlanner(library_plan, RADIUS_M), start, goal)
            assert paths[i][j] == single
            assert lengths[i, j] == (math.inf if single is None else single.length_m)


def test_a_path_does_not_depend_on_what_was_cached(library_plan: FloorPlan) -> None:
    rng = np.random.default_rng(3)
    probe = PathPlanner(library_plan, RADIUS_M)
    pairs: list[tuple[XY, XY]] = []
    while len(pairs) < 60:
        a = (float(rng.uniform(0, 16)), float(rng.uniform(0, 10)))
        b = (float(rng.uniform(0, 16)), float(rng.uniform(0, 10)))
        if probe.is_free(a) and probe.is_free(b):
            pairs.append((a, b))
    first = PathPlanner(library_plan, RADIUS_M)
    expected = [_plan_or_none(first, a, b) for a, b in pairs]
    second = PathPlanner(library_plan, RADIUS_M)
    assert second.edges.tolist() == first.edges.tolist()
    # Warm the caches in another order, and through the batched call, then plan again.
    second.path_matrix([b for _, b in pairs], [a for a, _ in pairs][::-1])
    again = [_plan_or_none(second, a, b) for a, b in reversed(pairs)][::-1]
    assert again == expected
    second.cache_clear()
    second.forget_searches()
    assert second.tree_cache_info().currsize == 0
    assert [_plan_or_none(second, a, b) for a, b in pairs] == expected


def test_one_search_per_goal_serves_every_start(library_planner: PathPlanner) -> None:
    planner = library_planner
    planner.cache_clear()
    planner.forget_searches()
    goal = (3.6, 8.1)
    for start in ((8.0, 0.8), (14.0, 1.0), (15.0, 9.0), (12.0, 2.0)):
        planner.plan(start, goal)
    info = planner.tree_cache_info()
    assert info.currsize == 1
    assert info.misses == 1


def test_regions_of_many_points_match_one_by_one(library_planner: PathPlanner) -> None:
    rng = np.random.default_rng(9)
    xy = rng.uniform((0.0, 0.0), (16.0, 10.0), size=(300, 2))
    regions = library_planner.regions_of(xy)
    for (x, y), region in zip(xy.tolist(), regions.tolist(), strict=True):
        one = library_planner.region_of((x, y))
        assert region == (-1 if one is None else one)
    assert (regions >= 0).any() and (regions < 0).any()


def test_paths_in_a_generated_building_avoid_obstacles() -> None:
    from activeobs.domains.library.buildings import grid_building

    scenario = grid_building(60, seed=2)
    plan = FloorPlan.from_scenario(scenario)
    planner = PathPlanner(plan, scenario.robot.radius_m)
    start = plan.start_pose.xy()
    goals = [p.access_pose.xy() for p in plan.places.values()]
    lengths = planner.lengths_from(start, goals)
    assert np.isfinite(lengths).all()  # every access pose is reachable from the start
    for goal, length_m in zip(goals[::7], lengths[::7].tolist(), strict=True):
        path = planner.plan(start, goal)
        assert path.length_m == length_m >= math.dist(start, goal) - 1e-9
        assert_collision_free(plan, path.waypoints, scenario.robot.radius_m)


def test_tables_equal_plans_from_and_to_graph_nodes(library_plan: FloorPlan) -> None:
    # A robot stopped exactly on a corner: the first or last leg has length zero.
    planner = PathPlanner(library_plan, RADIUS_M)
    nodes = [planner.node_xy(i) for i in range(0, planner.node_count, 3)]
    places = [p.access_pose.xy() for p in library_plan.places.values()]
    lengths = planner.length_matrix(nodes + places, places + nodes)
    for i, start in enumerate(nodes + places):
        for j, goal in enumerate(places + nodes):
            single = _plan_or_none(PathPlanner(library_plan, RADIUS_M), start, goal)
            assert lengths[i, j] == (math.inf if single is None else single.length_m)
