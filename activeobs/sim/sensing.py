"""The simulated marker camera: true sightings from geometry, then seeded noise.

Draws, per scan and in this order: one uniform per true sighting (only if the miss probability is
positive), then one per covered place (only if the false-positive rate is positive), plus one for
the spurious object when a false positive occurs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from activeobs.robot.skills import MarkerSighting, ScanReport
from activeobs.sim.objects import ObjectLedger
from activeobs.sim.streams import pick
from activeobs.world.floorplan import FloorPlan
from activeobs.world.pose import Pose2D
from activeobs.world.visibility import CameraModel


@dataclass(frozen=True)
class ScanOutcome:
    """What the robot is told (`report`), and the noise behind it, for the event log."""

    report: ScanReport
    missed: tuple[MarkerSighting, ...]
    spurious: tuple[MarkerSighting, ...]


class MarkerSensor:
    def __init__(
        self,
        floorplan: FloorPlan,
        camera: CameraModel,
        miss_probability: float,
        false_positive_rate: float,
        rng: np.random.Generator,
    ) -> None:
        self._floorplan = floorplan
        self._camera = camera
        self._miss_probability = miss_probability
        self._false_positive_rate = false_positive_rate
        self._rng = rng
        self._place_order = {name: i for i, name in enumerate(floorplan.places)}

    def covered_places(self, pose: Pose2D) -> tuple[str, ...]:
        return tuple(
            name
            for name, place in self._floorplan.places.items()
            if self._camera.covers(pose, place, self._floorplan)
        )

    def true_sightings(self, pose: Pose2D, ledger: ObjectLedger) -> list[MarkerSighting]:
        found = []
        for obj in ledger.names:
            place_name = ledger.place_of(obj)
            slot_xy = ledger.slot_xy(obj)
            if place_name is None or slot_xy is None:
                continue  # in the gripper, or handed over
            place = self._floorplan.place(place_name)
            if self._camera.sees_point(pose, slot_xy, place, self._floorplan):
                found.append(MarkerSighting(ledger.marker_ids[obj], obj, place_name))
        return found

    def scan(self, pose: Pose2D, t_s: float, ledger: ObjectLedger) -> ScanOutcome:
        seen: list[MarkerSighting] = []
        missed: list[MarkerSighting] = []
        for sighting in self.true_sightings(pose, ledger):
            if self._miss_probability > 0.0 and self._rng.random() < self._miss_probability:
                missed.append(sighting)
            else:
                seen.append(sighting)
        covered = self.covered_places(pose)
        spurious: list[MarkerSighting] = []
        for place in covered:
            if self._false_positive_rate <= 0.0:
                break
            if self._rng.random() >= self._false_positive_rate:
                continue
            absent = [o for o in ledger.names if ledger.place_of(o) != place]
            if absent:
                obj = pick(absent, float(self._rng.random()))
                spurious.append(MarkerSighting(ledger.marker_ids[obj], obj, place))
        sightings = sorted(seen + spurious, key=lambda s: (self._place_order[s.place], s.marker_id))
        report = ScanReport(t_s, pose, tuple(sightings), covered)
        return ScanOutcome(report, tuple(missed), tuple(spurious))
