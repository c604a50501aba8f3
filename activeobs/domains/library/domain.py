"""The library's hook: a delivery plan travels only from the robot, and between pickups and
drops, which keeps the problem's travel costs (and path queries) few."""

from __future__ import annotations

from collections.abc import Sequence

from activeobs.domain.facts import Fact
from activeobs.domain.interface import PlanningState
from activeobs.domains.pddl import PddlDomain


class LibraryDomain(PddlDomain):
    def trips(
        self, state: PlanningState, places: Sequence[str], goals: Sequence[Fact]
    ) -> list[tuple[str, str]]:
        """From where the robot is to every place; from each place a book lies on to each
        destination and back (after a delivery the robot fetches the next book). Books only
        ever lie on the places of believed facts, and go where the goals say. A state with
        other goals gets every trip."""
        if any(g.predicate != "on" for g in goals):
            return super().trips(state, places, goals)
        located = {f.args[1] for f in state.facts if f.predicate == "on"}
        pickups = sorted(located & set(places))
        drops = sorted({g.args[1] for g in goals} & set(places))
        trips = {(state.robot_at, p) for p in places}
        for pickup in pickups:
            trips.update((pickup, drop) for drop in drops)
            trips.update((drop, pickup) for drop in drops)
        return sorted((a, b) for a, b in trips if a != b)
