"""Noise-free camera geometry, shared by the simulator and the agents.

The camera sits at the robot's centre, looks along the robot's yaw and sees a marker when the
marker is in range, inside the horizontal field of view, seen at a shallow enough angle, and not
hidden behind a view-blocking obstacle.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import NDArray

from activeobs.scenario.schema import Camera, Surface
from activeobs.world.floorplan import XY, FloorPlan, Place
from activeobs.world.pose import Pose2D, wrap_angle

_ANGLE_TOL_RAD = 1e-9
_RANGE_TOL_M = 1e-9
# The line of sight to a marker on a face ends this far in front of the face, so that the marker
# itself lying on the place's boundary does not count as crossing the place.
_FACE_OFFSET_M = 1e-6
# Batched checks whose value lies this close to a threshold are redone one by one, with the
# scalar arithmetic of `sees_point`: the batch then decides exactly as it would.
_GUARD = 1e-12


class _SightLines:
    """The view-blocking obstacles of a floor plan in an STRtree, for many sight lines at once:
    the same test as `FloorPlan.view_blocker_between`."""

    def __init__(self, floorplan: FloorPlan) -> None:
        blockers = [o for o in floorplan.obstacles if o.blocks_view]
        self._names = np.array([o.name for o in blockers], dtype=object)
        self._polygons = np.array([o.polygon for o in blockers], dtype=object)
        self._tree = shapely.STRtree(list(self._polygons))

    def clear(
        self, a: NDArray[np.float64], b: NDArray[np.float64], exclude: str | None
    ) -> NDArray[np.bool_]:
        """Whether each segment a[i]-b[i] crosses no view blocker's interior (but `exclude`)."""
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        lines = shapely.linestrings(np.stack([a, b], axis=1))
        line, blocker = self._tree.query(lines)
        if exclude is not None:
            keep = self._names[blocker] != exclude
            line, blocker = line[keep], blocker[keep]
        crosses = np.asarray(
            shapely.relate_pattern(lines[line], self._polygons[blocker], "T********"), dtype=bool
        )
        blocked = np.zeros(len(a), dtype=bool)
        blocked[line[crosses]] = True
        result: NDArray[np.bool_] = ~blocked
        return result


_SIGHT_LINES: weakref.WeakKeyDictionary[FloorPlan, _SightLines] = weakref.WeakKeyDictionary()


def _sight_lines(floorplan: FloorPlan) -> _SightLines:
    index = _SIGHT_LINES.get(floorplan)
    if index is None:
        index = _SIGHT_LINES[floorplan] = _SightLines(floorplan)
    return index


class CameraModel:
    """Field of view, range and maximum viewing angle of the marker camera."""

    def __init__(self, fov_deg: float, range_m: float, max_view_angle_deg: float) -> None:
        if not 0.0 < fov_deg <= 360.0:
            raise ValueError(f"fov_deg must be in (0, 360], got {fov_deg}")
        if range_m <= 0.0:
            raise ValueError(f"range_m must be positive, got {range_m}")
        if not 0.0 < max_view_angle_deg <= 90.0:
            raise ValueError(f"max_view_angle_deg must be in (0, 90], got {max_view_angle_deg}")
        self.fov_deg = fov_deg
        self.range_m = range_m
        self.max_view_angle_deg = max_view_angle_deg
        self._half_fov_rad = math.radians(fov_deg) / 2.0
        self._cos_max_view = math.cos(math.radians(max_view_angle_deg))

    @classmethod
    def from_scenario(cls, camera: Camera) -> CameraModel:
        return cls(camera.fov_deg, camera.range_m, camera.max_view_angle_deg)

    def in_fov(self, pose: Pose2D, point_xy: XY) -> bool:
        if self.fov_deg >= 360.0:
            return True
        bearing_rad = math.atan2(point_xy[1] - pose.y_m, point_xy[0] - pose.x_m)
        return abs(wrap_angle(bearing_rad - pose.yaw_rad)) <= self._half_fov_rad + _ANGLE_TOL_RAD

    def sees_point(self, pose: Pose2D, point_xy: XY, place: Place, floorplan: FloorPlan) -> bool:
        """Whether a marker at `point_xy` on `place` is visible from `pose`.

        Markers on a top surface are visible from any side at camera height: for them the
        viewing-angle check is skipped and the place itself does not hide them. Markers on a face
        must be seen from in front, within `max_view_angle_deg` of the face normal, and the line
        of sight must not pass through the place.
        """
        dx, dy = pose.x_m - point_xy[0], pose.y_m - point_xy[1]
        distance_m = math.hypot(dx, dy)
        if distance_m > self.range_m + _RANGE_TOL_M or distance_m == 0.0:
            return False
        if not self.in_fov(pose, point_xy):
            return False
        if place.surface is Surface.TOP:
            return floorplan.view_blocker_between(pose.xy(), point_xy, exclude=place.name) is None
        nx_, ny_ = place.normal_xy
        if (dx * nx_ + dy * ny_) / distance_m < self._cos_max_view - _ANGLE_TOL_RAD:
            return False
        # The place's own interior is checked too (with the end just in front of its face).
        end_xy = (point_xy[0] + nx_ * _FACE_OFFSET_M, point_xy[1] + ny_ * _FACE_OFFSET_M)
        return floorplan.view_blocker_between(pose.xy(), end_xy) is None

    def visible_slots(self, pose: Pose2D, place: Place, floorplan: FloorPlan) -> tuple[bool, ...]:
        return tuple(self.sees_point(pose, xy, place, floorplan) for xy in place.marker_slots)

    def covers(self, pose: Pose2D, place: Place, floorplan: FloorPlan) -> bool:
        """Every marker slot of `place` is seen from `pose`."""
        return all(self.sees_point(pose, xy, place, floorplan) for xy in place.marker_slots)

    def covers_many(
        self, poses: Sequence[Pose2D], place: Place, floorplan: FloorPlan
    ) -> NDArray[np.bool_]:
        """`covers` for each of `poses`, vectorised, with the same results."""
        covered = np.zeros(len(poses), dtype=bool)
        if not poses:
            return covered
        pose_xy = np.array([(p.x_m, p.y_m) for p in poses], dtype=np.float64)
        yaw = np.array([p.yaw_rad for p in poses], dtype=np.float64)
        slots = np.array(place.marker_slots, dtype=np.float64)
        dx = pose_xy[:, None, 0] - slots[None, :, 0]
        dy = pose_xy[:, None, 1] - slots[None, :, 1]
        distance_m = np.hypot(dx, dy)
        limit_m = self.range_m + _RANGE_TOL_M
        ok = (distance_m <= limit_m) & (distance_m != 0.0)
        unsure = np.abs(distance_m - limit_m) < _GUARD
        if self.fov_deg < 360.0:
            bearing = np.arctan2(-dy, -dx)
            off = np.abs((bearing - yaw[:, None] + math.pi) % (2.0 * math.pi) - math.pi)
            limit_rad = self._half_fov_rad + _ANGLE_TOL_RAD
            ok &= off <= limit_rad
            unsure |= np.abs(off - limit_rad) < _GUARD
        ends = slots
        exclude: str | None = place.name
        if place.surface is not Surface.TOP:
            nx_, ny_ = place.normal_xy
            cosine = (dx * nx_ + dy * ny_) / np.where(distance_m > 0.0, distance_m, 1.0)
            limit = self._cos_max_view - _ANGLE_TOL_RAD
            ok &= cosine >= limit
            unsure |= np.abs(cosine - limit) < _GUARD
            ends = np.stack(
                [slots[:, 0] + nx_ * _FACE_OFFSET_M, slots[:, 1] + ny_ * _FACE_OFFSET_M], 1
            )
            exclude = None
        # Near a threshold, decide that (pose, slot) as `sees_point` does.
        for i, j in zip(*np.nonzero(unsure), strict=True):
            ok[i, j] = self.sees_point(poses[int(i)], place.marker_slots[int(j)], place, floorplan)
        rows = np.flatnonzero(ok.all(axis=1))
        if len(rows) == 0:
            return covered
        # Sight lines for the slots not yet decided in full (an unsure one was).
        row_of, slot_of = np.nonzero(~unsure[rows])
        clear = _sight_lines(floorplan).clear(pose_xy[rows][row_of], ends[slot_of], exclude)
        blocked_rows = np.zeros(len(rows), dtype=bool)
        blocked_rows[row_of[~clear]] = True
        covered[rows[~blocked_rows]] = True
        return covered
