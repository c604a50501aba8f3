"""The planner against a reference: the full visibility graph of the same corners (every pair of
corners that see each other, tested by GEOS against the whole free space) searched by networkx,
as the planner did before it kept only usable edges and searched per goal."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.domains.library.buildings import grid_building
from activeobs.scenario import Scenario
from activeobs.world.floorplan import XY, FloorPlan
from activeobs.world.paths import CLEARANCE_TOL_M, NODE_MARGIN_M, NoPathError, PathPlanner


class Reference:
    """The previous planner's construction: corners of the obstacles inflated by radius plus
    margin, lying in free space; edges between all pairs that see each other."""

    def __init__(self, floorplan: FloorPlan, radius_m: float) -> None:
        check_m = radius_m - CLEARANCE_TOL_M
        room = floorplan.room.buffer(-check_m, join_style="mitre")
        self.free = room.difference(
            shapely.union_all(
                [o.polygon.buffer(check_m, join_style="mitre") for o in floorplan.obstacles]
            )
        )
        shapely.prepare(self.free)
        corners: list[XY] = []
        seen: set[tuple[float, float]] = set()
        for obstacle in floorplan.obstacles:
            ring = obstacle.polygon.buffer(radius_m + NODE_MARGIN_M, join_style="mitre").exterior
            for x, y in list(ring.coords)[:-1]:
                key = (round(x, 9), round(y, 9))
                if key not in seen:
                    seen.add(key)
                    corners.append((float(x), float(y)))
        self.nodes = [c for c in corners if self.free.covers(shapely.Point(c))]
        self.graph = nx.Graph()
        self.graph.add_nodes_from(range(len(self.nodes)))
        for i, j in itertools.combinations(range(len(self.nodes)), 2):
            if self.sees(self.nodes[i], self.nodes[j]):
                self.graph.add_edge(i, j, weight=math.dist(self.nodes[i], self.nodes[j]))

    def sees(self, a: XY, b: XY) -> bool:
        if math.dist(a, b) < 1e-12:
            return bool(self.free.covers(shapely.Point(a)))
        return bool(self.free.covers(shapely.LineString([a, b])))

    def length_m(self, start: XY, goal: XY) -> float | None:
        """The shortest length, or None if no path."""
        if not (self.free.covers(shapely.Point(start)) and self.free.covers(shapely.Point(goal))):
            return None
        if self.sees(start, goal):
            return math.dist(start, goal)
        graph = self.graph.copy()
        for name, end in (("start", start), ("goal", goal)):
            for k, node in enumerate(self.nodes):
                if self.sees(end, node):
                    graph.add_edge(name, k, weight=math.dist(end, node))
        try:
            return float(nx.dijkstra_path_length(graph, "start", "goal"))
        except (nx.NetworkXNoPath, nx.NodeNotFound):
            return None


@pytest.fixture(scope="module")
def library_reference(library_plan: FloorPlan, library_scenario: Scenario) -> Reference:
    return Reference(library_plan, library_scenario.robot.radius_m)


def _compare(planner: PathPlanner, reference: Reference, start: XY, goal: XY) -> None:
    expected = reference.length_m(start, goal)
    try:
        path = planner.plan(start, goal)
    except NoPathError:
        assert expected is None, (start, goal)
        return
    assert expected is not None, (start, goal)
    assert path.length_m == pytest.approx(expected, abs=1e-9), (start, goal)


def test_same_corners_as_the_reference(
    library_planner: PathPlanner, library_reference: Reference
) -> None:
    assert [library_planner.node_xy(i) for i in range(library_planner.node_count)] == (
        library_reference.nodes
    )
    # Only usable edges are kept, and every one is a reference edge.
    kept = {tuple(e) for e in library_planner.edges.tolist()}
    assert 0 < len(kept) < library_reference.graph.number_of_edges()
    assert all(library_reference.graph.has_edge(i, j) for i, j in kept)


def test_same_lengths_as_the_reference_for_many_random_pairs(
    library_plan: FloorPlan, library_planner: PathPlanner, library_reference: Reference
) -> None:
    rng = np.random.default_rng(11)
    width, height = library_plan.room.bounds[2:]
    points: list[XY] = []
    while len(points) < 600:
        xy = (float(rng.uniform(0, width)), float(rng.uniform(0, height)))
        if library_planner.is_free(xy):
            points.append(xy)
    access = [p.access_pose.xy() for p in library_plan.places.values()]
    pairs = list(zip(points[::2], points[1::2], strict=True))
    pairs += [(a, b) for a in access for b in access]
    pairs += [(points[k], access[k % len(access)]) for k in range(100)]
    for start, goal in pairs:
        _compare(library_planner, library_reference, start, goal)


@settings(max_examples=150, deadline=None)
@given(
    sx=st.floats(0.0, 16.0),
    sy=st.floats(0.0, 10.0),
    gx=st.floats(0.0, 16.0),
    gy=st.floats(0.0, 10.0),
)
def test_same_lengths_as_the_reference_anywhere(
    library_planner: PathPlanner,
    library_reference: Reference,
    sx: float,
    sy: float,
    gx: float,
    gy: float,
) -> None:
    _compare(library_planner, library_reference, (sx, sy), (gx, gy))


def test_hugging_an_obstacle_within_the_node_margin(
    library_planner: PathPlanner, library_reference: Reference
) -> None:
    # Starts between the inflated obstacle and its corners' margin, where a line to a corner
    # runs into the obstacle's side: the path follows the side to the corner.
    for start in ((0.5814436018910705, 1.5999306531386448), (0.7005, 2.0), (0.65, 3.4005)):
        assert library_planner.is_free(start)
        for goal in ((4.370415054517206, 4.093936651384934), (8.0, 0.8), (1.2, 8.5)):
            _compare(library_planner, library_reference, start, goal)


def test_same_lengths_as_the_reference_in_a_generated_building() -> None:
    scenario = grid_building(24, seed=1)
    plan = FloorPlan.from_scenario(scenario)
    planner = PathPlanner(plan, scenario.robot.radius_m)
    reference = Reference(plan, scenario.robot.radius_m)
    rng = np.random.default_rng(5)
    width, height = plan.room.bounds[2:]
    points: list[XY] = []
    while len(points) < 300:
        xy = (float(rng.uniform(0, width)), float(rng.uniform(0, height)))
        if planner.is_free(xy):
            points.append(xy)
    for start, goal in zip(points[::2], points[1::2], strict=True):
        _compare(planner, reference, start, goal)
