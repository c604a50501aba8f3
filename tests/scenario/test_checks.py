"""Semantic checks: names that refer to nothing, duplicates, tasks, search order, timing.

Each test breaks the tiny scenario in one way and checks the one-line problem: file, line, field
path and what was expected.
"""

from __future__ import annotations

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.scenario import Scenario, check_scenario, load_scenario

PLACES = "shelf_a, shelf_b, table_a"


def _error(variant) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    return caught.value


@pytest.mark.parametrize(
    ("old", "new", "needle", "field"),
    [
        (
            "marker_id: 2\n    place: shelf_b",
            "marker_id: 2\n    place: shelf_bb",
            "place: shelf_bb",
            "books[1].place",
        ),
        (
            "      place: shelf_a\n      confidence",
            "      place: shelf_bb\n      confidence",
            "place: shelf_bb",
            "knowledge.prior[0].place",
        ),
        ("      from: shelf_b", "      from: shelf_bb", "from: shelf_bb", "readers.events[0].from"),
        ("      to: shelf_a", "      to: shelf_bb", "to: shelf_bb", "readers.events[0].to"),
        ("    to: table_a", "    to: shelf_bb", "to: shelf_bb", "tasks[0].to"),
        (
            "search_order: [shelf_b, shelf_a]",
            "search_order: [shelf_bb, shelf_a]",
            "search_order",
            "search_order[0]",
        ),
        (
            "readers:\n",
            "readers:\n  stochastic:\n    places: [shelf_a, shelf_bb]\n",
            "places: [shelf_a, shelf_bb]",
            "readers.stochastic.places[1]",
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
    ("old", "new", "needle", "field"),
    [
        ("  - book: book_a\n    to", "  - book: book_aa\n    to", "book: book_aa", "tasks[0].book"),
        (
            "    - book: book_a\n      place",
            "    - book: book_aa\n      place",
            "book: book_aa",
            "knowledge.prior[0].book",
        ),
        ("      book: book_b", "      book: book_aa", "book: book_aa", "readers.events[0].book"),
    ],
)
def test_unknown_book(make_variant, old: str, new: str, needle: str, field: str) -> None:
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of(needle), field)
    assert problem.endswith(
        "unknown book 'book_aa' (expected one of: book_a, book_b); did you mean 'book_a'?"
    )


def test_task_destination_must_be_a_table(make_variant) -> None:
    variant = make_variant(("    to: table_a", "    to: shelf_b"))
    problem = variant.problem(_error(variant), variant.line_of("to: shelf_b"), "tasks[0].to")
    assert problem.endswith(
        "shelf_b is a shelf; expected a table as a delivery destination (one of: table_a)"
    )


def test_two_tasks_for_one_book(make_variant) -> None:
    variant = make_variant(
        ("    to: table_a\n", "    to: table_a\n  - {book: book_a, to: table_a}\n")
    )
    problem = variant.problem(_error(variant), variant.line_of("{book: book_a"), "tasks[1].book")
    assert problem.endswith("book_a already has a task (tasks[0]); expected one task per book")


def test_two_prior_facts_for_one_book(make_variant) -> None:
    variant = make_variant(
        ("      confidence: 0.9\n", "      confidence: 0.9\n    - {book: book_a, place: shelf_b}\n")
    )
    error = _error(variant)
    problem = variant.problem(error, variant.line_of("{book: book_a"), "knowledge.prior[1].book")
    assert "book_a already has a prior fact (knowledge.prior[0]); expected at most one" in problem


def test_search_order_names_an_unknown_place(make_variant) -> None:
    variant = make_variant(("search_order: [shelf_b, shelf_a]", "search_order: [shelf_x, shelf_a]"))
    problem = variant.problem(_error(variant), variant.line_of("search_order"), "search_order[0]")
    assert "shelf_x" in problem and "shelf_a" in problem


def _nth_line(text: str, line: str, n: int) -> int:
    """1-based number of the n-th (from 1) line equal to `line`."""
    hits = [i for i, x in enumerate(text.splitlines(), start=1) if x == line]
    return hits[n - 1]


def test_an_overfull_place_is_an_error(make_variant) -> None:
    variant = make_variant(
        (
            "      kind: shelf\n      center: [0.2, 2.0]",
            "      kind: shelf\n      slots: 1\n      center: [0.2, 2.0]",
        ),
        ("marker_id: 2\n    place: shelf_b", "marker_id: 2\n    place: shelf_a"),
    )
    line = _nth_line(variant.text, "    place: shelf_a", 2)
    problem = variant.problem(_error(variant), line, "books[1].place")
    assert problem.endswith(
        "shelf_a has 1 slot(s) and book_b would be book 2 on it; expected at most 1 books there "
        "(or more `slots`)"
    )


def test_more_deliveries_than_slots_is_an_error(make_variant) -> None:
    variant = make_variant(
        ("      kind: table\n", "      kind: table\n      slots: 1\n"),
        ("    to: table_a\n", "    to: table_a\n  - book: book_b\n    to: table_a\n"),
    )
    line = _nth_line(variant.text, "    to: table_a", 2)
    problem = variant.problem(_error(variant), line, "tasks[1].to")
    assert problem.endswith(
        "table_a has 1 slot(s): 2 deliveries do not fit; expected at most 1 deliveries there "
        "(or more `slots`)"
    )


def test_search_order_repeats_a_place(make_variant) -> None:
    variant = make_variant(
        ("search_order: [shelf_b, shelf_a]", "search_order: [shelf_b, shelf_a, shelf_b]")
    )
    problem = variant.problem(_error(variant), variant.line_of("search_order"), "search_order[2]")
    assert problem.endswith(
        "shelf_b appears twice (first at search_order[0]); expected each place once"
    )


def test_duplicate_furniture_name(make_variant) -> None:
    variant = make_variant(("- name: shelf_b", "- name: shelf_a"))
    lines = variant.text.splitlines()
    second = lines.index("    - name: shelf_a", lines.index("    - name: shelf_a") + 1) + 1
    problem = variant.problem(_error(variant), second, "world.furniture[1].name")
    assert problem.endswith("duplicate furniture name 'shelf_a' (first at world.furniture[0].name)")


def test_duplicate_book_name_and_marker_id(make_variant) -> None:
    variant = make_variant(
        ("  - name: book_b\n    marker_id: 2", "  - name: book_a\n    marker_id: 1")
    )
    error = _error(variant)
    lines = variant.text.splitlines()
    name_line = lines.index("  - name: book_a", lines.index("  - name: book_a") + 1) + 1
    assert variant.problem(error, name_line, "books[1].name").endswith(
        "duplicate book name 'book_a' (first at books[0].name)"
    )
    assert variant.problem(error, name_line + 1, "books[1].marker_id").endswith(
        "duplicate marker id 1 (first at books[0].marker_id)"
    )


def test_book_named_like_a_place(make_variant) -> None:
    variant = make_variant(
        ("  - name: book_b", "  - name: table_a"),
        ("      book: book_b", "      book: book_a"),
    )
    problem = variant.problem(
        _error(variant), variant.line_of("  - name: table_a"), "books[1].name"
    )
    assert problem.endswith("book name 'table_a' is also a furniture name; expected distinct names")


def test_reader_event_that_moves_nothing(make_variant) -> None:
    variant = make_variant(("      to: shelf_a", "      to: shelf_b"))
    problem = variant.problem(
        _error(variant), variant.line_of("      to: shelf_b"), "readers.events[0].to"
    )
    assert problem.endswith("expected a place other than 'from', got 'shelf_b' for both")


def test_duration_longer_than_its_limit(make_variant) -> None:
    variant = make_variant(("  scan_s: 8.0", "  scan_s: 20.0"))
    problem = variant.problem(_error(variant), variant.line_of("scan_s"), "durations.scan_s")
    assert problem.endswith(
        "the scan of a verify takes 20 s; expected at most limits.verify_s = 15 s, "
        "or every one would overrun its maximum execution time"
    )


def test_null_limit_is_unbounded(make_variant) -> None:
    variant = make_variant(
        ("durations:\n  scan_s: 8.0", "limits: {verify_s: null}\ndurations:\n  scan_s: 80.0")
    )
    assert load_scenario(variant.path).durations.scan_s == 80.0


def test_all_problems_are_collected_in_file_order(make_variant) -> None:
    variant = make_variant(
        ("marker_id: 2\n    place: shelf_b", "marker_id: 2\n    place: shelf_q"),
        ("    to: table_a", "    to: table_q"),
        ("search_order: [shelf_b, shelf_a]", "search_order: [shelf_b, shelf_b]"),
    )
    error = _error(variant)
    assert [p.split(": ")[1] for p in error.problems] == [
        "books[1].place",
        "tasks[0].to",
        "search_order[1]",
    ]
    assert [int(p.split(":")[1]) for p in error.problems] == sorted(
        int(p.split(":")[1]) for p in error.problems
    )


def test_schema_version_check_on_a_built_scenario(tiny_scenario: Scenario) -> None:
    other = tiny_scenario.model_copy(update={"schema_version": 3})
    problems = check_scenario(other)
    assert [(p.loc, p.message) for p in problems] == [
        (("schema_version",), "unsupported schema version 3; this activeobs reads version 1")
    ]


def test_tiny_scenario_has_no_problems(tiny_scenario: Scenario) -> None:
    assert check_scenario(tiny_scenario) == []
