"""Planar poses. Angles in radians, lengths in metres."""

from __future__ import annotations

import math

import msgspec


class Pose2D(msgspec.Struct, frozen=True):
    """A planar pose in the map frame: x east, y north, yaw counterclockwise from east."""

    x_m: float
    y_m: float
    yaw_rad: float = 0.0

    def distance_to(self, other: Pose2D) -> float:
        return math.hypot(other.x_m - self.x_m, other.y_m - self.y_m)

    def xy(self) -> tuple[float, float]:
        return (self.x_m, self.y_m)


def wrap_angle(angle_rad: float) -> float:
    """Map an angle to [-pi, pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def heading(from_xy: tuple[float, float], to_xy: tuple[float, float]) -> float:
    return math.atan2(to_xy[1] - from_xy[1], to_xy[0] - from_xy[0])
