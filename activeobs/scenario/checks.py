"""Checks across the fields of a scenario that already passed the schema.

`check_scenario` collects every problem rather than stopping at the first, so that one run of
`activeobs validate` lists everything to fix. Each problem carries the field path of the value
to change; the loader adds the file name and line.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from activeobs.scenario.layout_checks import check_layout
from activeobs.scenario.problems import Loc, Problem, expected_one_of, format_loc
from activeobs.scenario.schema import SCHEMA_VERSION, Scenario


def check_scenario(scenario: Scenario) -> list[Problem]:
    """Every semantic problem of `scenario`, in a fixed order; empty when it is consistent."""
    if scenario.schema_version != SCHEMA_VERSION:
        # Under another version the rest of the file may mean something else: stop here.
        return [version_problem(scenario.schema_version)]
    return [
        *_check_unique_names(scenario),
        *_check_books(scenario),
        *_check_prior(scenario),
        *_check_readers(scenario),
        *_check_tasks(scenario),
        *_check_search_order(scenario),
        *_check_capacity(scenario),
        *_check_timing(scenario),
        *check_layout(scenario),
    ]


def version_problem(version: object) -> Problem:
    return Problem(
        ("schema_version",),
        f"unsupported schema version {version!r}; this activeobs reads version {SCHEMA_VERSION}",
    )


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
    furniture = scenario.world.furniture
    books = scenario.books
    problems = _duplicates(
        [f.name for f in furniture],
        [("world", "furniture", i, "name") for i in range(len(furniture))],
        what="furniture name",
    )
    problems += _duplicates(
        [b.name for b in books],
        [("books", i, "name") for i in range(len(books))],
        what="book name",
    )
    problems += _duplicates(
        [b.marker_id for b in books],
        [("books", i, "marker_id") for i in range(len(books))],
        what="marker id",
    )
    places = {f.name for f in furniture}
    for index, book in enumerate(books):
        if book.name in places:
            problems.append(
                Problem(
                    ("books", index, "name"),
                    f"book name {book.name!r} is also a furniture name; expected distinct names",
                )
            )
    return problems


def _places(scenario: Scenario) -> list[str]:
    return [f.name for f in scenario.world.furniture]


def _books(scenario: Scenario) -> list[str]:
    return [b.name for b in scenario.books]


def _place_problem(scenario: Scenario, loc: Loc, place: str) -> list[Problem]:
    places = _places(scenario)
    if place in places:
        return []
    return [Problem(loc, expected_one_of(place, places, what="place"))]


def _book_problem(scenario: Scenario, loc: Loc, book: str) -> list[Problem]:
    books = _books(scenario)
    if book in books:
        return []
    return [Problem(loc, expected_one_of(book, books, what="book"))]


def _check_books(scenario: Scenario) -> list[Problem]:
    problems: list[Problem] = []
    for index, book in enumerate(scenario.books):
        problems += _place_problem(scenario, ("books", index, "place"), book.place)
    return problems


def _check_prior(scenario: Scenario) -> list[Problem]:
    problems: list[Problem] = []
    first_fact: dict[str, int] = {}
    for index, fact in enumerate(scenario.knowledge.prior):
        loc = ("knowledge", "prior", index)
        problems += _book_problem(scenario, (*loc, "book"), fact.book)
        problems += _place_problem(scenario, (*loc, "place"), fact.place)
        if fact.book in first_fact:
            problems.append(
                Problem(
                    (*loc, "book"),
                    f"{fact.book} already has a prior fact (knowledge.prior"
                    f"[{first_fact[fact.book]}]); expected at most one, a book is in one place",
                )
            )
        else:
            first_fact[fact.book] = index
    return problems


def _check_readers(scenario: Scenario) -> list[Problem]:
    problems: list[Problem] = []
    for index, event in enumerate(scenario.readers.events):
        loc = ("readers", "events", index)
        problems += _book_problem(scenario, (*loc, "book"), event.book)
        problems += _place_problem(scenario, (*loc, "from"), event.from_place)
        problems += _place_problem(scenario, (*loc, "to"), event.to_place)
        if event.from_place == event.to_place:
            problems.append(
                Problem(
                    (*loc, "to"),
                    f"expected a place other than 'from', got {event.to_place!r} for both",
                )
            )
    for index, place in enumerate(scenario.readers.stochastic.places):
        problems += _place_problem(scenario, ("readers", "stochastic", "places", index), place)
    return problems


def _check_tasks(scenario: Scenario) -> list[Problem]:
    problems: list[Problem] = []
    tables = scenario.tables()
    first_task: dict[str, int] = {}
    for index, task in enumerate(scenario.tasks):
        loc = ("tasks", index)
        problems += _book_problem(scenario, (*loc, "book"), task.book)
        if task.book in first_task:
            problems.append(
                Problem(
                    (*loc, "book"),
                    f"{task.book} already has a task (tasks[{first_task[task.book]}]); "
                    "expected one task per book",
                )
            )
        else:
            first_task[task.book] = index
        if task.to not in _places(scenario):
            problems += _place_problem(scenario, (*loc, "to"), task.to)
        elif task.to not in tables:
            problems.append(
                Problem(
                    (*loc, "to"),
                    f"{task.to} is a shelf; expected a table as a delivery destination "
                    f"(one of: {', '.join(tables)})",
                )
            )
    return problems


def _check_search_order(scenario: Scenario) -> list[Problem]:
    problems: list[Problem] = []
    first_at: dict[str, int] = {}
    for index, place in enumerate(scenario.search_order):
        loc = ("search_order", index)
        problems += _place_problem(scenario, loc, place)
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


def _check_timing(scenario: Scenario) -> list[Problem]:
    """A nominal duration above its behavior's limit would make every such behavior overrun."""
    durations = scenario.durations
    limits = scenario.limits
    pairs = (
        ("fetch_s", durations.fetch_s, "fetch_s", limits.fetch_s, "a fetch"),
        ("place_s", durations.place_s, "place_s", limits.place_s, "a place"),
        ("scan_s", durations.scan_s, "verify_s", limits.verify_s, "the scan of a verify"),
    )
    problems: list[Problem] = []
    for duration_key, duration_s, limit_key, limit_s, what in pairs:
        if limit_s is not None and duration_s > limit_s:
            problems.append(
                Problem(
                    ("durations", duration_key),
                    f"{what} takes {duration_s:g} s; expected at most limits.{limit_key} = "
                    f"{limit_s:g} s, or every one would overrun its maximum execution time",
                )
            )
    return problems


def _check_capacity(scenario: Scenario) -> list[Problem]:
    """No place starts overfull, and every destination has room for what is delivered to it."""
    capacity = {f.name: f.capacity for f in scenario.world.furniture}
    problems: list[Problem] = []
    lying: dict[str, list[str]] = {}
    for index, book in enumerate(scenario.books):
        if book.place not in capacity:
            continue  # reported as an unknown place
        here = lying.setdefault(book.place, [])
        here.append(book.name)
        if len(here) == capacity[book.place] + 1:
            problems.append(
                Problem(
                    ("books", index, "place"),
                    f"{book.place} has {capacity[book.place]} slot(s) and {book.name} would be "
                    f"book {len(here)} on it; expected at most {capacity[book.place]} books there "
                    "(or more `slots`)",
                )
            )
    moved = {task.book for task in scenario.tasks}
    incoming: dict[str, int] = {}
    for index, task in enumerate(scenario.tasks):
        if task.to not in capacity:
            continue
        incoming[task.to] = incoming.get(task.to, 0) + 1
        staying = [b for b in lying.get(task.to, []) if b not in moved]
        if incoming[task.to] + len(staying) == capacity[task.to] + 1:
            already = f" besides {len(staying)} book(s) already there" if staying else ""
            problems.append(
                Problem(
                    ("tasks", index, "to"),
                    f"{task.to} has {capacity[task.to]} slot(s): {incoming[task.to]} deliveries"
                    f"{already} do not fit; expected at most {capacity[task.to] - len(staying)} "
                    "deliveries there (or more `slots`)",
                )
            )
    return problems
