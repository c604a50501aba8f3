"""Checks across the fields of a scenario that already passed the schema, and against its domain.

`check_scenario` collects every problem rather than stopping at the first, so that one run of
`activeobs validate` lists everything to fix. Each problem carries the field path of the value
to change; the loader adds the file name and line. The domain says which place and object types
exist, which predicates the facts may use and which behaviors durations and limits may name.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from activeobs.core.errors import ActiveObsError
from activeobs.domain.facts import Fact
from activeobs.scenario.layout_checks import check_layout
from activeobs.scenario.problems import (
    Loc,
    Problem,
    did_you_mean,
    expected_one_of,
    format_loc,
    listing,
)
from activeobs.scenario.schema import SCHEMA_VERSION, Scenario

if TYPE_CHECKING:
    from activeobs.domains.definition import DomainDefinition

RESERVED_PREFIX = "unknown-of-"  # the planner's stand-ins for unlocated objects


def check_scenario(scenario: Scenario) -> list[Problem]:
    """Every semantic problem of `scenario`, in a fixed order; empty when it is consistent."""
    if scenario.schema_version != SCHEMA_VERSION:
        # Under another version the rest of the file may mean something else: stop here.
        return [version_problem(scenario.schema_version)]
    from activeobs.domains.definition import DomainError
    from activeobs.domains.registry import domain_class, domain_names, load_definition

    problems = _check_unique_names(scenario)
    problems += _check_simulator(scenario)
    problems += _check_planner(scenario)
    try:
        domain = load_definition(scenario.domain)
        domain_class(domain)  # a plugin that does not load would only fail when a run starts
    except DomainError as exc:
        # One line per problem of the domain's own files, each naming its file.
        problems += [Problem(("domain",), p) for p in exc.problems]
    except ActiveObsError as exc:
        # The checks that need no domain still run: one validation lists all it can.
        message = str(exc).replace("\n", " ") + did_you_mean(scenario.domain, domain_names())
        problems.append(Problem(("domain",), message))
    else:
        problems += _Checker(scenario, domain).problems()
        if scenario.planner == "ortools-routing" and domain.behaviors.routing is None:
            problems.append(
                Problem(
                    ("planner",),
                    f"ortools-routing plans deliveries, and the {domain.name} domain declares "
                    "none (no `routing` in its behaviors.yaml); use fast-downward",
                )
            )
    return [*problems, *check_layout(scenario)]


MIGRATE_HINT = "version 1 is the library-only format: `activeobs migrate OLD NEW` converts it"


def version_problem(version: object) -> Problem:
    return Problem(
        ("schema_version",),
        f"unsupported schema version {version!r}; this activeobs reads version {SCHEMA_VERSION}"
        + (f" ({MIGRATE_HINT})" if version == 1 else ""),
    )


def _check_simulator(scenario: Scenario) -> list[Problem]:
    """A simulator no one registered would only fail when a run starts."""
    from activeobs.sim.registry import names

    if scenario.simulator in names():
        return []
    return [Problem(("simulator",), expected_one_of(scenario.simulator, names(), what="simulator"))]


def _check_planner(scenario: Scenario) -> list[Problem]:
    from activeobs.planning.engines import planner_names

    if scenario.planner in planner_names():
        return []
    return [
        Problem(("planner",), expected_one_of(scenario.planner, planner_names(), what="planner"))
    ]


def _duplicates(values: Sequence[object], loc_of: Iterable[Loc], *, what: str) -> list[Problem]:
    """A problem for each value already seen earlier in `values`."""
    first: dict[object, Loc] = {}
    problems: list[Problem] = []
    for value, loc in zip(values, loc_of, strict=True):
        if value in first:
            problems.append(
                Problem(loc, f"duplicate {what} {value!r} (first at {format_loc(first[value])})")
            )
        else:
            first[value] = loc
    return problems


def _check_unique_names(scenario: Scenario) -> list[Problem]:
    places = scenario.world.places
    objects = scenario.objects
    problems = _duplicates(
        [p.name for p in places],
        [("world", "places", i, "name") for i in range(len(places))],
        what="place name",
    )
    problems += _duplicates(
        [o.name for o in objects],
        [("objects", i, "name") for i in range(len(objects))],
        what="object name",
    )
    problems += _duplicates(
        [o.marker_id for o in objects],
        [("objects", i, "marker_id") for i in range(len(objects))],
        what="marker id",
    )
    place_names = {p.name for p in places}
    for index, obj in enumerate(objects):
        if obj.name in place_names:
            problems.append(
                Problem(
                    ("objects", index, "name"),
                    f"object name {obj.name!r} is also a place name; expected distinct names",
                )
            )
    for loc, name in [
        *((("world", "places", i, "name"), p.name) for i, p in enumerate(places)),
        *((("objects", i, "name"), o.name) for i, o in enumerate(objects)),
    ]:
        if name.startswith(RESERVED_PREFIX):
            problems.append(Problem(loc, f"names starting {RESERVED_PREFIX!r} are reserved"))
    return problems


def _a(word: str) -> str:
    """ "a shelf", "an item": type names in messages read as English."""
    return f"{'an' if word[:1].lower() in 'aeiou' else 'a'} {word}"


class _Checker:
    """The checks that need the domain."""

    def __init__(self, scenario: Scenario, domain: DomainDefinition) -> None:
        self.s = scenario
        self.d = domain
        self.places = {p.name: p for p in scenario.world.places}
        self.objects = {o.name: o for o in scenario.objects}
        self.constants = {o.name for o in domain.template.all_objects}
        self.task_specs = domain.task_specs()  # built once: each task is checked against them

    def problems(self) -> list[Problem]:
        return [
            *self._types(),
            *self._objects(),
            *self._prior(),
            *self._half_lives(),
            *self._movers(),
            *self._tasks(),
            *self._search_order(),
            *self._behaviors(),
            *self._capacity(),
        ]

    # -- names and types ------------------------------------------------------------------------

    def _place_problem(self, loc: Loc, name: str) -> list[Problem]:
        if name in self.places:
            return []
        return [Problem(loc, expected_one_of(name, self.places, what="place"))]

    def _object_problem(self, loc: Loc, name: str) -> list[Problem]:
        if name in self.objects:
            return []
        return [Problem(loc, expected_one_of(name, self.objects, what="object"))]

    def _types(self) -> list[Problem]:
        problems: list[Problem] = []
        for index, place in enumerate(self.s.world.places):
            problems += self._place_type_problem(("world", "places", index, "type"), place.type)
        for name in self.s.world.place_types:
            problems += self._place_type_problem(("world", "place_types", name), name)
        return problems

    def _place_type_problem(self, loc: Loc, type_name: str) -> list[Problem]:
        types = self.d.type_parents
        what = f"type of the {self.d.name} domain"
        if type_name not in types:
            return [Problem(loc, expected_one_of(type_name, types, what=what))]
        # A place is where the robot can stand: its type must be one robot-at takes.
        robot_at = self.d.behaviors.robot.at
        (location,) = self.d.predicates[robot_at]  # one parameter: checked with the domain
        if self.d.is_a(type_name, location.type):
            return []
        fitting = [t for t in types if self.d.is_a(t, location.type)]
        return [
            Problem(
                loc,
                f"{type_name} is not a place type of the {self.d.name} domain ({robot_at} takes "
                f"{_a(location.type)}); expected one of: {', '.join(fitting)}",
            )
        ]

    def _locator(self, obj: str) -> str | None:
        """The observable predicate that locates an object, by its type."""
        type_name = self.objects[obj].type
        for name, observable in self.d.observables.items():
            if self.d.is_a(type_name, observable.object_type):
                return name
        return None

    def _can_hold(self, place: str, obj: str) -> bool:
        locator = self._locator(obj)
        if locator is None or place not in self.places:
            return False
        return self.d.is_a(self.places[place].type, self.d.observables[locator].place_type)

    def _cannot_hold(self, place: str, obj: str) -> str:
        fitting = [p for p in self.places if self._can_hold(p, obj)]
        return (
            f"{obj} is {_a(self.objects[obj].type)} and cannot be at {place} "
            f"({_a(self.places[place].type)}) in the {self.d.name} domain; expected a place "
            f"that can hold it (one of: {listing(fitting)})"
        )

    def _objects(self) -> list[Problem]:
        problems: list[Problem] = []
        types = self.d.type_parents
        for index, obj in enumerate(self.s.objects):
            loc = ("objects", index)
            if obj.type not in types:
                problems.append(
                    Problem(
                        (*loc, "type"),
                        expected_one_of(obj.type, types, what=f"type of the {self.d.name} domain"),
                    )
                )
                continue
            if self._locator(obj.name) is None:
                observed = ", ".join(
                    f"{n} ({o.object_type})" for n, o in self.d.observables.items()
                )
                problems.append(
                    Problem(
                        (*loc, "type"),
                        f"no observable predicate locates {_a(obj.type)}; expected a type one of "
                        f"these is about: {observed}",
                    )
                )
                continue
            problems += self._place_problem((*loc, "at"), obj.at)
            if obj.at in self.places and not self._can_hold(obj.at, obj.name):
                problems.append(Problem((*loc, "at"), self._cannot_hold(obj.at, obj.name)))
        return problems

    # -- facts ----------------------------------------------------------------------------------

    def _fact(
        self, loc: Loc, text: str, *, observable_only: bool
    ) -> tuple[Fact | None, list[Problem]]:
        """The fact `text` names, or the problems with it."""
        try:
            fact = Fact.parse(text)
        except ValueError as exc:
            return None, [Problem(loc, str(exc))]
        params = self.d.predicates.get(fact.predicate)
        if params is None:
            return None, [
                Problem(loc, expected_one_of(fact.predicate, self.d.predicates, what="predicate"))
            ]
        if observable_only and fact.predicate not in self.d.observables:
            return None, [
                Problem(
                    loc,
                    f"{fact.predicate} is not observable in the {self.d.name} domain; expected "
                    f"one of: {', '.join(self.d.observables)}",
                )
            ]
        if len(fact.args) != len(params):
            return None, [
                Problem(
                    loc,
                    f"{fact.predicate} takes {len(params)} argument(s) "
                    f"({', '.join(f'{p.name} - {p.type}' for p in params)}), got {len(fact.args)}",
                )
            ]
        problems: list[Problem] = []
        for arg, param in zip(fact.args, params, strict=True):
            type_name = self._type_of(arg)
            if type_name is None:
                # Only the names that fit the parameter: "unknown book 'book_9' (expected one
                # of: book_1, book_2)", not every object, place and constant.
                fitting = [
                    n for n in self._names() if self.d.is_a(self._type_of(n) or "", param.type)
                ]
                problems.append(Problem(loc, expected_one_of(arg, fitting, what=param.type)))
            elif not self.d.is_a(type_name, param.type):
                problems.append(
                    Problem(
                        loc,
                        f"{arg} is {_a(type_name)}; {fact.predicate} expects {_a(param.type)} for "
                        f"{param.name}",
                    )
                )
        return (None if problems else fact), problems

    def _names(self) -> list[str]:
        """Every name a fact may use: objects, places, then the domain's constants."""
        return [*self.objects, *self.places, *sorted(self.constants)]

    def _type_of(self, name: str) -> str | None:
        if name in self.objects:
            return self.objects[name].type
        if name in self.places:
            return self.places[name].type
        for obj in self.d.template.all_objects:
            if obj.name == name:
                return str(obj.type.name)
        return None

    def _prior(self) -> list[Problem]:
        problems: list[Problem] = []
        first: dict[str, int] = {}
        for index, prior in enumerate(self.s.knowledge.prior):
            loc = ("knowledge", "prior", index, "fact")
            fact, found = self._fact(loc, prior.fact, observable_only=True)
            problems += found
            if fact is None:
                continue
            obj = self.d.observables[fact.predicate].object_of(fact)
            if obj in first:
                problems.append(
                    Problem(
                        loc,
                        f"{obj} already has a prior fact (knowledge.prior[{first[obj]}]); "
                        "expected at most one: an object is at one place at a time",
                    )
                )
            else:
                first[obj] = index
        return problems

    def _half_lives(self) -> list[Problem]:
        return [
            Problem(
                ("knowledge", "half_life_s", name),
                expected_one_of(name, self.d.observables, what="observable predicate"),
            )
            for name in self.s.knowledge.half_life_s
            if name not in self.d.observables
        ]

    def _movers(self) -> list[Problem]:
        problems: list[Problem] = []
        for index, event in enumerate(self.s.movers.events):
            loc = ("movers", "events", index)
            problems += self._object_problem((*loc, "object"), event.object)
            problems += self._place_problem((*loc, "from"), event.from_place)
            problems += self._place_problem((*loc, "to"), event.to_place)
            if event.from_place == event.to_place:
                problems.append(
                    Problem(
                        (*loc, "to"),
                        f"expected a place other than 'from', got {event.to_place!r} for both",
                    )
                )
            elif (
                event.object in self.objects
                and event.to_place in self.places
                and not self._can_hold(event.to_place, event.object)
            ):
                problems.append(
                    Problem((*loc, "to"), self._cannot_hold(event.to_place, event.object))
                )
        stochastic = self.s.movers.stochastic
        for index, name in enumerate(stochastic.objects):
            problems += self._object_problem(("movers", "stochastic", "objects", index), name)
        for index, place in enumerate(stochastic.places):
            problems += self._place_problem(("movers", "stochastic", "places", index), place)
        return problems

    def _tasks(self) -> list[Problem]:
        problems: list[Problem] = []
        first: dict[str, int] = {}
        for index, text in enumerate(self.s.tasks):
            loc = ("tasks", index)
            fact, found = self._fact(loc, text, observable_only=False)
            problems += found
            if fact is None:
                continue
            objects = [a for a in fact.args if a in self.objects]
            if not objects:
                problems.append(
                    Problem(loc, f"{text} is about no object; expected a goal about an object")
                )
                continue
            problems += self._unachievable(loc, fact)
            if objects[0] in first:
                problems.append(
                    Problem(
                        loc,
                        f"{objects[0]} already has a task (tasks[{first[objects[0]]}]); "
                        "expected one task per object",
                    )
                )
            else:
                first[objects[0]] = index
        return problems

    def _unachievable(self, loc: Loc, goal: Fact) -> list[Problem]:
        """A goal no action's effect can make true, for these arguments' types: the planner
        would find no plan (a book delivered to a shelf, where the library's place action
        takes a table)."""
        shapes: list[str] = []
        for spec in self.task_specs.values():
            types = {p.name: p.type for p in spec.parameters}
            for atom in spec.effects:
                if not atom.positive or atom.predicate != goal.predicate:
                    continue
                if len(atom.args) != len(goal.args):
                    continue
                binding: dict[str, str] = {}
                if all(
                    binding.setdefault(template, arg) == arg
                    and self.d.is_a(self._type_of(arg) or "", types[template])
                    if template in types
                    else template == arg
                    for template, arg in zip(atom.args, goal.args, strict=True)
                ):
                    return []
                typed = ", ".join(f"{a} - {types[a]}" if a in types else a for a in atom.args)
                shapes.append(f"{spec.name} makes {atom.predicate}({typed})")
        if not shapes:
            return [
                Problem(
                    loc,
                    f"no action of the {self.d.name} domain makes {goal.predicate} true; "
                    "expected a goal some action achieves",
                )
            ]
        return [
            Problem(
                loc,
                f"no action of the {self.d.name} domain makes {goal} true: "
                f"{'; '.join(shapes)}; expected arguments of those types",
            )
        ]

    def _search_order(self) -> list[Problem]:
        problems: list[Problem] = []
        first_at: dict[str, int] = {}
        for index, place in enumerate(self.s.search_order):
            loc = ("search_order", index)
            problems += self._place_problem(loc, place)
            if place in first_at:
                problems.append(
                    Problem(
                        loc,
                        f"{place} appears twice (first at search_order[{first_at[place]}]); "
                        "expected each place once",
                    )
                )
            else:
                first_at[place] = index
        return problems

    # -- behaviors ------------------------------------------------------------------------------

    def _behaviors(self) -> list[Problem]:
        names = self.d.behavior_names()
        travel = set(self.d.travel_behaviors())
        problems: list[Problem] = []
        for key in ("durations_s", "limits_s"):
            for name in getattr(self.s, key):
                if name not in names:
                    problems.append(
                        Problem(
                            (key, name),
                            expected_one_of(
                                name, names, what=f"behavior of the {self.d.name} domain"
                            ),
                        )
                    )
                elif key == "durations_s" and name in travel:
                    problems.append(
                        Problem(
                            (key, name),
                            f"{name} takes the travel time of its trip; expected no duration",
                        )
                    )
        # A nominal duration above its behavior's limit would make every such behavior overrun.
        tasks = self.d.task_specs(self.s.durations_s, self.s.limits_s)
        durations = {n: s.nominal_duration_s for n, s in tasks.items()}
        limits = {n: s.max_duration_s for n, s in tasks.items()}
        for kind, spec in self.d.observation_specs(self.s.durations_s, self.s.limits_s).items():
            durations[str(kind)] = spec.nominal_duration_s
            limits[str(kind)] = spec.max_duration_s
        for name, duration_s in durations.items():
            limit_s = limits[name]
            if duration_s is not None and limit_s is not None and duration_s > limit_s:
                where = ("durations_s", name) if name in self.s.durations_s else ("limits_s", name)
                problems.append(
                    Problem(
                        where,
                        f"{name} takes {duration_s:g} s; expected at most its limit {limit_s:g} s, "
                        "or every one would overrun its maximum execution time",
                    )
                )
        return problems

    # -- capacity -------------------------------------------------------------------------------

    def _capacity(self) -> list[Problem]:
        """No place starts overfull, and every destination has room for what goes there."""
        world = self.s.world
        capacity = {p.name: world.slots_of(p) for p in world.places}
        problems: list[Problem] = []
        lying: dict[str, list[str]] = {}
        for index, obj in enumerate(self.s.objects):
            if obj.at not in capacity:
                continue
            here = lying.setdefault(obj.at, [])
            here.append(obj.name)
            if len(here) == capacity[obj.at] + 1:
                problems.append(
                    Problem(
                        ("objects", index, "at"),
                        f"{obj.at} has {capacity[obj.at]} slot(s) and {obj.name} would be "
                        f"object {len(here)} there; expected at most {capacity[obj.at]} "
                        "(or more `slots`)",
                    )
                )
        destination: dict[int, tuple[str, str]] = {}
        for index, text in enumerate(self.s.tasks):
            try:
                fact = Fact.parse(text)
            except ValueError:
                continue
            observable = self.d.observables.get(fact.predicate)
            if observable is None or len(fact.args) != observable.arity:
                continue
            destination[index] = (observable.object_of(fact), observable.place_of(fact))
        moved = {obj for obj, _ in destination.values()}
        incoming: dict[str, int] = {}
        for index, (_, place) in destination.items():
            if place not in capacity:
                continue
            incoming[place] = incoming.get(place, 0) + 1
            staying = [o for o in lying.get(place, []) if o not in moved]
            if incoming[place] + len(staying) == capacity[place] + 1:
                already = f" besides {len(staying)} object(s) already there" if staying else ""
                problems.append(
                    Problem(
                        ("tasks", index),
                        f"{place} has {capacity[place]} slot(s): {incoming[place]} deliveries"
                        f"{already} do not fit; expected at most {capacity[place] - len(staying)} "
                        "deliveries there (or more `slots`)",
                    )
                )
        return problems
