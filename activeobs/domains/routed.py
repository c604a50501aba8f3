"""Deliveries with capacity 1 planned by the OR-Tools router, as the same task steps.

A domain whose behaviors.yaml has a `routing` section (a goal predicate, a pick and a drop
behavior) can put a planning state whose goals are all deliveries (`goal(object, place)`) as
routing requests: pick each object at the place it is believed at, drop it at its goal's place,
one at a time. The route comes back as the PDDL actions a plan would have (a navigation to each
visit, then the pick or the drop) and becomes task steps through `PddlDomain.to_steps`, so the
agents cannot tell a routed plan from a PDDL one. Costs are the PDDL's: each trip and each
behavior's duration rounded to the domain's cost units, summed.

A state the router cannot express (another kind of goal, more than one object carried, a
navigation that needs more than its two places) returns None, and the domain plans it with
the router's fallback PDDL planner.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from activeobs.domain.interface import PlanningState, Travel
from activeobs.domain.specs import TaskBehaviorSpec
from activeobs.planning.result import PlannedAction, PlanResult, PlanStatus
from activeobs.planning.routing import (
    DeliveryRouter,
    HeldItem,
    Request,
    RouteResult,
    RouteStatus,
    Visit,
    VisitKind,
)

if TYPE_CHECKING:
    from activeobs.domains.pddl import PddlDomain

_STATUS = {RouteStatus.INFEASIBLE: PlanStatus.UNSOLVABLE, RouteStatus.TIMEOUT: PlanStatus.TIMEOUT}


class DeliveryRoutes:
    """The routing view of one domain: which behaviors pick, drop and drive, bound once."""

    def __init__(self, domain: PddlDomain) -> None:
        routing = domain.definition.behaviors.routing
        assert routing is not None, "checked by the caller"
        self.domain = domain
        self.goal = routing.goal
        self.pick = domain.task_specs[routing.pick]
        self.drop = domain.task_specs[routing.drop]
        drop_object = dict(self.drop.skill_args)["object"]
        # What says the robot carries an object: the drop's one-argument precondition on it.
        self.carried = tuple(
            atom.predicate
            for atom in self.drop.preconditions
            if atom.positive and atom.args == (drop_object,)
        )
        self.navigations = [s for s in domain.task_specs.values() if s.is_navigation]

    def plan(
        self,
        state: PlanningState,
        travel: Travel,
        router: DeliveryRouter,
        *,
        timeout_s: float,
        stand_ins: dict[str, str] | None = None,
    ) -> PlanResult | None:
        """The routed plan for `state`; None when the router cannot express it."""
        stand_ins = stand_ins or {}
        goals = {}
        for goal in state.goals:
            if goal.predicate != self.goal or len(goal.args) != 2:
                return None
            goals[goal.args[0]] = goal.args[1]
        located = {
            f.args[0]: f.args[1]
            for f in state.facts
            if f.predicate == self.goal and f.args[0] in goals
        }
        held = [f.args[0] for f in state.facts if f.predicate in self.carried]
        if len(held) > 1 or any(obj not in goals for obj in held):
            return None
        requests = []
        for obj, place in goals.items():
            if obj in held:
                continue
            if obj not in located:
                return None
            if located[obj] != place:
                requests.append(Request(obj, located[obj], place))
        carried = HeldItem(held[0], goals[held[0]]) if held else None
        times = self._travel_times(state.robot_at, requests, carried, travel, stand_ins)
        route = router.route(
            state.robot_at,
            requests,
            times,
            held=carried,
            service_s=self._service_s,
            units_per_s=self.domain.definition.behaviors.costs.units_per_s,
            time_limit_s=timeout_s,
        )
        return self._result(route, state.robot_at, stand_ins)

    def _service_s(self, visit: Visit) -> float:
        spec = self.pick if visit.kind is VisitKind.PICKUP else self.drop
        return spec.nominal_duration_s or 0.0

    def _travel_times(
        self,
        start: str,
        requests: Sequence[Request],
        held: HeldItem | None,
        travel: Travel,
        stand_ins: dict[str, str],
    ) -> dict[tuple[str, str], float]:
        """Every leg a route may take, asked of `travel` in one batch (stand-ins as the real
        places they stand for)."""
        origins = [start, *(r.drop for r in requests), *([held.drop] if held else [])]
        legs = {(o, r.pickup) for o in origins for r in requests}
        legs |= {(r.pickup, r.drop) for r in requests}
        if held is not None:
            legs.add((start, held.drop))
        legs = {(a, b) for a, b in legs if a != b}
        ordered = sorted(legs)
        real = [(stand_ins.get(a, a), stand_ins.get(b, b)) for a, b in ordered]
        asked = sorted({(a, b) for a, b in real if a != b})
        seconds = dict(zip(asked, travel(asked), strict=True)) if asked else {}
        return {
            leg: (0.0 if a == b else float(seconds[(a, b)]))
            for leg, (a, b) in zip(ordered, real, strict=True)
        }

    def _result(
        self, route: RouteResult, start: str, stand_ins: dict[str, str]
    ) -> PlanResult | None:
        if not route.solved:
            status = _STATUS.get(route.status, PlanStatus.ERROR)
            return PlanResult(status, (), route.solve_time_s, route.solver, route.message)
        actions: list[PlannedAction] = []
        here = start
        for visit in route.visits:
            if visit.location != here:
                trip = self._trip(here, visit.location, stand_ins)
                if trip is None:
                    return None
                actions.append(trip)
                here = visit.location
            spec = self.pick if visit.kind is VisitKind.PICKUP else self.drop
            action = _ground(spec, {"object": visit.item, "place": visit.location})
            if action is None:
                return None
            actions.append(action)
        message = route.message or f"{len(route.visits)} visits routed"
        return PlanResult(
            PlanStatus.SOLVED, tuple(actions), route.solve_time_s, route.solver, message, route.cost
        )

    def _trip(
        self, origin: str, destination: str, stand_ins: dict[str, str]
    ) -> PlannedAction | None:
        """The navigation whose parameter types take `origin` and `destination`."""
        definition = self.domain.definition
        types = (
            self._type_of(stand_ins.get(origin, origin)),
            self._type_of(stand_ins.get(destination, destination)),
        )
        for spec in self.navigations:
            if spec.travel is None or len(spec.parameters) != 2:
                continue
            binding = {spec.travel[0]: origin, spec.travel[1]: destination}
            wanted = {p.name: p.type for p in spec.parameters}
            if set(wanted) != set(binding):
                continue
            if all(
                t is not None and definition.is_a(t, wanted[p])
                for p, t in zip(spec.travel, types, strict=True)
            ):
                return PlannedAction(spec.name, tuple(binding[p.name] for p in spec.parameters))
        return None

    def _type_of(self, location: str) -> str | None:
        place_type = self.domain.place_type(location)
        if place_type is not None:
            return place_type
        constants = {o.name: o.type.name for o in self.domain.definition.template.all_objects}
        return constants.get(location)


def _ground(spec: TaskBehaviorSpec, skill_args: dict[str, str]) -> PlannedAction | None:
    """`spec`'s action with its skill arguments bound; None if another parameter is left."""
    binding = {param: skill_args[arg] for arg, param in spec.skill_args if arg in skill_args}
    if {p.name for p in spec.parameters} != set(binding):
        return None
    return PlannedAction(spec.name, tuple(binding[p.name] for p in spec.parameters))
