"""Semantic checks: names that refer to nothing, duplicates, facts, tasks, search order, timing,
and everything checked against the scenario's domain (here the library).

Each test breaks the tiny scenario in one way and checks the one-line problem: file, line, field
path and what was expected.
"""

from __future__ import annotations

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.scenario import Scenario, check_scenario, load_scenario

PLACES = "shelf_a, shelf_b, table_a"
LIBRARY_TYPES = "location, book, furniture, shelf, table"
BEHAVIORS = "goto_shelf, goto_table, fetch, place, search, verify"


def _error(variant) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    return caught.value


def _nth_line(text: str, line: str, n: int) -> int:
    """1-based number of the n-th (from 1) line equal to `line`."""
    hits = [i for i, x in enumerate(text.splitlines(), start=1) if x == line]
    return hits[n - 1]


# -- names that refer to nothing ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "needle", "field"),
    [
        (
            "marker_id: 2\n    at: shelf_b",
            "marker_id: 2\n    at: shelf_bb",
            "at: shelf_bb",
            "objects[1].at",
        ),
        ("      from: shelf_b", "      from: shelf_bb", "from: shelf_bb", "movers.events[0].from"),
        ("      to: shelf_a", "      to: shelf_bb", "to: shelf_bb", "movers.events[0].to"),
        (
            "search_order: [shelf_b, shelf_a]",
            "search_order: [shelf_bb, shelf_a]",
            "search_order",
            "search_order[0]",
        ),
        (
            "movers:\n",
            "movers:\n  stochastic:\n    places: [shelf_a, shelf_bb]\n",
            "places: [shelf_a, shelf_bb]",
            "movers.stochastic.places[1]",
        ),
    ],
)
def test_unknown_place_anywhere(make_variant, old: str, new: str, needle: str, field: str) -> None:
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of(needle), field)
    assert problem.endswith(
        f"unknown place 'shelf_bb' (expected one of: {PLACES}); did you mean 'shelf_b'?"
    )


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("on(book_a, shelf_a)", "on(book_a, shelf_bb)", "knowledge.prior[0].fact"),
        ("on(book_a, table_a)", "on(book_a, shelf_bb)", "tasks[0]"),
    ],
)
def test_unknown_place_in_a_fact_lists_the_names_of_its_type(
    make_variant, old: str, new: str, field: str
) -> None:
    # on(?b - book, ?p - furniture): the shelves and tables, not the books or the constant here.
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of(new), field)
    assert problem.endswith(
        f"unknown furniture 'shelf_bb' (expected one of: {PLACES}); did you mean 'shelf_b'?"
    )


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("on(book_a, table_a)", "on(book_aa, table_a)", "tasks[0]"),
        ("on(book_a, shelf_a)", "on(book_aa, shelf_a)", "knowledge.prior[0].fact"),
    ],
)
def test_unknown_object_in_a_fact(make_variant, old: str, new: str, field: str) -> None:
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of(new), field)
    assert problem.endswith(
        "unknown book 'book_aa' (expected one of: book_a, book_b); did you mean 'book_a'?"
    )


@pytest.mark.parametrize(
    ("old", "new", "needle", "field"),
    [
        (
            "      object: book_b",
            "      object: book_aa",
            "object: book_aa",
            "movers.events[0].object",
        ),
        (
            "movers:\n",
            "movers:\n  stochastic:\n    objects: [book_aa]\n",
            "objects: [book_aa]",
            "movers.stochastic.objects[0]",
        ),
    ],
)
def test_unknown_object_moved(make_variant, old: str, new: str, needle: str, field: str) -> None:
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of(needle), field)
    assert problem.endswith(
        "unknown object 'book_aa' (expected one of: book_a, book_b); did you mean 'book_a'?"
    )


# -- facts against the domain ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("on(book_a, shelf_a)", "onn(book_a, shelf_a)", "knowledge.prior[0].fact"),
        ("on(book_a, table_a)", "onn(book_a, table_a)", "tasks[0]"),
    ],
)
def test_fact_with_an_unknown_predicate(make_variant, old: str, new: str, field: str) -> None:
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of(new), field)
    assert problem.endswith(
        "unknown predicate 'onn' (expected one of: robot-at, on, holding, hand-empty); "
        "did you mean 'on'?"
    )


def test_prior_fact_on_a_predicate_that_is_not_observable(make_variant) -> None:
    # The camera sees where a book is, not what the robot holds.
    variant = make_variant(("on(book_a, shelf_a)", "holding(book_a)"))
    problem = variant.problem(
        _error(variant), variant.line_of("holding(book_a)"), "knowledge.prior[0].fact"
    )
    assert problem.endswith("holding is not observable in the library domain; expected one of: on")


def test_task_with_the_wrong_arity(make_variant) -> None:
    variant = make_variant(("on(book_a, table_a)", "on(book_a)"))
    problem = variant.problem(_error(variant), variant.line_of("on(book_a)"), "tasks[0]")
    assert problem.endswith("on takes 2 argument(s) (?b - book, ?p - furniture), got 1")


@pytest.mark.parametrize(
    ("fact", "message"),
    [
        ("on(table_a, table_a)", "table_a is a table; on expects a book for ?b"),
        # `here` is the library's constant for "the robot is at no place": a location.
        ("on(book_a, here)", "here is a location; on expects a furniture for ?p"),
    ],
)
def test_task_with_a_wrong_typed_argument(make_variant, fact: str, message: str) -> None:
    variant = make_variant(("on(book_a, table_a)", fact))
    problem = variant.problem(_error(variant), variant.line_of(fact), "tasks[0]")
    assert problem.endswith(message)


def test_task_about_no_object(make_variant) -> None:
    variant = make_variant(("on(book_a, table_a)", "hand-empty()"))
    problem = variant.problem(_error(variant), variant.line_of("hand-empty()"), "tasks[0]")
    assert problem.endswith("hand-empty() is about no object; expected a goal about an object")


def test_task_no_action_can_achieve(make_variant) -> None:
    # on() accepts any furniture, but the only action that puts a book down takes a table.
    variant = make_variant(("on(book_a, table_a)", "on(book_a, shelf_b)"))
    problem = variant.problem(_error(variant), variant.line_of("on(book_a, shelf_b)"), "tasks[0]")
    assert problem.endswith(
        "no action of the library domain makes on(book_a, shelf_b) true: place makes "
        "on(?b - book, ?t - table); expected arguments of those types"
    )


def test_task_an_action_achieves_though_no_object_moves(tiny_scenario: Scenario) -> None:
    # holding(book_a) is the effect of fetch: a goal the planner can reach.
    scenario = tiny_scenario.model_copy(update={"tasks": ("holding(book_a)",)})
    assert check_scenario(scenario) == []


def test_two_tasks_for_one_object(make_variant) -> None:
    variant = make_variant(
        ("  - on(book_a, table_a)\n", "  - on(book_a, table_a)\n  - on(book_a,table_a)\n")
    )
    problem = variant.problem(_error(variant), variant.line_of("on(book_a,table_a)"), "tasks[1]")
    assert problem.endswith("book_a already has a task (tasks[0]); expected one task per object")


def test_two_prior_facts_for_one_object(make_variant) -> None:
    variant = make_variant(
        ("      confidence: 0.9\n", '      confidence: 0.9\n    - {fact: "on(book_a, shelf_b)"}\n')
    )
    error = _error(variant)
    line = variant.line_of("on(book_a, shelf_b)")
    problem = variant.problem(error, line, "knowledge.prior[1].fact")
    assert "book_a already has a prior fact (knowledge.prior[0]); expected at most one" in problem


def test_half_life_of_a_predicate_that_is_not_observable(make_variant) -> None:
    variant = make_variant(("    on: 300.0", "    holding: 300.0"))
    problem = variant.problem(
        _error(variant), variant.line_of("holding: 300.0"), "knowledge.half_life_s.holding"
    )
    assert problem.endswith("unknown observable predicate 'holding' (expected one of: on)")


# -- types of places and objects -----------------------------------------------------------------


def test_place_type_the_domain_does_not_have(make_variant) -> None:
    variant = make_variant(("      type: table", "      type: tabel"))
    problem = variant.problem(
        _error(variant), variant.line_of("type: tabel"), "world.places[2].type"
    )
    assert problem.endswith(
        f"unknown type of the library domain 'tabel' (expected one of: {LIBRARY_TYPES}); "
        "did you mean 'table'?"
    )


def test_place_types_key_the_domain_does_not_have(make_variant) -> None:
    variant = make_variant(("    shelf:\n      slots: 5", "    shelve:\n      slots: 5"))
    problem = variant.problem(
        _error(variant), variant.line_of("    shelve:"), "world.place_types.shelve"
    )
    assert problem.endswith(
        f"unknown type of the library domain 'shelve' (expected one of: {LIBRARY_TYPES}); "
        "did you mean 'shelf'?"
    )


def test_place_of_a_type_the_robot_cannot_be_at(make_variant) -> None:
    variant = make_variant(("      type: table", "      type: book"))
    problem = variant.problem(
        _error(variant), variant.line_of("      type: book"), "world.places[2].type"
    )
    assert problem.endswith(
        "book is not a place type of the library domain (robot-at takes a location); "
        "expected one of: location, furniture, shelf, table"
    )


def test_object_of_a_type_the_domain_does_not_have(make_variant) -> None:
    variant = make_variant(("    type: book\n    marker_id: 2", "    type: bok\n    marker_id: 2"))
    problem = variant.problem(_error(variant), variant.line_of("type: bok"), "objects[1].type")
    assert problem.endswith(
        f"unknown type of the library domain 'bok' (expected one of: {LIBRARY_TYPES}); "
        "did you mean 'book'?"
    )


def test_object_whose_type_no_observable_locates(make_variant) -> None:
    # A shelf is a type of the domain, but on() is about books: nothing would say where it is.
    variant = make_variant(
        ("    type: book\n    marker_id: 2", "    type: shelf\n    marker_id: 2")
    )
    problem = variant.problem(
        _error(variant), variant.line_of("    type: shelf"), "objects[1].type"
    )
    assert problem.endswith(
        "no observable predicate locates a shelf; expected a type one of these is about: on (book)"
    )


_SPOT = "    - {name: spot, type: location, center: [3.0, 0.5], size_m: [0.4, 0.4], face: north}\n"


def test_object_at_a_place_that_cannot_hold_it(make_variant) -> None:
    # A location is where the robot can stand, but on() needs furniture.
    variant = make_variant(
        ("robot:\n", _SPOT + "robot:\n"),
        ("marker_id: 2\n    at: shelf_b", "marker_id: 2\n    at: spot"),
        ("    y_m: 1.5", "    y_m: 2.0"),  # the start clear of the spot
    )
    problem = variant.problem(_error(variant), variant.line_of("at: spot"), "objects[1].at")
    assert problem.endswith(
        "book_b is a book and cannot be at spot (a location) in the library domain; expected a "
        f"place that can hold it (one of: {PLACES})"
    )


def test_mover_event_to_a_place_that_cannot_hold_the_object(make_variant) -> None:
    variant = make_variant(
        ("robot:\n", _SPOT + "robot:\n"),
        ("      to: shelf_a", "      to: spot"),
        ("    y_m: 1.5", "    y_m: 2.0"),
    )
    problem = variant.problem(_error(variant), variant.line_of("to: spot"), "movers.events[0].to")
    assert problem.endswith(
        "book_b is a book and cannot be at spot (a location) in the library domain; expected a "
        f"place that can hold it (one of: {PLACES})"
    )


# -- capacity -------------------------------------------------------------------------------------


def test_an_overfull_place_is_an_error(make_variant) -> None:
    # The shelf type's default, 1 slot, applies to shelf_a, which has no slots of its own.
    variant = make_variant(
        ("      slots: 5", "      slots: 1"),
        ("marker_id: 2\n    at: shelf_b", "marker_id: 2\n    at: shelf_a"),
    )
    line = _nth_line(variant.text, "    at: shelf_a", 2)
    problem = variant.problem(_error(variant), line, "objects[1].at")
    assert problem.endswith(
        "shelf_a has 1 slot(s) and book_b would be object 2 there; expected at most 1 "
        "(or more `slots`)"
    )


def test_a_place_s_own_slots_override_its_type(make_variant) -> None:
    variant = make_variant(
        ("      slots: 5", "      slots: 1"),
        (
            "      type: shelf\n      center: [0.2",
            "      type: shelf\n      slots: 2\n      center: [0.2",
        ),
        ("marker_id: 2\n    at: shelf_b", "marker_id: 2\n    at: shelf_a"),
    )
    scenario = load_scenario(variant.path)
    assert [scenario.world.slots_of(p) for p in scenario.world.places] == [2, 1, 3]


def test_more_deliveries_than_slots_is_an_error(make_variant) -> None:
    variant = make_variant(
        ("      type: table\n", "      type: table\n      slots: 1\n"),
        ("  - on(book_a, table_a)\n", "  - on(book_a, table_a)\n  - on(book_b, table_a)\n"),
    )
    problem = variant.problem(_error(variant), variant.line_of("on(book_b, table_a)"), "tasks[1]")
    assert problem.endswith(
        "table_a has 1 slot(s): 2 deliveries do not fit; expected at most 1 deliveries there "
        "(or more `slots`)"
    )


def test_a_delivery_where_an_object_stays_is_an_error(make_variant) -> None:
    # book_b lies on table_a and has no task, so it stays: the one slot is taken.
    variant = make_variant(
        ("      type: table\n", "      type: table\n      slots: 1\n"),
        ("marker_id: 2\n    at: shelf_b", "marker_id: 2\n    at: table_a"),
        ("      from: shelf_b", "      from: table_a"),
    )
    problem = variant.problem(_error(variant), variant.line_of("on(book_a, table_a)"), "tasks[0]")
    assert problem.endswith(
        "table_a has 1 slot(s): 1 deliveries besides 1 object(s) already there do not fit; "
        "expected at most 0 deliveries there (or more `slots`)"
    )


# -- search order, names --------------------------------------------------------------------------


def test_search_order_names_an_unknown_place(make_variant) -> None:
    variant = make_variant(("search_order: [shelf_b, shelf_a]", "search_order: [shelf_x, shelf_a]"))
    problem = variant.problem(_error(variant), variant.line_of("search_order"), "search_order[0]")
    assert "shelf_x" in problem and "shelf_a" in problem


def test_search_order_repeats_a_place(make_variant) -> None:
    variant = make_variant(
        ("search_order: [shelf_b, shelf_a]", "search_order: [shelf_b, shelf_a, shelf_b]")
    )
    problem = variant.problem(_error(variant), variant.line_of("search_order"), "search_order[2]")
    assert problem.endswith(
        "shelf_b appears twice (first at search_order[0]); expected each place once"
    )


def test_duplicate_place_name(make_variant) -> None:
    variant = make_variant(("- name: shelf_b", "- name: shelf_a"))
    second = _nth_line(variant.text, "    - name: shelf_a", 2)
    problem = variant.problem(_error(variant), second, "world.places[1].name")
    assert problem.endswith("duplicate place name 'shelf_a' (first at world.places[0].name)")


def test_duplicate_object_name_and_marker_id(make_variant) -> None:
    variant = make_variant(
        (
            "  - name: book_b\n    type: book\n    marker_id: 2",
            "  - name: book_a\n    type: book\n    marker_id: 1",
        )
    )
    error = _error(variant)
    name_line = _nth_line(variant.text, "  - name: book_a", 2)
    assert variant.problem(error, name_line, "objects[1].name").endswith(
        "duplicate object name 'book_a' (first at objects[0].name)"
    )
    assert variant.problem(error, name_line + 2, "objects[1].marker_id").endswith(
        "duplicate marker id 1 (first at objects[0].marker_id)"
    )


def test_object_named_like_a_place(make_variant) -> None:
    variant = make_variant(
        ("  - name: book_b", "  - name: table_a"),
        ("      object: book_b", "      object: book_a"),
    )
    problem = variant.problem(
        _error(variant), variant.line_of("  - name: table_a"), "objects[1].name"
    )
    assert problem.endswith("object name 'table_a' is also a place name; expected distinct names")


def test_names_of_the_planner_s_stand_ins_are_reserved(make_variant) -> None:
    variant = make_variant(
        (
            "knowledge:\n",
            "  - {name: unknown-of-c, type: book, marker_id: 3, at: table_a}\nknowledge:\n",
        )
    )
    problem = variant.problem(_error(variant), variant.line_of("unknown-of-c"), "objects[2].name")
    assert problem.endswith("names starting 'unknown-of-' are reserved")


def test_a_hyphenated_name_is_a_name(make_variant) -> None:
    variant = make_variant(
        ("knowledge:\n", "  - {name: book-c, type: book, marker_id: 3, at: table_a}\nknowledge:\n")
    )
    assert load_scenario(variant.path).object_named("book-c").at == "table_a"


def test_mover_event_that_moves_nothing(make_variant) -> None:
    variant = make_variant(("      to: shelf_a", "      to: shelf_b"))
    problem = variant.problem(
        _error(variant), variant.line_of("      to: shelf_b"), "movers.events[0].to"
    )
    assert problem.endswith("expected a place other than 'from', got 'shelf_b' for both")


# -- domain and simulator -------------------------------------------------------------------------


def test_unknown_domain_and_the_checks_that_need_none_still_run(make_variant) -> None:
    variant = make_variant(
        ("domain: library", "domain: libary"),
        ("    y_m: 1.5", "    y_m: -1.0"),
    )
    error = _error(variant)
    problem = variant.problem(error, variant.line_of("domain: libary"), "domain")
    assert "unknown domain 'libary'" in problem
    assert problem.endswith("did you mean 'library'?")
    assert variant.problem(error, variant.line_of("  start:"), "robot.start").endswith(
        "the start pose (3.00, -1.00) is outside the room (x 0..6 m, y 0..4 m)"
    )


def test_unknown_simulator(make_variant) -> None:
    variant = make_variant(("simulator: world", "simulator: wrld"))
    problem = variant.problem(_error(variant), variant.line_of("simulator: wrld"), "simulator")
    assert problem.endswith(
        "unknown simulator 'wrld' (expected one of: world); did you mean 'world'?"
    )


# -- behaviors ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ("  verify: 8.0", "  verifi: 8.0", "durations_s.verifi"),
        ("durations_s:\n", "limits_s:\n  verifi: 8.0\ndurations_s:\n", "limits_s.verifi"),
    ],
)
def test_behavior_the_domain_does_not_have(make_variant, old: str, new: str, field: str) -> None:
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of("verifi: 8.0"), field)
    assert problem.endswith(
        f"unknown behavior of the library domain 'verifi' (expected one of: {BEHAVIORS}); "
        "did you mean 'verify'?"
    )


def test_duration_of_a_travel_behavior(make_variant) -> None:
    variant = make_variant(("  verify: 8.0", "  verify: 8.0\n  goto_shelf: 10.0"))
    problem = variant.problem(
        _error(variant), variant.line_of("goto_shelf: 10.0"), "durations_s.goto_shelf"
    )
    assert problem.endswith("goto_shelf takes the travel time of its trip; expected no duration")


def test_a_travel_behavior_may_have_a_limit(make_variant) -> None:
    variant = make_variant(("durations_s:\n", "limits_s:\n  goto_shelf: 90.0\ndurations_s:\n"))
    assert load_scenario(variant.path).limits_s == {"goto_shelf": 90.0}


def test_duration_longer_than_its_limit(make_variant) -> None:
    variant = make_variant(("  verify: 8.0", "  verify: 20.0"))
    problem = variant.problem(
        _error(variant), variant.line_of("verify: 20.0"), "durations_s.verify"
    )
    assert problem.endswith(
        "verify takes 20 s; expected at most its limit 15 s, "
        "or every one would overrun its maximum execution time"
    )


def test_limit_shorter_than_the_domain_s_duration(make_variant) -> None:
    # The library's fetch takes 25 s unless the scenario says otherwise.
    variant = make_variant(("durations_s:\n", "limits_s:\n  fetch: 10.0\ndurations_s:\n"))
    problem = variant.problem(_error(variant), variant.line_of("fetch: 10.0"), "limits_s.fetch")
    assert problem.endswith(
        "fetch takes 25 s; expected at most its limit 10 s, "
        "or every one would overrun its maximum execution time"
    )


def test_null_limit_is_unbounded(make_variant) -> None:
    variant = make_variant(
        ("durations_s:\n  verify: 8.0", "limits_s: {verify: null}\ndurations_s:\n  verify: 80.0")
    )
    scenario = load_scenario(variant.path)
    assert scenario.durations_s == {"verify": 80.0}
    assert scenario.limits_s == {"verify": None}


# -- all together ---------------------------------------------------------------------------------


def test_all_problems_are_collected_in_file_order(make_variant) -> None:
    variant = make_variant(
        ("marker_id: 2\n    at: shelf_b", "marker_id: 2\n    at: shelf_q"),
        ("on(book_a, table_a)", "on(book_a, table_q)"),
        ("search_order: [shelf_b, shelf_a]", "search_order: [shelf_b, shelf_b]"),
    )
    error = _error(variant)
    assert [p.split(": ")[1] for p in error.problems] == [
        "objects[1].at",
        "tasks[0]",
        "search_order[1]",
    ]
    assert [int(p.split(":")[1]) for p in error.problems] == sorted(
        int(p.split(":")[1]) for p in error.problems
    )


@pytest.mark.parametrize(
    ("version", "message"),
    [
        (3, "unsupported schema version 3; this activeobs reads version 2"),
        (
            1,
            "unsupported schema version 1; this activeobs reads version 2 (version 1 is the "
            "library-only format: `activeobs migrate OLD NEW` converts it)",
        ),
    ],
)
def test_schema_version_check_on_a_built_scenario(
    tiny_scenario: Scenario, version: int, message: str
) -> None:
    other = tiny_scenario.model_copy(update={"schema_version": version})
    problems = check_scenario(other)
    assert [(p.loc, p.message) for p in problems] == [(("schema_version",), message)]


def test_tiny_scenario_has_no_problems(tiny_scenario: Scenario) -> None:
    assert check_scenario(tiny_scenario) == []
