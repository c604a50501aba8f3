"""The tidy-home domain's hook (optional): a plan travels only from where the robot is, and
between the spots toys lie at and the boxes, which keeps the travel costs the planner gets, and
the path queries they take, few."""

from __future__ import annotations

from collections.abc import Sequence

from activeobs.domain.facts import Fact
from activeobs.domain.interface import PlanningState
from activeobs.domains.pddl import PddlDomain


class TidyHome(PddlDomain):
    def trips(
        self, state: PlanningState, places: Sequence[str], goals: Sequence[Fact]
    ) -> list[tuple[str, str]]:
        if any(g.predicate != "lies" for g in goals):
            return super().trips(state, places, goals)  # other goals: every trip
        lying = {f.args[1] for f in state.facts if f.predicate == "lies"}
        pickups = sorted(lying & set(places))
        boxes = sorted({g.args[1] for g in goals} & set(places))
        trips = {(state.robot_at, p) for p in places}
        for pickup in pickups:
            trips.update((pickup, box) for box in boxes)
            trips.update((box, pickup) for box in boxes)
        return sorted((a, b) for a, b in trips if a != b)
