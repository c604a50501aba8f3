"""Shortest collision-free paths for a disc robot, on a reduced visibility graph.

The free space is the room shrunk by the robot radius minus every obstacle inflated by it.
Inflation uses mitre joins, so an inflated rectangle is still a rectangle and the visibility graph
needs only its corners; the inflated corners are a little further than the radius from the
obstacle, which errs on the safe side. Graph nodes sit `NODE_MARGIN_M` outside the inflated
obstacles so that edges grazing an obstacle stay strictly in free space.

A shortest path bends only around obstacle corners, so the graph keeps only the edges a shortest
path can use: at each end, the line must not come from the open side of the corner (between the
extensions of its two obstacle edges), from where a path bending at the corner could cut it.

A query (start, goal) runs one Dijkstra search (scipy) from the goal over the graph, seeded with
the corners the goal sees; the search tree is cached per goal, since goals repeat (access poses,
viewpoints) while starts move with the robot. The start then takes the corner it sees with the
least (distance + tree distance). What a point sees is cached too. Every query, single or
batched, takes this same route, so results do not depend on what was cached or batched.

Visibility tests are exact and vectorised over many (origin, target) pairs. A depth buffer over
direction bins hides targets behind an obstacle that spans their direction and lies wholly nearer;
each remaining target is tested against the obstacles whose angular interval holds it and that
come nearer than it, by orientation tests in numpy against each convex inflated obstacle. The
near-degenerate cases (a point within 1e-9 m of an edge's line) are left to GEOS.
"""

from __future__ import annotations

import functools
import itertools
import math
import threading
from collections import OrderedDict
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np
import scipy.sparse
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.sparse.csgraph import dijkstra
from shapely.geometry import LineString, Point
from shapely.geometry.base import BaseGeometry

from activeobs.world.floorplan import XY, FloorPlan

NODE_MARGIN_M = 1e-3
# Collision checks accept a path touching the inflated obstacles up to this much inside them, so
# that a robot stopped on a graph edge (floating point) can still plan from where it is.
CLEARANCE_TOL_M = 1e-7
DEFAULT_CACHE_SIZE = 4096
# Search trees kept per goal: one costs 12 bytes per graph node.
DEFAULT_TREE_CACHE_BYTES = 32 * 2**20
# Orientation tests closer to zero than this (as a distance) are left to GEOS: the float error of
# a cross product of coordinates under 1 km is below 1e-12 m.
DEGENERATE_M = 1e-9
_TANGENT_TOL = 1e-9
_ANGLE_PAD_RAD = 1e-9
# The angular spread of a convex obstacle seen from outside is below pi; near pi the viewer is on
# its boundary and the obstacle is tested against every direction.
_FULL_SPREAD_RAD = math.pi - 1e-6
# The depth buffer: direction bins of sizes 1, 2, 4 ... _BINS (of 2 pi / _BINS each).
_LEVELS = 12
_BINS = 1 << (_LEVELS - 1)
_LEVEL = np.arange(_LEVELS, dtype=np.int64)
_LEVEL_START = np.concatenate([[0], np.cumsum(_BINS >> _LEVEL)]).astype(np.int64)
_BUFFER_SIZE = int(_LEVEL_START[-1])
_BIN_SCALE = _BINS / (2.0 * math.pi)
# Directions of one origin, shifted into their own stretch of one sorted key array.
_KEY_STRIDE = 16.0
# Up to this many targets per origin, segments are tested one by one (with an STRtree) rather
# than by a sweep.
_FEW_PAIRS = 96
# Pairs (origin, target) handled at once by a batched visibility test (bounds temporary memory).
_BATCH_PAIRS = 1 << 17
# The grid of potentially visible nodes: cells of this size, tested coarse to fine from cells
# of at most _TOP_CELLS per side.
_CELL_M = 1.0
_TOP_CELLS = 8
# Cells are widened by this much so that a point rounded into a neighbouring cell is still in it.
_CELL_PAD_M = 1e-6
# Nodes whose depth buffers are taken at once when building the grid.
_GRID_ORIGINS = 32
# Directions of a cell and of a blocker seen from a node are compared with this slack (a wider
# list only costs tests).
_LIST_PAD_RAD = 1e-6
_LIST_SLACK_M = 1e-6
# Up to this many points at once, what they see is tested pair by pair against the obstacles in
# their direction (no depth buffer: after the grid there are few targets left).
_FEW_ORIGINS = 4
_DIRECT = -1
_NONE = -2

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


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


def _ring_ccw(coords: FloatArray) -> FloatArray:
    """An open ring's vertices, counterclockwise."""
    x, y = coords[:, 0], coords[:, 1]
    signed_area = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
    return coords if signed_area >= 0.0 else coords[::-1]


def _without_straight_vertices(ring: FloatArray) -> FloatArray:
    """An open ring without the vertices exactly on the line through their neighbours: the
    same polygon, with fewer vertices to test (merged rows of places have many)."""
    while len(ring) > 3:
        before, after = np.roll(ring, 1, axis=0) - ring, np.roll(ring, -1, axis=0) - ring
        straight = before[:, 0] * after[:, 1] - before[:, 1] * after[:, 0] == 0.0
        if not straight.any():
            break
        # Drop every other straight vertex, so that a run of them shrinks from its ends.
        drop = straight & ~np.roll(straight, 1)
        ring = ring[~drop]
    return ring


def _is_convex(polygon: BaseGeometry) -> bool:
    if not isinstance(polygon, shapely.Polygon) or len(polygon.interiors) > 0:
        return False
    ring = _ring_ccw(np.asarray(polygon.exterior.coords, dtype=np.float64)[:-1])
    edges = np.roll(ring, -1, axis=0) - ring
    turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    return bool(np.all(turns >= -1e-12))


def _fold(op: np.ufunc, rows: FloatArray) -> FloatArray:
    """op over the rows of a few-row array, elementwise (the same values as op.reduce)."""
    result: FloatArray = rows[0]
    for row in rows[1:]:
        result = op(result, row)
    return result


def _fold_last(op: np.ufunc, values: NDArray[Any]) -> FloatArray:
    """op over the last (short) axis, elementwise: the same values as op.reduce(axis=-1)."""
    result: FloatArray = values[..., 0]
    for k in range(1, values.shape[-1]):
        result = op(result, values[..., k])
    return result


def _ragged(begin: IntArray, count: IntArray) -> IntArray:
    """The indices begin[0] .. begin[0] + count[0] - 1, then begin[1] ..., one array."""
    ends = np.cumsum(count)
    total = int(ends[-1]) if len(ends) else 0
    return np.arange(total, dtype=np.int64) + np.repeat(begin - ends + count, count)


class _Lru(Generic[K, V]):
    """A bounded least-recently-used map that, unlike functools.lru_cache, takes values
    computed elsewhere (several at once)."""

    def __init__(self, maxsize: int) -> None:
        self._data: OrderedDict[K, V] = OrderedDict()
        self._maxsize = maxsize
        self._hits = 0
        self._misses = 0
        self._lock = threading.Lock()

    def get(self, key: K) -> V | None:
        with self._lock:
            value = self._data.get(key)
            if value is None:
                self._misses += 1
                return None
            self._data.move_to_end(key)
            self._hits += 1
            return value

    def put(self, key: K, value: V) -> None:
        with self._lock:
            self._data[key] = value
            self._data.move_to_end(key)
            while len(self._data) > self._maxsize:
                self._data.popitem(last=False)

    def info(self) -> functools._CacheInfo:
        with self._lock:
            return functools._CacheInfo(self._hits, self._misses, self._maxsize, len(self._data))

    def clear(self) -> None:
        with self._lock:
            self._data.clear()
            self._hits = self._misses = 0


class _Blockers:
    """The obstacles (inflated by the checking radius) as arrays, for exact segment tests.

    A convex obstacle is tested directly; any other shape through its convex hull, whose "blocked"
    is only a "maybe" left to GEOS. Edge i of obstacle k is the line n[k, i] . z = h[k, i] with
    the unit normal n pointing out.
    """

    def __init__(self, polygons: Sequence[BaseGeometry]) -> None:
        self.size = len(polygons)
        self.tree = shapely.STRtree(list(polygons))
        rings: list[FloatArray] = []
        convex: list[bool] = []
        for polygon in polygons:
            is_convex = _is_convex(polygon)
            shape = polygon if is_convex else polygon.convex_hull
            coords = np.asarray(shape.exterior.coords, dtype=np.float64)[:-1]
            ring = _ring_ccw(coords)
            lengths = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
            rings.append(_without_straight_vertices(ring[lengths > 0.0]))
            convex.append(is_convex)
        width = max((len(r) for r in rings), default=3)
        # Padding repeats vertex 0 and edge 0: a repeated constraint changes nothing.
        self.vx = np.zeros((self.size, width))
        self.vy = np.zeros((self.size, width))
        self.nx = np.zeros((self.size, width))
        self.ny = np.zeros((self.size, width))
        self.h = np.zeros((self.size, width))
        for index, ring in enumerate(rings):
            edges = np.roll(ring, -1, axis=0) - ring
            normal = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
            normal /= np.hypot(normal[:, 0], normal[:, 1])[:, None]
            offset = normal[:, 0] * ring[:, 0] + normal[:, 1] * ring[:, 1]
            pad = width - len(ring)
            self.vx[index] = np.r_[ring[:, 0], np.full(pad, ring[0, 0])]
            self.vy[index] = np.r_[ring[:, 1], np.full(pad, ring[0, 1])]
            self.nx[index] = np.r_[normal[:, 0], np.full(pad, normal[0, 0])]
            self.ny[index] = np.r_[normal[:, 1], np.full(pad, normal[0, 1])]
            self.h[index] = np.r_[offset, np.full(pad, offset[0])]
        self.width = width
        self.convex = np.array(convex, dtype=bool)
        # The same as one (quantity, edge, obstacle) array for `test`: one gather serves all,
        # and folding a few edge rows elementwise is much quicker than reducing along an axis.
        self._edge_major = np.ascontiguousarray(
            np.stack([self.nx, self.ny, self.h, self.vx, self.vy]).transpose(0, 2, 1)
        )

    def test(self, p: FloatArray, q: FloatArray, obstacle: IntArray) -> tuple[BoolArray, BoolArray]:
        """For each segment p[i]-q[i] against obstacle[i]: (surely enters its interior, unsure).

        Separating axes: the segment misses the open interior iff it lies weakly outside one
        edge's line, or all vertices lie weakly on one side of the segment's line.
        """
        # (edge, pair) arrays.
        t_nx, t_ny, t_h, t_vx, t_vy = np.take(self._edge_major, obstacle, axis=2)
        px, py = p[:, 0], p[:, 1]
        qx, qy = q[:, 0], q[:, 1]
        # How far inside every edge's half-plane the segment reaches (metres).
        reach = _fold(
            np.minimum, np.maximum(t_h - t_nx * px - t_ny * py, t_h - t_nx * qx - t_ny * qy)
        )
        dx, dy = qx - px, qy - py
        cross = dx * (t_vy - py) - dy * (t_vx - px)
        line_tol = DEGENERATE_M * np.hypot(dx, dy)
        high, low = _fold(np.maximum, cross), _fold(np.minimum, cross)
        blocked = (
            (reach > DEGENERATE_M) & (high > line_tol) & (low < -line_tol) & self.convex[obstacle]
        )
        clear = (reach < -DEGENERATE_M) | (high < -line_tol) | (low > line_tol)
        return blocked, ~(blocked | clear)


@dataclass(frozen=True)
class _Views:
    """How obstacles look from origins, one row per (origin, obstacle): a lower bound of the
    distance to it and its farthest vertex's distance, and the directions it spans, lo..hi
    with lo in [-pi, pi) (-pi..pi for `full`: the origin is on it); `strict_*` bound the
    directions surely through its interior (empty when not convex)."""

    origin: IntArray
    obstacle: IntArray
    near_m: FloatArray
    far_m: FloatArray
    full: BoolArray
    lo: FloatArray
    hi: FloatArray
    strict_lo: FloatArray
    strict_hi: FloatArray


@dataclass(frozen=True)
class _CellGrid:
    """Square cells over the room, each with every node that some point of the cell may see
    (ascending): the nodes in `nodes[indptr[c] : indptr[c + 1]]` for cell c = ix * ny + iy;
    and for each such entry, the obstacles in the way that may hide the node."""

    x0_m: float
    y0_m: float
    cell_m: float
    nx: int
    ny: int
    indptr: IntArray
    nodes: IntArray
    # Per entry (cell, node): the blockers that may cut a segment from a point of the cell to the
    # node, `blockers[blocker_ptr[e] : blocker_ptr[e + 1]]`.
    blocker_ptr: IntArray
    blockers: IntArray

    def cell_of(self, xy: XY) -> int | None:
        """The cell holding `xy`, or None outside the grid."""
        ix = math.floor((xy[0] - self.x0_m) / self.cell_m)
        iy = math.floor((xy[1] - self.y0_m) / self.cell_m)
        if not (0 <= ix < self.nx and 0 <= iy < self.ny):
            return None
        return ix * self.ny + iy


@dataclass(frozen=True)
class _Seen:
    """The graph nodes a point sees (among those a shortest path from it may use), ascending,
    and their straight-line distances from it."""

    nodes: IntArray
    dist_m: FloatArray


@dataclass(frozen=True)
class _Tree:
    """Shortest distances to one goal from every node, and each node's next node towards it
    (`pred` == node count for the goal itself)."""

    dist_m: FloatArray
    pred: NDArray[np.int32]


def _box_directions(
    xy: FloatArray, box: tuple[IntArray | FloatArray, ...]
) -> tuple[NDArray[Any], NDArray[Any], NDArray[Any], NDArray[Any], NDArray[Any]]:
    """Seen from xy[i], box i (x_lo, x_hi, y_lo, y_hi): its least distance, its corners
    relative to xy[i], and the least and greatest direction of its corners (from outside it
    the box spans less than pi: corners are taken relative to the first)."""
    x_lo, x_hi, y_lo, y_hi = box
    px, py = xy[:, 0], xy[:, 1]
    gap_x = np.maximum(np.maximum(x_lo - px, px - x_hi), 0.0)
    gap_y = np.maximum(np.maximum(y_lo - py, py - y_hi), 0.0)
    near_m = np.hypot(gap_x, gap_y)
    corner_x = np.stack([x_lo, x_hi, x_hi, x_lo], axis=1) - px[:, None]
    corner_y = np.stack([y_lo, y_lo, y_hi, y_hi], axis=1) - py[:, None]
    lo, hi = _direction_span(np.arctan2(corner_y, corner_x))
    return near_m, corner_x, corner_y, lo, hi


def _direction_span(angle: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Row i's least and greatest direction, each taken relative to the row's first in
    (-pi, pi]: from outside a convex shape its vertices lie within less than pi of each other."""
    spread = angle - angle[:, :1]
    spread -= np.where(spread > math.pi, 2.0 * math.pi, 0.0)
    spread += np.where(spread <= -math.pi, 2.0 * math.pi, 0.0)
    lo = angle[:, 0] + _fold_last(np.minimum, spread)
    hi = angle[:, 0] + _fold_last(np.maximum, spread)
    return lo, hi


class PathPlanner:
    """Plans on a visibility graph built once for one floor plan and robot radius."""

    def __init__(
        self,
        floorplan: FloorPlan,
        robot_radius_m: float,
        *,
        cache_size: int = DEFAULT_CACHE_SIZE,
        tree_cache_size: int | None = None,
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
        checked = [_mitre(o.polygon, check_radius_m) for o in obstacles]
        self._free_check = self._room_check.difference(shapely.union_all(checked))
        shapely.prepare(self._free_check)
        shapely.prepare(self._room_check)
        self._obstacle_index = shapely.STRtree(self._inflated)
        self._free_parts = tuple(shapely.get_parts(self._free_check))
        for part in self._free_parts:
            shapely.prepare(part)
        self._part_index = shapely.STRtree(list(self._free_parts))
        self._blockers, self._blocker_of = self._merged_blockers(checked)
        # Two points of a convex room see each other unless an obstacle is in the way.
        self._room_convex = _is_convex(self._room_check)

        self._nodes, corner_dirs, self._any_turn, owner = self._graph_nodes(floorplan)
        self._e1x, self._e1y = corner_dirs[:, 0, 0].copy(), corner_dirs[:, 0, 1].copy()
        self._e2x, self._e2y = corner_dirs[:, 1, 0].copy(), corner_dirs[:, 1, 1].copy()
        self._own_blocker = self._blocker_of[owner]
        self._node_xy: list[XY] = [(float(x), float(y)) for x, y in self._nodes.tolist()]
        self._edges = self._usable_edges()
        self._indptr, self._indices, self._weights = self._adjacency()
        self._grid = self._cell_grid()
        self._plan_cached = functools.lru_cache(maxsize=cache_size)(self._plan_uncached)
        if tree_cache_size is None:
            tree_bytes = 12 * max(1, len(self._nodes))
            tree_cache_size = max(64, DEFAULT_TREE_CACHE_BYTES // tree_bytes)
        self._trees: _Lru[XY, _Tree] = _Lru(tree_cache_size)
        self._seen_cache: _Lru[XY, _Seen] = _Lru(cache_size)

    # -- construction -------------------------------------------------------------------------

    def _merged_blockers(self, checked: Sequence[BaseGeometry]) -> tuple[_Blockers, IntArray]:
        """The obstacles for visibility tests: where overlapping obstacles form one convex
        shape (a row of places back to back), that shape; else each obstacle. Also, per
        obstacle, its blocker when it is one on its own (-1 when merged)."""
        if not checked:
            return _Blockers([]), np.empty(0, dtype=np.int64)
        parts = list(shapely.get_parts(shapely.union_all(checked)))
        inside, part = shapely.STRtree(parts).query(
            shapely.points([shapely.get_coordinates(p.representative_point())[0] for p in checked]),
            predicate="within",
        )
        part_of = np.zeros(len(checked), dtype=np.int64)
        part_of[inside] = part
        shapes: list[BaseGeometry] = []
        own = np.full(len(checked), -1, dtype=np.int64)
        for index, shape in enumerate(parts):
            members = np.flatnonzero(part_of == index)
            if len(members) > 1 and _is_convex(shape):
                shapes.append(shape)
                continue
            for member in members.tolist():
                own[member] = len(shapes)
                shapes.append(checked[member])
        return _Blockers(shapes), own

    def _graph_nodes(
        self, floorplan: FloorPlan
    ) -> tuple[FloatArray, FloatArray, BoolArray, IntArray]:
        """Corner points, the unit directions of the two obstacle edges at each, whether a
        corner is shared by several obstacles (then any line through it may be used), and the
        (first) obstacle each corner belongs to."""
        candidates: list[XY] = []
        directions: list[FloatArray] = []
        index_of: dict[tuple[float, float], int] = {}
        shared: list[bool] = []
        owners: list[int] = []
        for owner, obstacle in enumerate(floorplan.obstacles):
            ring = _mitre(obstacle.polygon, self._radius_m + NODE_MARGIN_M).exterior
            coords = np.asarray(ring.coords, dtype=np.float64)[:-1]
            k = len(coords)
            for i, (x, y) in enumerate(coords):
                key = (round(float(x), 9), round(float(y), 9))
                if key in index_of:
                    shared[index_of[key]] = True
                    continue
                index_of[key] = len(candidates)
                candidates.append((float(x), float(y)))
                sides = np.array([coords[i - 1] - coords[i], coords[(i + 1) % k] - coords[i]])
                lengths = np.hypot(sides[:, 0], sides[:, 1])[:, None]
                directions.append(sides / np.where(lengths > 0.0, lengths, 1.0))
                shared.append(False)
                owners.append(owner)
        if not candidates:
            empty = np.empty(0, dtype=np.int64)
            return np.empty((0, 2)), np.empty((0, 2, 2)), np.empty(0, dtype=bool), empty
        points = np.array(candidates)
        inside = np.asarray(shapely.covers(self._free_check, shapely.points(points)), dtype=bool)
        return (
            np.asarray(points[inside], dtype=np.float64).reshape(-1, 2),
            np.array(directions)[inside],
            np.array(shared, dtype=bool)[inside],
            np.array(owners, dtype=np.int64)[inside],
        )

    def _tangency(self, node: IntArray | None, d: FloatArray) -> tuple[BoolArray, IntArray]:
        """For lines through node[i] (every node, along the last axis, if None) along d[i]:
        whether a shortest path may use the line at that node, and the obstacle that surely
        cannot block it (the node's own when the line leaves it on one side; else -1).

        A line is ruled out only when it comes from the open side of the corner (between the
        extensions of its two edges): a path arriving from there and bending at the corner can
        cut it. A line into the obstacle's side is kept: it can only be seen from within the
        node margin, where a robot hugging the obstacle follows it to the corner.
        """
        if node is None:
            e1x, e1y, e2x, e2y = self._e1x, self._e1y, self._e2x, self._e2y
            any_turn, own = self._any_turn, self._own_blocker
        else:
            e1x, e1y, e2x, e2y = self._e1x[node], self._e1y[node], self._e2x[node], self._e2y[node]
            any_turn, own = self._any_turn[node], self._own_blocker[node]
        dx, dy = d[..., 0], d[..., 1]
        turn = (dx * e1y - dy * e1x) * (dx * e2y - dy * e2x)
        slack = _TANGENT_TOL * (dx * dx + dy * dy)
        inward = dx * (e1x + e2x) + dy * (e1y + e2y) > 0.0
        usable: BoolArray = (turn >= -slack) | inward | any_turn
        # Both edges on one side: the line passes the margin's width from the obstacle.
        exempt: IntArray = np.where(turn >= 0.0, own, -1)
        return usable, exempt

    def _usable_edges(self) -> IntArray:
        """Edges (i < j) between nodes that see each other, usable at both ends."""
        n = len(self._nodes)
        found: list[IntArray] = []
        chunk = max(1, _BATCH_PAIRS // max(1, n))
        for lo in range(0, max(0, n - 1), chunk):
            src = np.arange(lo, min(lo + chunk, n - 1))
            dst = np.arange(lo + 1, n)
            d = self._nodes[None, dst, :] - self._nodes[src, None, :]
            use_src, exempt_src = self._tangency(src[:, None], d)
            use_dst, exempt_dst = self._tangency(dst[None, :], -d)
            row, col = np.nonzero(use_src & use_dst & (dst[None, :] > src[:, None]))
            exempt = np.stack(
                [np.broadcast_to(exempt_src, d.shape[:2])[row, col], exempt_dst[row, col]], axis=1
            )
            seen = self._visible(self._nodes[src], row, self._nodes[dst[col]], exempt)
            found.append(np.stack([src[row[seen]], dst[col[seen]]], axis=1))
        if not found:
            return np.empty((0, 2), dtype=np.int64)
        return np.concatenate(found).astype(np.int64)

    def _cell_grid(self) -> _CellGrid | None:
        """For each cell of a grid over the room, the nodes that some point in it may see: those
        from which the cell is not wholly behind obstacles (visibility is symmetric), by each
        node's depth buffer. None when there is nothing to hide a node (every point may see all).

        Cells are tested from coarse to fine; a cell's children are tested only against the nodes
        that may see it.
        """
        n = len(self._nodes)
        if n == 0 or self._blockers.size == 0:
            return None
        x0_m, y0_m, x1_m, y1_m = self._room_check.bounds
        nx = max(1, math.ceil((x1_m - x0_m) / _CELL_M))
        ny = max(1, math.ceil((y1_m - y0_m) / _CELL_M))
        levels = max(0, math.ceil(math.log2(max(nx, ny) / _TOP_CELLS)))
        top_nx, top_ny = -(-nx >> levels), -(-ny >> levels)
        # Each origin's range maxima take (_LEVELS - 1) * 2 * _BINS floats (180 kB).
        chunk = max(
            1, min(_GRID_ORIGINS, _BATCH_PAIRS // (self._blockers.size * self._blockers.width))
        )
        cells: list[IntArray] = []
        nodes: list[IntArray] = []
        counts: list[IntArray] = []
        listed: list[IntArray] = []
        for lo in range(0, n, chunk):
            origins = self._nodes[lo : lo + chunk]
            ranges, view = self._hiding_ranges(origins)
            # (origin, ix, iy) triples at the current level, cells of `size` fine cells a side.
            origin, ix, iy = (
                a.ravel()
                for a in np.meshgrid(
                    np.arange(len(origins)), np.arange(top_nx), np.arange(top_ny), indexing="ij"
                )
            )
            for level in range(levels, -1, -1):
                size = 1 << level
                box = (
                    x0_m + ix * size * _CELL_M - _CELL_PAD_M,
                    x0_m + np.minimum((ix + 1) * size, nx) * _CELL_M + _CELL_PAD_M,
                    y0_m + iy * size * _CELL_M - _CELL_PAD_M,
                    y0_m + np.minimum((iy + 1) * size, ny) * _CELL_M + _CELL_PAD_M,
                )
                keep = ~self._box_hidden(origins[origin], box, ranges, origin)
                origin, ix, iy = origin[keep], ix[keep], iy[keep]
                if level == 0:
                    break
                # The four children, those inside the grid.
                origin = np.repeat(origin, 4)
                ix = np.repeat(2 * ix, 4) + np.tile([0, 1, 0, 1], len(ix))
                iy = np.repeat(2 * iy, 4) + np.tile([0, 0, 1, 1], len(iy))
                inside = (ix << (level - 1) < nx) & (iy << (level - 1) < ny)
                origin, ix, iy = origin[inside], ix[inside], iy[inside]
            box = (
                x0_m + ix * _CELL_M - _CELL_PAD_M,
                x0_m + (ix + 1) * _CELL_M + _CELL_PAD_M,
                y0_m + iy * _CELL_M - _CELL_PAD_M,
                y0_m + (iy + 1) * _CELL_M + _CELL_PAD_M,
            )
            count, blocker = self._cell_blockers(origins, origin, box, ranges, view)
            cells.append(ix * ny + iy)
            nodes.append(origin + lo)
            counts.append(count)
            listed.append(blocker)
        cell = np.concatenate(cells)
        node = np.concatenate(nodes)
        count = np.concatenate(counts)
        blocker = np.concatenate(listed)
        order = np.lexsort((node, cell))
        indptr = np.searchsorted(cell[order], np.arange(nx * ny + 1)).astype(np.int64)
        # The blocker lists, reordered with their entries.
        begin = (np.cumsum(count) - count)[order]
        count = count[order]
        blocker = blocker[_ragged(begin, count)]
        blocker_ptr = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)
        return _CellGrid(
            x0_m, y0_m, _CELL_M, nx, ny, indptr, node[order].astype(np.int64), blocker_ptr, blocker
        )

    def _cell_blockers(
        self,
        origins: FloatArray,
        origin: IntArray,
        box: tuple[IntArray | FloatArray, ...],
        ranges: FloatArray,
        view: _Views,
    ) -> tuple[IntArray, IntArray]:
        """For each box (a cell) and node origins[origin[i]]: the blockers that may cut a segment
        from the node to a point of the box, as (count per box, blockers one box after another).

        A blocker qualifies when it comes nearer than the box's far corner and its directions
        meet the box's. One wholly hidden behind nearer obstacles (by the depth buffer) is left
        out: a segment reaching it first crosses the interior of one that hides it, which (or
        what hides that) is listed.
        """
        far_m, box_mid, box_half = self._box_span(origins[origin], box)
        # A blocker seen by no segment from its origin needs no test.
        shown = view.full | ~self._span_hidden(view.lo, view.hi, view.near_m, ranges, view.origin)
        v_origin, v_obstacle = view.origin[shown], view.obstacle[shown]
        # Directions as a middle and a half width (more than pi: every direction).
        v_mid = 0.5 * (view.lo[shown] + view.hi[shown])
        v_half = np.where(view.full[shown], 4.0, 0.5 * (view.hi[shown] - view.lo[shown]))
        # Per origin, views by distance: a box's candidates, those nearer than its far corner,
        # are then a prefix of its origin's views (origins are local, so keys stay exact to
        # well below the slack).
        stride_m = float(max(view.near_m.max(initial=0.0), far_m.max(initial=0.0))) + 1.0
        keys = v_origin * stride_m + view.near_m[shown]
        order = np.argsort(keys, kind="stable")
        keys, v_mid, v_half, v_obstacle = (
            keys[order],
            v_mid[order],
            v_half[order],
            v_obstacle[order],
        )
        begin = np.searchsorted(keys, origin * stride_m - 0.5)
        end = np.searchsorted(keys, origin * stride_m + far_m + _LIST_SLACK_M, side="right")
        count = end - begin
        index = _ragged(begin, count)
        box_of = np.repeat(np.arange(len(origin)), count)
        # The angle between the middles, wrapped to [-pi, pi] (rint: far quicker than %).
        gap = v_mid[index] - box_mid[box_of]
        gap -= (2.0 * math.pi) * np.rint(gap * (0.5 / math.pi))
        keep = np.abs(gap) <= v_half[index] + box_half[box_of] + _LIST_PAD_RAD
        counts = np.bincount(box_of[keep], minlength=len(origin)).astype(np.int64)
        return counts, v_obstacle[index[keep]].astype(np.int64)

    @staticmethod
    def _box_span(
        xy: FloatArray, box: tuple[IntArray | FloatArray, ...]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Seen from xy[i], box i's farthest distance and the directions it spans, as a middle
        and a half width (more than pi when xy[i] is in or at the box: every direction)."""
        near_m, corner_x, corner_y, lo, hi = _box_directions(xy, box)
        far_m = np.sqrt(_fold_last(np.maximum, corner_x * corner_x + corner_y * corner_y))
        # From in or at the box: every direction.
        half = np.where(near_m <= 2.0 * _CELL_PAD_M, 4.0, 0.5 * (hi - lo))
        return far_m, 0.5 * (lo + hi), half

    def _hiding_ranges(self, origins: FloatArray) -> tuple[FloatArray, _Views]:
        """Per origin, the depth buffer pushed down to the finest bins (a target in a bin farther
        than its value is hidden), as a range-maximum array over the bins twice round:
        ranges[k, i, j] = the largest value of bins j .. j + 2**k - 1 for origin i; and the views
        of every blocker from every origin (by origin)."""
        count = len(origins)
        b = self._blockers
        near_all = _fold_last(
            np.maximum,
            b.nx[None] * origins[:, None, 0:1] + b.ny[None] * origins[:, None, 1:2] - b.h[None],
        )
        view_origin = np.repeat(np.arange(count), b.size)
        view_local = np.tile(np.arange(b.size), count)
        view = self._views(origins, view_origin, view_local, near_all.ravel())
        depth = self._depth_buffer(count, view)
        for level in range(_LEVELS - 1, 0, -1):
            coarse = depth[:, _LEVEL_START[level] : _LEVEL_START[level + 1]]
            fine = depth[:, _LEVEL_START[level - 1] : _LEVEL_START[level]]
            np.minimum(fine, coarse.repeat(2, axis=1), out=fine)
        # Seen from outside it, a cell spans less than half a turn: at most _BINS / 2 + 2 bins.
        ranges = np.empty((_LEVELS - 1, count, 2 * _BINS))
        ranges[0] = np.concatenate([depth[:, :_BINS], depth[:, :_BINS]], axis=1)
        for k in range(1, _LEVELS - 1):
            half = 1 << (k - 1)
            ranges[k, :, :-half] = np.maximum(ranges[k - 1, :, :-half], ranges[k - 1, :, half:])
            ranges[k, :, -half:] = ranges[k - 1, :, -half:]
        return ranges, view

    @staticmethod
    def _span_hidden(
        lo: FloatArray, hi: FloatArray, near_m: FloatArray, ranges: FloatArray, origin: IntArray
    ) -> BoolArray:
        """Whether what lies within directions lo[i]..hi[i] (lo in [-pi, pi), hi - lo < pi) and
        no nearer than near_m[i] from origin[i] of `ranges` is wholly behind obstacles."""
        first = np.floor((lo - _ANGLE_PAD_RAD + math.pi) * _BIN_SCALE).astype(np.int64)
        last = np.floor((hi + _ANGLE_PAD_RAD + math.pi) * _BIN_SCALE).astype(np.int64)
        wrap = np.where(first < 0, _BINS, 0)
        first, last = first + wrap, last + wrap
        span = last - first + 1
        fits = (span >= 1) & (span < 2 << (len(ranges) - 1)) & (last < 2 * _BINS)
        span = np.where(fits, span, 1)
        k = np.floor(np.log2(span)).astype(np.int64)
        first = np.where(fits, first, 0)
        last_window = np.maximum(first, np.where(fits, last, 0) - (1 << k) + 1)
        bound_m = np.maximum(ranges[k, origin, first], ranges[k, origin, last_window])
        hidden: BoolArray = fits & (near_m - DEGENERATE_M > bound_m)
        return hidden

    @staticmethod
    def _box_hidden(
        xy: FloatArray,
        box: tuple[IntArray | FloatArray, ...],
        ranges: FloatArray,
        origin: IntArray,
    ) -> BoolArray:
        """Whether each box (x_lo, x_hi, y_lo, y_hi) lies wholly behind obstacles seen from
        xy[i] (origin[i] in `ranges`): every bin of directions it spans holds a value below its
        least distance."""
        near_m, _, _, lo, hi = _box_directions(xy, box)
        lo, hi = lo - _ANGLE_PAD_RAD, hi + _ANGLE_PAD_RAD
        first = np.floor((lo + math.pi) * _BIN_SCALE).astype(np.int64)
        last = np.floor((hi + math.pi) * _BIN_SCALE).astype(np.int64)
        wrap = np.where(first < 0, _BINS, 0)
        first, last = first + wrap, last + wrap
        span = last - first + 1
        outside = (near_m > _CELL_PAD_M) & (span >= 1) & (span < 2 << (len(ranges) - 1))
        span = np.where(outside, span, 1)
        k = np.floor(np.log2(span)).astype(np.int64)
        first = np.where(outside, first, 0)
        last_window = np.maximum(first, last - (1 << k) + 1)
        bound_m = np.maximum(ranges[k, origin, first], ranges[k, origin, last_window])
        hidden: BoolArray = outside & (near_m - DEGENERATE_M > bound_m)
        return hidden

    def _adjacency(self) -> tuple[NDArray[np.int32], NDArray[np.int32], FloatArray]:
        """CSR arrays of the graph with one more, empty, row: the goal of a search."""
        n = len(self._nodes)
        i, j = self._edges[:, 0], self._edges[:, 1]
        w = np.hypot(*(self._nodes[j] - self._nodes[i]).T)
        matrix = scipy.sparse.csr_matrix(
            (np.r_[w, w], (np.r_[i, j], np.r_[j, i])), shape=(n + 1, n + 1)
        )
        matrix.sort_indices()
        return (
            matrix.indptr.astype(np.int32),
            matrix.indices.astype(np.int32),
            matrix.data.astype(np.float64),
        )

    # -- exact visibility ---------------------------------------------------------------------

    def _segments_free_geos(self, a: FloatArray, b: FloatArray) -> BoolArray:
        """Whether each segment a[i]-b[i] lies in free space, by GEOS (the reference test)."""
        coords = np.stack([a, b], axis=1)
        free = np.asarray(shapely.covers(self._free_check, shapely.linestrings(coords)), bool)
        # A zero-length segment is not a valid line; it is free where its point is.
        degenerate = np.hypot(*(b - a).T) < 1e-12
        if degenerate.any():
            free[degenerate] = shapely.covers(self._free_check, shapely.points(a[degenerate]))
        return free

    def _visible(
        self,
        origins: FloatArray,
        origin_of: IntArray,
        targets: FloatArray,
        exempt: IntArray | None = None,
    ) -> BoolArray:
        """Whether origins[origin_of[i]] sees targets[i] (all free points), exactly.

        `exempt[i, :]`, if given, names obstacles that cannot block pair i (-1 for none).
        Batched so that temporary arrays stay small.
        """
        parts = []
        for lo in range(0, len(targets), _BATCH_PAIRS):
            part = slice(lo, lo + _BATCH_PAIRS)
            # Only the origins this batch uses (each gets a depth buffer).
            used, local = np.unique(origin_of[part], return_inverse=True)
            parts.append(
                self._visible_batch(
                    origins[used],
                    local.astype(np.int64),
                    targets[part],
                    None if exempt is None else exempt[part],
                )
            )
        return np.concatenate(parts) if parts else np.zeros(0, dtype=bool)

    def _visible_batch(
        self,
        origins: FloatArray,
        origin_of: IntArray,
        targets: FloatArray,
        exempt: IntArray | None,
    ) -> BoolArray:
        """`_visible` for one batch."""
        count = len(targets)
        if count == 0:
            return np.zeros(0, dtype=bool)
        rel = targets - origins[origin_of]
        rho = np.hypot(rel[:, 0], rel[:, 1])
        theta = np.arctan2(rel[:, 1], rel[:, 0])
        reach_m = np.zeros(len(origins))
        np.maximum.at(reach_m, origin_of, rho)

        # Distance from each origin to each obstacle: the largest signed distance outside an
        # edge (a lower bound).
        nx, ny, h = self._blockers.nx, self._blockers.ny, self._blockers.h
        # Elementwise, not a matrix product: BLAS threads would spin on a second core.
        near_all = _fold_last(
            np.maximum,
            nx[None] * origins[:, None, 0:1] + ny[None] * origins[:, None, 1:2] - h[None],
        )
        view_origin, view_local = np.nonzero(near_all < reach_m[:, None] + DEGENERATE_M)
        hidden = np.zeros(count, dtype=bool)
        if len(view_origin) == 0:
            return self._resolve(origins, origin_of, targets, None, None, hidden)
        view = self._views(origins, view_origin, view_local, near_all[view_origin, view_local])
        depth = self._depth_buffer(len(origins), view)
        hidden = self._looked_up(depth, origin_of, theta, rho)
        alive = np.flatnonzero(~hidden)
        if len(alive) == 0:
            return ~hidden
        pair_target, pair_view = self._pairs(view, origin_of, alive, theta, rho, exempt)
        obstacle = view.obstacle[pair_view]
        direction = theta[pair_target]
        # Compare directions in the view's frame: an interval may run past pi.
        direction = np.where(
            direction < view.lo[pair_view] - 1.0, direction + 2.0 * math.pi, direction
        )
        surely = (
            (rho[pair_target] > view.far_m[pair_view] + DEGENERATE_M)
            & (direction > view.strict_lo[pair_view])
            & (direction < view.strict_hi[pair_view])
        )
        hidden[pair_target[surely]] = True
        rest = ~hidden[pair_target]
        return self._resolve(origins, origin_of, targets, pair_target[rest], obstacle[rest], hidden)

    def _views(
        self, origins: FloatArray, origin: IntArray, obstacle: IntArray, near_m: FloatArray
    ) -> _Views:
        """How each obstacle looks from each origin: distances and the directions it spans."""
        around = near_m <= DEGENERATE_M
        dx = self._blockers.vx[obstacle] - origins[origin, 0:1]
        dy = self._blockers.vy[obstacle] - origins[origin, 1:2]
        lo, hi = _direction_span(np.arctan2(dy, dx))
        full = ((hi - lo) >= _FULL_SPREAD_RAD) | around
        # Shift each interval to start in [-pi, pi): it may then end beyond pi.
        shift = np.where((lo < -math.pi) & ~full, 2.0 * math.pi, 0.0)
        lo += shift
        hi += shift
        convex = self._blockers.convex[obstacle] & ~full
        return _Views(
            origin=origin,
            obstacle=obstacle,
            near_m=np.maximum(near_m, 0.0),
            far_m=np.sqrt(_fold_last(np.maximum, dx * dx + dy * dy)),
            full=full,
            lo=np.where(full, -math.pi, lo),
            hi=np.where(full, math.pi, hi),
            strict_lo=np.where(convex, lo + _ANGLE_PAD_RAD, math.inf),
            strict_hi=np.where(convex, hi - _ANGLE_PAD_RAD, -math.inf),
        )

    @staticmethod
    def _depth_buffer(origin_count: int, view: _Views) -> FloatArray:
        """Per origin and direction bin (of every size), the least far distance of an obstacle
        whose interior surely spans the whole bin (inf for none): shape (origins, _BUFFER_SIZE).

        Each interval strictly inside an obstacle's directions is drawn into the coarsest bins
        of which it covers one whole (at most four).
        """
        # An interval beyond pi continues from -pi.
        wraps = np.flatnonzero(view.strict_hi > math.pi)
        lo = np.concatenate([view.strict_lo, np.full(len(wraps), -math.pi)])
        hi = np.concatenate(
            [np.minimum(view.strict_hi, math.pi), view.strict_hi[wraps] - 2.0 * math.pi]
        )
        owner = np.concatenate([view.origin, view.origin[wraps]])
        depth_m = np.concatenate([view.far_m, view.far_m[wraps]]) + DEGENERATE_M
        u_lo, u_hi = (lo + math.pi) * _BIN_SCALE, (hi + math.pi) * _BIN_SCALE
        drawn = np.flatnonzero(u_hi - u_lo >= 2.0)
        buffer = np.full(origin_count * _BUFFER_SIZE, math.inf)
        if len(drawn):
            u_lo, u_hi, owner, depth_m = u_lo[drawn], u_hi[drawn], owner[drawn], depth_m[drawn]
            # 2 <= width <= _BINS: the level is 0 to _LEVELS - 2.
            level = np.floor(np.log2(u_hi - u_lo)).astype(np.int64) - 1
            size = np.exp2(level)
            first = np.ceil(u_lo / size).astype(np.int64)
            last = np.floor(u_hi / size).astype(np.int64) - 1
            bins = first[:, None] + np.arange(4)[None, :]
            inside = bins <= last[:, None]
            cell = (owner * _BUFFER_SIZE + _LEVEL_START[level])[:, None] + bins
            depth = np.broadcast_to(depth_m[:, None], bins.shape)[inside]
            np.minimum.at(buffer, cell[inside], depth)
        return buffer.reshape(origin_count, _BUFFER_SIZE)

    @staticmethod
    def _looked_up(
        depth: FloatArray, origin_of: IntArray, theta: FloatArray, rho: FloatArray
    ) -> BoolArray:
        """Targets farther than the depth buffer holds for their direction: surely hidden.

        A target's bin of each size is looked up; with many targets per origin, coarse bins
        are first pushed down into the finest (one look-up each).
        """
        u = np.minimum(((theta + math.pi) * _BIN_SCALE).astype(np.int64), _BINS - 1)
        if len(theta) * _LEVELS <= 4 * depth.size:
            cell = _LEVEL_START[:-1] + (u[:, None] >> _LEVEL)
            hidden: BoolArray = rho > np.minimum.reduce(depth[origin_of[:, None], cell], axis=1)
            return hidden
        for level in range(_LEVELS - 1, 0, -1):
            coarse = depth[:, _LEVEL_START[level] : _LEVEL_START[level + 1]]
            fine = depth[:, _LEVEL_START[level - 1] : _LEVEL_START[level]]
            np.minimum(fine, coarse.repeat(2, axis=1), out=fine)
        hidden = rho > depth[origin_of, u]
        return hidden

    @staticmethod
    def _pairs(
        view: _Views,
        origin_of: IntArray,
        alive: IntArray,
        theta: FloatArray,
        rho: FloatArray,
        exempt: IntArray | None,
    ) -> tuple[IntArray, IntArray]:
        """(target, view) pairs to test: each alive target against the obstacles whose
        interval holds its direction and that come nearer than it."""
        # Targets, and their copies a turn on, sorted by origin and then direction.
        stride = _KEY_STRIDE * origin_of[alive] + math.pi
        keys = np.concatenate([stride + theta[alive], stride + theta[alive] + 2.0 * math.pi])
        order = np.argsort(keys, kind="stable")
        sorted_keys = keys[order]
        copy_target = np.concatenate([alive, alive])
        base = _KEY_STRIDE * view.origin + math.pi
        pad = np.where(view.full, 0.25, _ANGLE_PAD_RAD)
        begin = np.searchsorted(sorted_keys, base + view.lo - pad, side="left")
        end = np.searchsorted(
            sorted_keys, base + np.where(view.full, view.hi, view.hi + pad), side="right"
        )
        sizes = np.maximum(end - begin, 0)
        total = int(sizes.sum())
        pair_view = np.repeat(np.arange(len(view.origin)), sizes)
        pair_target = copy_target[
            order[np.arange(total) + np.repeat(begin - np.cumsum(sizes) + sizes, sizes)]
        ]
        keep = rho[pair_target] > view.near_m[pair_view] - DEGENERATE_M
        if exempt is not None:
            keep &= (exempt[pair_target] != view.obstacle[pair_view][:, None]).all(axis=1)
        return pair_target[keep], pair_view[keep]

    def _resolve(
        self,
        origins: FloatArray,
        origin_of: IntArray,
        targets: FloatArray,
        pair_target: IntArray | None,
        pair_obstacle: IntArray | None,
        blocked: BoolArray | None = None,
    ) -> BoolArray:
        """Visibility of each (origin, target), given targets already known to be blocked and
        the (target, obstacle) pairs left to test."""
        count = len(targets)
        blocked = np.zeros(count, dtype=bool) if blocked is None else blocked
        unsure = np.zeros(count, dtype=bool)
        if pair_target is not None and pair_obstacle is not None and len(pair_target):
            surely, maybe = self._blockers.test(
                origins[origin_of[pair_target]], targets[pair_target], pair_obstacle
            )
            blocked[pair_target[surely]] = True
            unsure[pair_target[maybe]] = True
        if not self._room_convex:
            unsure |= ~blocked
        unsure &= ~blocked
        if unsure.any():
            which = np.flatnonzero(unsure)
            blocked[which] = ~self._segments_free_geos(origins[origin_of[which]], targets[which])
        result: BoolArray = ~blocked
        return result

    # -- what a point sees, and search trees ----------------------------------------------------

    def _seen_many(self, points: Sequence[XY]) -> list[_Seen]:
        """What each point sees (cached): the nodes a shortest path from it may start with."""
        found: list[_Seen | None] = [self._seen_cache.get(xy) for xy in points]
        missing = [i for i, s in enumerate(found) if s is None]
        group = max(1, _BATCH_PAIRS // max(1, len(self._nodes)))
        for lo in range(0, len(missing), group):
            chunk = missing[lo : lo + group]
            origins = np.array([points[i] for i in chunk], dtype=np.float64).reshape(-1, 2)
            row, node, exempt, entry = self._candidates(origins)
            if entry is not None and len(chunk) <= _FEW_ORIGINS:
                seen = self._sees_listed(origins, row, node, exempt, entry)
            else:
                if len(chunk) <= _FEW_ORIGINS:
                    test = self._sees_near
                elif len(row) <= _FEW_PAIRS * len(chunk):
                    test = self._sees
                else:
                    test = self._visible
                seen = test(origins, row, self._nodes[node], exempt[:, None])
            ends = np.searchsorted(row, np.arange(len(chunk) + 1))
            for k, i in enumerate(chunk):
                part = slice(int(ends[k]), int(ends[k + 1]))
                nodes = node[part][seen[part]]
                entry_seen = _Seen(nodes, np.hypot(*(self._nodes[nodes] - origins[k]).T))
                self._seen_cache.put(points[i], entry_seen)
                found[i] = entry_seen
        return [s for s in found if s is not None]

    def _candidates(
        self, origins: FloatArray
    ) -> tuple[IntArray, IntArray, IntArray, IntArray | None]:
        """(origin, node) pairs to test, by origin and then node: the nodes the origin's cell may
        see that a shortest path from it may use; the obstacle that cannot block each; and each
        pair's grid entry (None when some origin has no cell)."""
        grid = self._grid
        cells = [None if grid is None else grid.cell_of((x, y)) for x, y in origins.tolist()]
        if grid is None or None in cells:
            every = np.arange(len(self._nodes), dtype=np.int64)
            lists: list[IntArray] = []
            for cell in cells:
                if cell is None or grid is None:
                    lists.append(every)
                else:
                    lists.append(grid.nodes[grid.indptr[cell] : grid.indptr[cell + 1]])
            sizes = np.array([len(x) for x in lists], dtype=np.int64)
            row = np.repeat(np.arange(len(origins), dtype=np.int64), sizes)
            node = np.concatenate(lists) if lists else np.empty(0, dtype=np.int64)
            usable, exempt = self._tangency(node, origins[row] - self._nodes[node])
            return row[usable], node[usable], exempt[usable], None
        cell_index = np.array(cells, dtype=np.int64)
        begin = grid.indptr[cell_index]
        sizes = grid.indptr[cell_index + 1] - begin
        row = np.repeat(np.arange(len(origins), dtype=np.int64), sizes)
        entry = _ragged(begin, sizes)
        node = grid.nodes[entry]
        usable, exempt = self._tangency(node, origins[row] - self._nodes[node])
        return row[usable], node[usable], exempt[usable], entry[usable]

    def _sees_listed(
        self,
        origins: FloatArray,
        origin_of: IntArray,
        node: IntArray,
        exempt: IntArray,
        entry: IntArray,
    ) -> BoolArray:
        """`_visible` for origins in the grid: each (origin, node) pair is tested against only
        its grid entry's blockers (but `exempt`), the same exact test."""
        grid = self._grid
        assert grid is not None
        begin = grid.blocker_ptr[entry]
        count = grid.blocker_ptr[entry + 1] - begin
        pair = np.repeat(np.arange(len(entry), dtype=np.int64), count)
        obstacle = grid.blockers[_ragged(begin, count)]
        keep = obstacle != exempt[pair]
        return self._resolve(origins, origin_of, self._nodes[node], pair[keep], obstacle[keep])

    def _sees_near(
        self,
        origins: FloatArray,
        origin_of: IntArray,
        targets: FloatArray,
        exempt: IntArray | None = None,
    ) -> BoolArray:
        """`_visible` for the targets of a few origins: each pair is tested against every
        obstacle whose directions from its origin hold its target and that comes nearer."""
        if len(targets) == 0:
            return np.zeros(0, dtype=bool)
        b = self._blockers
        rel = targets - origins[origin_of]
        rho = np.hypot(rel[:, 0], rel[:, 1])
        theta = np.arctan2(rel[:, 1], rel[:, 0])
        reach_m = np.zeros(len(origins))
        np.maximum.at(reach_m, origin_of, rho)
        near_all = _fold_last(
            np.maximum,
            b.nx[None] * origins[:, None, 0:1] + b.ny[None] * origins[:, None, 1:2] - b.h[None],
        )
        view_origin, view_local = np.nonzero(near_all < reach_m[:, None] + DEGENERATE_M)
        view = self._views(origins, view_origin, view_local, near_all[view_origin, view_local])
        pair_target, pair_view = self._pairs(
            view, origin_of, np.arange(len(targets)), theta, rho, exempt
        )
        obstacle = view.obstacle[pair_view]
        return self._resolve(origins, origin_of, targets, pair_target, obstacle)

    def _tree(self, goal: XY) -> _Tree:
        """Shortest distances from every node to `goal` (cached per goal)."""
        tree = self._trees.get(goal)
        if tree is not None:
            return tree
        n = len(self._nodes)
        (seen,) = self._seen_many([goal])
        indptr = self._indptr.copy()
        indptr[-1] = indptr[-2] + len(seen.nodes)
        matrix = scipy.sparse.csr_matrix(
            (
                np.concatenate([self._weights, seen.dist_m]),
                np.concatenate([self._indices, seen.nodes.astype(np.int32)]),
                indptr,
            ),
            shape=(n + 1, n + 1),
        )
        dist, pred = dijkstra(matrix, directed=True, indices=n, return_predecessors=True)
        tree = _Tree(np.asarray(dist[:n], dtype=np.float64), np.asarray(pred[:n], dtype=np.int32))
        self._trees.put(goal, tree)
        return tree

    def _first_node(self, seen: _Seen, tree: _Tree) -> int:
        """The node a start seeing `seen` goes to first towards the tree's goal (`_NONE` if it
        reaches none): least (distance + tree distance), ties to the lowest index."""
        if len(seen.nodes) == 0:
            return _NONE
        score = seen.dist_m + tree.dist_m[seen.nodes]
        best = int(np.argmin(score))
        return int(seen.nodes[best]) if math.isfinite(float(score[best])) else _NONE

    def _sees(
        self,
        origins: FloatArray,
        origin_of: IntArray,
        targets: FloatArray,
        exempt: IntArray | None = None,
    ) -> BoolArray:
        """`_visible` for a few pairs: each segment is tested against the obstacles whose
        bounding boxes meet its own (cheaper than a sweep when there are few)."""
        starts = origins[origin_of]
        seg, obstacle = self._blockers.tree.query(
            shapely.linestrings(np.stack([starts, targets], axis=1))
        )
        seg, obstacle = seg.astype(np.int64), obstacle.astype(np.int64)
        if exempt is not None:
            keep = (exempt[seg] != obstacle[:, None]).all(axis=1)
            seg, obstacle = seg[keep], obstacle[keep]
        return self._resolve(origins, origin_of, targets, seg, obstacle)

    def _via(self, first: int, goal: XY) -> tuple[XY, ...]:
        """The nodes from `first` to `goal` along its search tree."""
        pred = self._tree(goal).pred
        n = len(self._nodes)
        via: list[XY] = []
        k = first
        while k != n:
            assert k >= 0, "a node on a finite path has a predecessor"
            via.append(self._node_xy[k])
            k = int(pred[k])
        return tuple(via)

    def _path_via(self, start: XY, first: int, goal: XY) -> Path:
        if first == _DIRECT:
            return Path.through((start, goal))
        return Path.through((start, *self._via(first, goal), goal))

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
    def node_count(self) -> int:
        """Graph nodes; node i is at `node_xy(i)`."""
        return len(self._nodes)

    @property
    def edges(self) -> IntArray:
        """The graph's edges as node index pairs (i < j), one per row."""
        return self._edges.copy()

    def node_xy(self, index: int) -> XY:
        return self._node_xy[index]

    def is_free(self, xy: XY) -> bool:
        return bool(self._free_check.covers(Point(xy)))

    def region_of(self, xy: XY) -> int | None:
        """Index of the connected part of free space holding `xy`, or None if blocked."""
        hits = self._part_index.query(Point(xy), predicate="covered_by")
        return int(hits.min()) if len(hits) else None

    def regions_of(self, points_xy: ArrayLike) -> IntArray:
        """`region_of` for many points at once; -1 where blocked."""
        points = np.asarray(points_xy, dtype=np.float64).reshape(-1, 2)
        result = np.full(len(points), len(self._free_parts), dtype=np.int64)
        if len(points):
            point, part = self._part_index.query(shapely.points(points), predicate="covered_by")
            np.minimum.at(result, point, part)
        result[result == len(self._free_parts)] = -1
        return result

    def reachable(self, a_xy: XY, b_xy: XY) -> bool:
        """Whether a collision-free path joins the two points (both in one free region)."""
        region = self.region_of(a_xy)
        return region is not None and region == self.region_of(b_xy)

    def segment_free(self, a: XY, b: XY) -> bool:
        return bool(self._segments_free_geos(np.array([a], float), np.array([b], float))[0])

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

    def tree_cache_info(self) -> functools._CacheInfo:
        """The per-goal search trees: one search serves every start planning to that goal."""
        return self._trees.info()

    def cache_clear(self) -> None:
        """Forget memoised paths. The searches per goal and what each point sees stay (built
        lazily, they stand for the precomputation of a static map): see `forget_searches`."""
        self._plan_cached.cache_clear()

    def forget_searches(self) -> None:
        """Forget the search trees per goal and what each point sees, as after construction."""
        self._trees.clear()
        self._seen_cache.clear()

    def _plan_uncached(self, start: XY, goal: XY) -> Path:
        ends = shapely.points([goal, start])
        if not shapely.covers(self._free_check, ends).all():
            for xy, role in ((goal, "goal"), (start, "start")):
                reason = self.blocked_reason(xy, role)
                if reason is not None:
                    raise NoPathError(reason)
        unreachable = NoPathError(f"no collision-free path from {_fmt(start)} to {_fmt(goal)}")
        if len(self._free_parts) > 1 and self.region_of(start) != self.region_of(goal):
            raise unreachable
        # One segment: GEOS against the whole free space is quicker than a sweep.
        if self.segment_free(start, goal):
            return Path.through((start, goal))
        # One sweep for what both ends see (each cached), then the goal's search (cached).
        seen_start, _ = self._seen_many([start, goal])
        first = self._first_node(seen_start, self._tree(goal))
        if first == _NONE:
            raise unreachable
        return self._path_via(start, first, goal)

    def path_matrix(
        self, starts_xy: Sequence[XY], goals_xy: Sequence[XY]
    ) -> list[list[Path | None]]:
        """`plan(start, goal)` for every start (rows) and goal (columns), None where it would
        raise: the same paths. One visibility sweep for all pairs and one per start, one search
        per goal (sweeps and searches cached like `plan`'s), then a vectorised pick per goal."""
        matrix: list[list[Path | None]] = [[None] * len(goals_xy) for _ in starts_xy]
        for r, c, path in self._matrix(starts_xy, goals_xy, want_paths=True):
            assert isinstance(path, Path)
            matrix[r][c] = path
        return matrix

    def length_matrix(self, starts_xy: Sequence[XY], goals_xy: Sequence[XY]) -> FloatArray:
        """Path lengths for every start (rows) and goal (columns), inf where there is no path;
        each equals `plan(start, goal).length_m`, without building the paths."""
        lengths = np.full((len(starts_xy), len(goals_xy)), math.inf)
        for r, c, path in self._matrix(starts_xy, goals_xy, want_paths=False):
            lengths[r, c] = path if isinstance(path, float) else path.length_m
        return lengths

    def lengths_from(self, start_xy: XY, goals_xy: Sequence[XY]) -> FloatArray:
        """Path lengths from one start to each goal, inf where there is no path."""
        lengths: FloatArray = self.length_matrix([start_xy], goals_xy)[0]
        return lengths

    def _matrix(
        self, starts_xy: Sequence[XY], goals_xy: Sequence[XY], *, want_paths: bool
    ) -> list[tuple[int, int, Path | float]]:
        """(row, column, path or its length) for every pair with a path."""
        starts = [(float(x), float(y)) for x, y in starts_xy]
        goals = [(float(x), float(y)) for x, y in goals_xy]
        found: list[tuple[int, int, Path | float]] = []
        if not starts or not goals:
            return found
        start_arr = np.array(starts, dtype=np.float64)
        goal_arr = np.array(goals, dtype=np.float64)
        start_regions = self.regions_of(start_arr)
        goal_regions = self.regions_of(goal_arr)
        row, column = np.nonzero(
            (start_regions[:, None] == goal_regions[None, :]) & (goal_regions[None, :] >= 0)
        )
        if len(row) == 0:
            return found
        direct = self._visible(start_arr, row, goal_arr[column])
        for r, c in zip(row[direct].tolist(), column[direct].tolist(), strict=True):
            found.append((r, c, Path.through((starts[r], goals[c]))))
        row, column = row[~direct], column[~direct]
        if len(row) == 0:
            return found
        rows = np.unique(row)
        seen = self._seen_many([starts[r] for r in rows.tolist()])
        self._seen_many([goals[c] for c in np.unique(column).tolist()])
        # What each start sees, concatenated: a pair's candidates are one slice.
        sizes = np.array([len(x.nodes) for x in seen], dtype=np.int64)
        ends = np.cumsum(sizes)
        all_nodes = np.concatenate([x.nodes for x in seen])
        all_dist = np.concatenate([x.dist_m for x in seen])
        slot = np.searchsorted(rows, row)
        for c in np.unique(column).tolist():
            pairs = np.flatnonzero(column == c)
            goal = goals[c]
            firsts = self._first_nodes(
                all_nodes, all_dist, ends, sizes, slot[pairs], self._tree(goal)
            )
            by_first: dict[int, list[int]] = {}
            for r, first in zip(row[pairs].tolist(), firsts.tolist(), strict=True):
                if first != _NONE:
                    by_first.setdefault(first, []).append(r)
            for first, group in by_first.items():
                via = self._via(first, goal)
                if want_paths:
                    found += [(r, c, Path.through((starts[r], *via, goal))) for r in group]
                else:
                    found += self._lengths_via(starts, group, via, goal, c)
        return found

    @staticmethod
    def _lengths_via(
        starts: Sequence[XY], group: Sequence[int], via: tuple[XY, ...], goal: XY, column: int
    ) -> list[tuple[int, int, Path | float]]:
        """Lengths of the paths (start, *via, goal) for each start of `group`, summed in the
        same order as `Path.through` (so the same floats), the legs after the first shared."""
        chain = (*via, goal)
        legs = [math.dist(a, b) for a, b in itertools.pairwise(chain)]
        result: list[tuple[int, int, Path | float]] = []
        for r in group:
            total_m = math.dist(starts[r], chain[0])
            if total_m <= 1e-12 or (legs and legs[-1] <= 1e-12):
                # Path.through would drop a repeated point: let it.
                result.append((r, column, Path.through((starts[r], *chain))))
                continue
            for leg_m in legs:
                total_m += leg_m
            result.append((r, column, total_m))
        return result

    def _first_nodes(
        self,
        all_nodes: IntArray,
        all_dist: FloatArray,
        ends: IntArray,
        sizes: IntArray,
        slots: IntArray,
        tree: _Tree,
    ) -> IntArray:
        """`_first_node` for the starts whose seen nodes are the slices `slots` of
        `all_nodes`/`all_dist` (ending at `ends`, of `sizes`), vectorised."""
        result = np.full(len(slots), _NONE, dtype=np.int64)
        length = sizes[slots]
        begin = ends[slots] - length
        owner = np.repeat(np.arange(len(slots)), length)
        index = np.arange(int(length.sum())) + np.repeat(begin - np.cumsum(length) + length, length)
        if len(index) == 0:
            return result
        score = all_dist[index] + tree.dist_m[all_nodes[index]]
        best = np.full(len(slots), math.inf)
        np.minimum.at(best, owner, score)
        # The first (lowest node) reaching each start's least score, as np.argmin picks.
        hit = np.flatnonzero((score == best[owner]) & np.isfinite(score))
        starts_hit, first = np.unique(owner[hit], return_index=True)
        result[starts_hit] = all_nodes[index[hit[first]]]
        return result
