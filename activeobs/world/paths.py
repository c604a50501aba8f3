"""Shortest collision-free paths for a disc robot, on a visibility graph.

The free space is the room shrunk by the robot radius minus every obstacle inflated by it.
Inflation uses mitre joins, so an inflated rectangle is still a rectangle and the visibility graph
needs only its corners; the inflated corners are a little further than the radius from the
obstacle, which errs on the safe side. Graph nodes sit `NODE_MARGIN_M` outside the inflated
obstacles so that edges grazing an obstacle stay strictly in free space.

Shortest paths between all graph nodes are computed once at construction (networkx); a query only
finds which nodes the start and the goal see (one vectorised shapely call each) and picks the best
pair, so its cost does not depend on running a graph search.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from activeobs.world.floorplan import XY, FloorPlan

NODE_MARGIN_M = 1e-3
# Collision checks accept a path touching the inflated obstacles up to this much inside them, so
# that a robot stopped on a graph edge (floating point) can still plan from where it is.
CLEARANCE_TOL_M = 1e-7
DEFAULT_CACHE_SIZE = 4096


class NoPathError(ValueError):
    """No collision-free path; `reason` says which end is blocked or that none connects."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _fmt(xy: XY) -> str:
    return f"({xy[0]:.2f}, {xy[1]:.2f})"


@dataclass(frozen=True)
class Path:
    """A polyline from start to goal (both included)."""

    waypoints: tuple[XY, ...]
    length_m: float

    @classmethod
    def through(cls, waypoints: Sequence[XY]) -> Path:
        """A path through `waypoints`, dropping consecutive duplicates."""
        kept: list[XY] = [waypoints[0]]
        for xy in waypoints[1:]:
            if math.dist(xy, kept[-1]) > 1e-12:
                kept.append(xy)
        if len(kept) == 1:
            kept.append(waypoints[-1])
        length_m = sum(math.dist(a, b) for a, b in itertools.pairwise(kept))
        return cls(tuple(kept), length_m)

    def as_linestring(self) -> LineString:
        return LineString(self.waypoints)


def _mitre(geometry: BaseGeometry, distance_m: float) -> BaseGeometry:
    return geometry.buffer(distance_m, join_style="mitre")


class PathPlanner:
    """Plans on a visibility graph built once for one floor plan and robot radius."""

    def __init__(
        self, floorplan: FloorPlan, robot_radius_m: float, *, cache_size: int = DEFAULT_CACHE_SIZE
    ) -> None:
        if robot_radius_m <= CLEARANCE_TOL_M:
            raise ValueError(f"robot radius must be positive, got {robot_radius_m}")
        self._radius_m = robot_radius_m
        obstacles = floorplan.obstacles
        self._obstacle_names = tuple(o.name for o in obstacles)
        self._inflated = tuple(_mitre(o.polygon, robot_radius_m) for o in obstacles)
        self._free = _mitre(floorplan.room, -robot_radius_m).difference(
            shapely.union_all(self._inflated)
        )
        check_radius_m = robot_radius_m - CLEARANCE_TOL_M
        self._room_check = _mitre(floorplan.room, -check_radius_m)
        self._free_check = self._room_check.difference(
            shapely.union_all([_mitre(o.polygon, check_radius_m) for o in obstacles])
        )
        shapely.prepare(self._free_check)
        shapely.prepare(self._room_check)
        self._obstacle_index = shapely.STRtree(self._inflated)
        self._free_parts = tuple(shapely.get_parts(self._free_check))
        for part in self._free_parts:
            shapely.prepare(part)

        self._nodes = self._graph_nodes(floorplan)
        self._graph = self._visibility_graph()
        self._dist_m, self._node_paths = self._all_pairs()
        self._plan_cached = functools.lru_cache(maxsize=cache_size)(self._plan_uncached)

    # -- construction -------------------------------------------------------------------------

    def _graph_nodes(self, floorplan: FloorPlan) -> NDArray[np.float64]:
        candidates: list[XY] = []
        seen: set[tuple[float, float]] = set()
        for obstacle in floorplan.obstacles:
            ring = _mitre(obstacle.polygon, self._radius_m + NODE_MARGIN_M).exterior
            for x, y in list(ring.coords)[:-1]:
                key = (round(x, 9), round(y, 9))
                if key not in seen:
                    seen.add(key)
                    candidates.append((float(x), float(y)))
        if not candidates:
            return np.empty((0, 2))
        points = np.array(candidates)
        inside = shapely.covers(self._free_check, shapely.points(points))
        return np.asarray(points[inside], dtype=np.float64).reshape(-1, 2)

    def _segments_free(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether each segment a[i]-b[i] lies in free space (vectorised)."""
        coords = np.stack([a, b], axis=1)
        free = np.asarray(shapely.covers(self._free_check, shapely.linestrings(coords)), bool)
        # A zero-length segment is not a valid line; it is free where its point is.
        degenerate = np.hypot(*(b - a).T) < 1e-12
        if degenerate.any():
            free[degenerate] = shapely.covers(self._free_check, shapely.points(a[degenerate]))
        return free

    def _visibility_graph(self) -> nx.Graph:
        graph = nx.Graph()
        n = len(self._nodes)
        graph.add_nodes_from(range(n))
        if n < 2:
            return graph
        i, j = np.triu_indices(n, k=1)
        visible = self._segments_free(self._nodes[i], self._nodes[j])
        lengths = np.hypot(*(self._nodes[j] - self._nodes[i]).T)
        graph.add_weighted_edges_from(
            (int(a), int(b), float(w))
            for a, b, w in zip(i[visible], j[visible], lengths[visible], strict=True)
        )
        return graph

    def _all_pairs(self) -> tuple[NDArray[np.float64], dict[int, dict[int, list[int]]]]:
        n = len(self._nodes)
        dist_m = np.full((n, n), np.inf)
        paths: dict[int, dict[int, list[int]]] = {}
        for source, (lengths, node_paths) in nx.all_pairs_dijkstra(self._graph):
            for target, length_m in lengths.items():
                dist_m[source, target] = length_m
            paths[source] = node_paths
        return dist_m, paths

    # -- queries ------------------------------------------------------------------------------

    @property
    def robot_radius_m(self) -> float:
        return self._radius_m

    @property
    def free_space(self) -> BaseGeometry:
        """Where the robot's centre may be (nominal, without the numerical tolerance)."""
        return self._free

    @property
    def inflated_obstacles(self) -> tuple[tuple[str, BaseGeometry], ...]:
        return tuple(zip(self._obstacle_names, self._inflated, strict=True))

    @property
    def graph(self) -> nx.Graph:
        """The visibility graph; node attribute-free, node i is at `node_xy(i)`."""
        return self._graph

    def node_xy(self, index: int) -> XY:
        x, y = self._nodes[index]
        return (float(x), float(y))

    def is_free(self, xy: XY) -> bool:
        return bool(self._free_check.covers(Point(xy)))

    def region_of(self, xy: XY) -> int | None:
        """Index of the connected part of free space holding `xy`, or None if blocked."""
        point = Point(xy)
        for index, part in enumerate(self._free_parts):
            if part.covers(point):
                return index
        return None

    def reachable(self, a_xy: XY, b_xy: XY) -> bool:
        """Whether a collision-free path joins the two points (both in one free region)."""
        region = self.region_of(a_xy)
        return region is not None and region == self.region_of(b_xy)

    def segment_free(self, a: XY, b: XY) -> bool:
        return bool(self._segments_free(np.array([a], float), np.array([b], float))[0])

    def blocked_reason(self, xy: XY, role: str) -> str | None:
        """Why the robot's centre cannot be at `xy`, or None if it can."""
        point = Point(xy)
        if self._free_check.covers(point):
            return None
        if not self._room_check.covers(point):
            return f"{role} {_fmt(xy)} is outside the room (shrunk by the robot radius)"
        hits = sorted(int(i) for i in self._obstacle_index.query(point, predicate="intersects"))
        if hits:
            name = self._obstacle_names[hits[0]]
            return f"{role} {_fmt(xy)} is inside {name} (inflated by the robot radius)"
        return f"{role} {_fmt(xy)} is not in free space"

    def plan(self, start_xy: XY, goal_xy: XY) -> Path:
        """The shortest collision-free path; raises NoPathError. Memoised per (start, goal)."""
        start = (float(start_xy[0]), float(start_xy[1]))
        goal = (float(goal_xy[0]), float(goal_xy[1]))
        return self._plan_cached(start, goal)

    def cache_info(self) -> functools._CacheInfo:
        return self._plan_cached.cache_info()

    def cache_clear(self) -> None:
        self._plan_cached.cache_clear()

    def _plan_uncached(self, start: XY, goal: XY) -> Path:
        for xy, role in ((goal, "goal"), (start, "start")):
            reason = self.blocked_reason(xy, role)
            if reason is not None:
                raise NoPathError(reason)
        if self.segment_free(start, goal):
            return Path.through((start, goal))
        unreachable = NoPathError(f"no collision-free path from {_fmt(start)} to {_fmt(goal)}")
        n = len(self._nodes)
        if n == 0:
            raise unreachable
        seen_from_start = np.flatnonzero(
            self._segments_free(np.tile(np.array(start), (n, 1)), self._nodes)
        )
        seen_from_goal = np.flatnonzero(
            self._segments_free(np.tile(np.array(goal), (n, 1)), self._nodes)
        )
        if len(seen_from_start) == 0 or len(seen_from_goal) == 0:
            raise unreachable
        to_first = np.hypot(*(self._nodes[seen_from_start] - start).T)
        from_last = np.hypot(*(self._nodes[seen_from_goal] - goal).T)
        total_m = (
            to_first[:, None]
            + self._dist_m[np.ix_(seen_from_start, seen_from_goal)]
            + from_last[None, :]
        )
        best = int(np.argmin(total_m))
        row, col = divmod(best, total_m.shape[1])
        if not math.isfinite(float(total_m[row, col])):
            raise unreachable
        first, last = int(seen_from_start[row]), int(seen_from_goal[col])
        via = [self.node_xy(k) for k in self._node_paths[first][last]]
        return Path.through((start, *via, goal))
