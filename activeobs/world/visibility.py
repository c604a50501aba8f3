"""Noise-free camera geometry, shared by the simulator and the agents.

The camera sits at the robot's centre, looks along the robot's yaw and sees a marker when the
marker is in range, inside the horizontal field of view, seen at a shallow enough angle, and not
hidden behind a view-blocking obstacle.
"""

from __future__ import annotations

import math

from activeobs.scenario.schema import Camera, Surface
from activeobs.world.floorplan import XY, FloorPlan, Place
from activeobs.world.pose import Pose2D, wrap_angle

_ANGLE_TOL_RAD = 1e-9
_RANGE_TOL_M = 1e-9
# The line of sight to a marker on a face ends this far in front of the face, so that the marker
# itself lying on the place's boundary does not count as crossing the place.
_FACE_OFFSET_M = 1e-6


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
