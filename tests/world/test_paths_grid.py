"""The grid of potentially visible nodes: what a point sees, searched among its cell's nodes only,
equals a brute-force check of every node with GEOS."""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from activeobs.domains.library.buildings import grid_building
from activeobs.world.floorplan import XY, FloorPlan
from activeobs.world.paths import PathPlanner

RADIUS_M = 0.3


@functools.cache
def building_planner(places: int, seed: int) -> PathPlanner:
    scenario = grid_building(places, seed=seed)
    return PathPlanner(FloorPlan.from_scenario(scenario), scenario.robot.radius_m)


def brute_force_seen(planner: PathPlanner, xy: XY) -> np.ndarray:
    """Every node a shortest path from `xy` may use (tangency) and that GEOS finds in sight."""
    nodes = np.array([planner.node_xy(i) for i in range(planner.node_count)])
    origin = np.array(xy, dtype=np.float64)
    usable, _ = planner._tangency(None, (origin - nodes)[None])
    candidates = np.flatnonzero(usable[0])
    free = planner._segments_free_geos(
        np.repeat(origin[None], len(candidates), axis=0), nodes[candidates]
    )
    return candidates[free]


def fast_seen(planner: PathPlanner, points: list[XY]) -> list[np.ndarray]:
    planner.forget_searches()
    return [seen.nodes for seen in planner._seen_many(points)]


def in_cells(planner: PathPlanner, xy: XY) -> np.ndarray:
    grid = planner._grid
    assert grid is not None
    cell = grid.cell_of(xy)
    assert cell is not None
    return grid.nodes[grid.indptr[cell] : grid.indptr[cell + 1]]


@pytest.mark.parametrize(("places", "seed"), [(24, 0), (60, 3)])
@settings(max_examples=60, deadline=None)
@given(u=st.floats(0.0, 1.0), v=st.floats(0.0, 1.0), w=st.floats(0.0, 1.0), z=st.floats(0.0, 1.0))
def test_what_a_point_sees_equals_a_brute_force_check(
    places: int, seed: int, u: float, v: float, w: float, z: float
) -> None:
    planner = building_planner(places, seed)
    x0, y0, x1, y1 = planner.free_space.bounds
    a = (x0 + u * (x1 - x0), y0 + v * (y1 - y0))
    b = (x0 + w * (x1 - x0), y0 + z * (y1 - y0))
    assume(planner.is_free(a) and planner.is_free(b))
    # Alone, as a pair (the planner's query) and in a large batch (the travel tables' sweep).
    (alone,) = fast_seen(planner, [a])
    pair = fast_seen(planner, [a, b])
    others = [planner.node_xy(i) for i in range(0, planner.node_count, 5)]
    batch = fast_seen(planner, [a, b, *others])
    expected = brute_force_seen(planner, a)
    np.testing.assert_array_equal(alone, expected)
    np.testing.assert_array_equal(pair[0], expected)
    np.testing.assert_array_equal(batch[0], expected)
    np.testing.assert_array_equal(pair[1], brute_force_seen(planner, b))
    # The grid holds a superset: every node seen from a point is among its cell's nodes.
    assert np.isin(expected, in_cells(planner, a)).all()


def test_points_on_graph_edges_and_nodes_see_as_a_brute_force_check() -> None:
    # A robot travelling along an edge lies exactly on lines grazing obstacle corners.
    planner = building_planner(60, 3)
    rng = np.random.default_rng(5)
    edges = planner.edges[rng.integers(0, len(planner.edges), 80)]
    t = rng.uniform(0.0, 1.0, (80, 1))
    nodes = np.array([planner.node_xy(i) for i in range(planner.node_count)])
    points = nodes[edges[:, 0]] * (1.0 - t) + nodes[edges[:, 1]] * t
    ends = [planner.node_xy(int(i)) for i in edges[:20, 0]]
    candidates = [(float(x), float(y)) for x, y in points.tolist()] + ends
    free = [xy for xy in candidates if planner.is_free(xy)]
    assert len(free) > 50
    for xy, seen in zip(free, fast_seen(planner, free), strict=True):
        np.testing.assert_array_equal(seen, brute_force_seen(planner, xy))
    for k in range(0, len(free), 2):
        for xy, seen in zip(free[k : k + 2], fast_seen(planner, free[k : k + 2]), strict=True):
            np.testing.assert_array_equal(seen, brute_force_seen(planner, xy))


def test_the_grid_prunes_most_nodes_in_a_building() -> None:
    planner = building_planner(60, 3)
    grid = planner._grid
    assert grid is not None
    per_cell = np.diff(grid.indptr)
    assert per_cell.max() < planner.node_count
    assert per_cell.mean() < 0.5 * planner.node_count


def entry_range(planner: PathPlanner, xy: XY) -> range:
    grid = planner._grid
    assert grid is not None
    cell = grid.cell_of(xy)
    assert cell is not None
    return range(int(grid.indptr[cell]), int(grid.indptr[cell + 1]))


@pytest.mark.parametrize(("places", "seed"), [(24, 0), (60, 3)])
@settings(max_examples=40, deadline=None)
@given(u=st.floats(0.0, 1.0), v=st.floats(0.0, 1.0))
def test_each_grid_entry_lists_every_blocker_that_decides(
    places: int, seed: int, u: float, v: float
) -> None:
    # From a point to every node of its cell (usable or not): testing the entry's blockers only
    # decides as testing every blocker does (the pruned ones hide behind listed ones).
    planner = building_planner(places, seed)
    grid = planner._grid
    assert grid is not None
    x0, y0, x1, y1 = planner.free_space.bounds
    xy = (x0 + u * (x1 - x0), y0 + v * (y1 - y0))
    assume(planner.is_free(xy))
    entries = np.array(entry_range(planner, xy), dtype=np.int64)
    node = grid.nodes[entries]
    origins = np.array([xy])
    origin_of = np.zeros(len(node), dtype=np.int64)
    none_exempt = np.full(len(node), -1, dtype=np.int64)
    listed = planner._sees_listed(origins, origin_of, node, none_exempt, entries)
    count = planner._blockers.size
    every_pair = np.repeat(np.arange(len(node)), count)
    every_blocker = np.tile(np.arange(count), len(node))
    targets = planner._nodes[node]
    everything = planner._resolve(origins, origin_of, targets, every_pair, every_blocker)
    np.testing.assert_array_equal(listed, everything)
    # And both equal GEOS against the free space.
    free = planner._segments_free_geos(np.repeat(origins, len(node), axis=0), targets)
    np.testing.assert_array_equal(listed, free)


def test_grid_entries_list_few_blockers() -> None:
    planner = building_planner(60, 3)
    grid = planner._grid
    assert grid is not None
    per_entry = np.diff(grid.blocker_ptr)
    assert len(per_entry) == len(grid.nodes)
    assert per_entry.mean() < 0.25 * planner._blockers.size
