"""Schema errors read as `file:line: field.path: what was expected`, never as pydantic's text."""

from __future__ import annotations

import copy
import re

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.core.errors import ScenarioError
from activeobs.scenario import load_scenario, parse_scenario
from activeobs.scenario.yaml_io import read_yaml


def _error(variant) -> ScenarioError:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    for problem in caught.value.problems:
        assert "pydantic" not in problem
        assert "Input should" not in problem
        assert "\n" not in problem
    return caught.value


def test_negative_duration(make_variant) -> None:
    variant = make_variant(("  verify: 8.0", "  verify: -8.0"))
    problem = variant.problem(_error(variant), variant.line_of("verify:"), "durations_s.verify")
    assert problem.endswith("expected a number >= 0, got -8")


def test_negative_limit_that_may_be_null(make_variant) -> None:
    variant = make_variant(("durations_s:\n", "limits_s:\n  fetch: -5\ndurations_s:\n"))
    problem = variant.problem(_error(variant), variant.line_of("fetch: -5"), "limits_s.fetch")
    assert problem.endswith("expected a number >= 0, got -5")


def test_zero_size_must_be_positive(make_variant) -> None:
    variant = make_variant(("size_m: [1.0, 0.6]", "size_m: [0.0, 0.6]"))
    error = _error(variant)
    problem = variant.problem(error, variant.line_of("[0.0, 0.6]"), "world.places[2].size_m[0]")
    assert problem.endswith("expected a number > 0, got 0")


def test_unknown_key_lists_expected_keys_and_suggests(make_variant) -> None:
    variant = make_variant(("movers:\n", "simulation:\n  jiter_fraction: 0.1\nmovers:\n"))
    problem = variant.problem(
        _error(variant), variant.line_of("jiter_fraction"), "simulation.jiter_fraction"
    )
    assert problem.endswith(
        "unknown key 'jiter_fraction' (expected one of: jitter_fraction, absent_attempt_s); "
        "did you mean 'jitter_fraction'?"
    )


def test_unknown_key_without_a_close_match(make_variant) -> None:
    variant = make_variant(("seed: 3", "seed: 3\nzzz: 1"))
    problem = variant.problem(_error(variant), variant.line_of("zzz"), "zzz")
    assert (
        "unknown key 'zzz' (expected one of: schema_version, name, description, seed, domain, "
        "simulator, planner, world" in problem
    )
    assert "did you mean" not in problem


def test_version_1_section_name_suggests_its_successor(make_variant) -> None:
    variant = make_variant(("movers:\n", "readers:\n  spare_delivered: true\nmovers:\n"))
    problem = variant.problem(_error(variant), variant.line_of("readers:"), "readers")
    assert problem.endswith("; version 1's 'readers' is 'movers' in version 2")


def test_unknown_key_uses_the_file_spelling_of_aliases(make_variant) -> None:
    variant = make_variant(("      from: shelf_b", "      frm: shelf_b"))
    problem = variant.problem(_error(variant), variant.line_of("frm:"), "movers.events[0].frm")
    assert "(expected one of: t_s, object, from, to); did you mean 'from'?" in problem


def test_missing_required_key_points_at_its_mapping(make_variant) -> None:
    variant = make_variant(("    marker_id: 2\n", ""))
    problem = variant.problem(
        _error(variant), variant.line_of("- name: book_b"), "objects[1].marker_id"
    )
    assert problem.endswith("required key 'marker_id' is missing")


def test_point_with_one_coordinate(make_variant) -> None:
    variant = make_variant(("center: [4.5, 1.0]", "center: [4.5]"))
    problem = variant.problem(_error(variant), variant.line_of("[4.5]"), "world.places[2].center")
    assert problem.endswith("expected 2 items, got a list")


def test_enum_suggests_the_close_value(make_variant) -> None:
    variant = make_variant(("      surface: face", "      surface: fase"))
    problem = variant.problem(
        _error(variant), variant.line_of("fase"), "world.place_types.shelf.surface"
    )
    assert problem.endswith("expected one of: face, top, got 'fase'; did you mean 'face'?")


def test_bad_name(make_variant) -> None:
    variant = make_variant(("- name: book_b", "- name: book b"))
    problem = variant.problem(_error(variant), variant.line_of("book b"), "objects[1].name")
    assert problem.endswith(
        "expected a name (a letter, then letters, digits, '_' or '-'), got 'book b'"
    )


def test_name_too_long(make_variant) -> None:
    long_name = "book_" + "b" * 60
    variant = make_variant(("- name: book_b", f"- name: {long_name}"))
    problem = variant.problem(_error(variant), variant.line_of(long_name), "objects[1].name")
    assert "expected at most 64 characters, got 'book_bbb" in problem


def test_yaml_11_boolean_word_is_not_a_boolean(make_variant) -> None:
    # Under YAML 1.1 `yes` would silently be accepted as true.
    variant = make_variant(("      face: north", "      face: north\n      occludes: yes"))
    problem = variant.problem(
        _error(variant), variant.line_of("occludes: yes"), "world.places[2].occludes"
    )
    assert problem.endswith("expected true or false, got 'yes'")


def test_section_of_the_wrong_type(make_variant) -> None:
    variant = make_variant(("robot:\n  radius_m: 0.3\n", "robot: 0.3\nrobot_:\n  radius_m: 0.3\n"))
    problem = variant.problem(_error(variant), variant.line_of("robot: 0.3"), "robot")
    assert problem.endswith(
        "expected a mapping with keys: radius_m, linear_speed_mps, angular_speed_radps, "
        "standoff_m, carry_capacity, start, got 0.3"
    )


@pytest.mark.parametrize(
    ("seed", "shown"),
    [("3.5", "3.5"), ("3.0", "3.0")],  # 3.0 is a float: shown as written, not as "3"
)
def test_whole_number_expected(make_variant, seed: str, shown: str) -> None:
    variant = make_variant(("seed: 3", f"seed: {seed}"))
    problem = variant.problem(_error(variant), 3, "seed")
    assert problem.endswith(f"expected a whole number, got {shown}")


# -- strict numbers: what a lax reader would turn into a number is refused -----------------------


@pytest.mark.parametrize(
    ("old", "new", "field", "message"),
    [
        (
            "    width_m: 6.0",
            '    width_m: "6.0"',
            "world.room.width_m",
            "expected a number, got '6.0' (a quoted number is text: write it without quotes)",
        ),
        (
            "    marker_id: 2",
            '    marker_id: "2"',
            "objects[1].marker_id",
            "expected a whole number, got '2' (a quoted number is text: write it without quotes)",
        ),
        (
            "  verify: 8.0",
            '  verify: "8"',
            "durations_s.verify",
            "expected a number, got '8' (a quoted number is text: write it without quotes)",
        ),
        ("  radius_m: 0.3", "  radius_m: true", "robot.radius_m", "expected a number, got true"),
        (
            "    marker_id: 2",
            "    marker_id: false",
            "objects[1].marker_id",
            "expected a whole number, got false",
        ),
        (
            "      confidence: 0.9",
            "      confidence: .nan",
            "knowledge.prior[0].confidence",
            "expected a finite number, got .nan",
        ),
        (
            "    height_m: 4.0",
            "    height_m: .inf",
            "world.room.height_m",
            "expected a finite number, got .inf",
        ),
        (
            "    on: 300.0",
            "    on: -.inf",
            "knowledge.half_life_s.on",
            "expected a finite number, got -.inf",
        ),
    ],
)
def test_numbers_are_strict(make_variant, old: str, new: str, field: str, message: str) -> None:
    variant = make_variant((old, new))
    problem = variant.problem(_error(variant), variant.line_of(new), field)
    assert problem.endswith(message)


def test_a_quoted_word_is_not_taken_for_a_number(make_variant) -> None:
    variant = make_variant(("    width_m: 6.0", '    width_m: "six"'))
    problem = variant.problem(_error(variant), variant.line_of("six"), "world.room.width_m")
    assert problem.endswith("expected a number, got 'six'")


# -- facts ----------------------------------------------------------------------------------------


def test_unquoted_fact_in_flow_style_is_cut_at_its_comma(make_variant) -> None:
    # YAML reads [on(book_a, table_a)] as the two strings "on(book_a" and "table_a)".
    variant = make_variant(("tasks:\n  - on(book_a, table_a)\n", "tasks: [on(book_a, table_a)]\n"))
    error = _error(variant)
    line = variant.line_of("tasks: [")
    hint = (
        '; inside [...] or {...} a comma ends a plain value: quote the fact, "on(book_1, shelf_1)"'
    )
    assert variant.problem(error, line, "tasks[0]").endswith(
        f"expected a fact such as on(book_1, shelf_1), got 'on(book_a'{hint}"
    )
    assert variant.problem(error, line, "tasks[1]").endswith(
        f"expected a fact such as on(book_1, shelf_1), got 'table_a)'{hint}"
    )


def test_quoted_fact_in_flow_style_loads(make_variant) -> None:
    variant = make_variant(
        ("tasks:\n  - on(book_a, table_a)\n", 'tasks: ["on(book_a, table_a)"]\n')
    )
    assert load_scenario(variant.path).tasks == ("on(book_a, table_a)",)


@pytest.mark.parametrize("text", ["book_a to table_a", "on(book_a, (table_a))", "x"])
def test_text_that_is_no_fact(make_variant, text: str) -> None:
    variant = make_variant(("  - on(book_a, table_a)", f"  - {text}"))
    problem = variant.problem(_error(variant), variant.line_of(f"  - {text}"), "tasks[0]")
    assert problem.endswith(f"expected a fact such as on(book_1, shelf_1), got {text!r}")


# Every mapping of the tiny scenario, with its display path.
_MAPPINGS: list[tuple[tuple[str | int, ...], str]] = [
    ((), ""),
    (("world",), "world."),
    (("world", "room"), "world.room."),
    (("world", "place_types", "shelf"), "world.place_types.shelf."),
    (("world", "places", 1), "world.places[1]."),
    (("robot",), "robot."),
    (("robot", "start"), "robot.start."),
    (("objects", 0), "objects[0]."),
    (("knowledge",), "knowledge."),
    (("knowledge", "prior", 0), "knowledge.prior[0]."),
    (("movers",), "movers."),
    (("movers", "events", 0), "movers.events[0]."),
]


@settings(max_examples=60, deadline=None)
@given(
    where=st.sampled_from(_MAPPINGS),
    key=st.text(alphabet="abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=10).map(
        lambda s: "x" + s
    ),
)
def test_any_unknown_key_is_named_with_its_path(
    tiny_yaml: str, where: tuple[tuple[str | int, ...], str], key: str
) -> None:
    loc, shown = where
    data = copy.deepcopy(read_yaml(tiny_yaml, "tiny.yaml").data)
    mapping = data
    for part in loc:
        mapping = mapping[part]  # type: ignore[index]
    valid_keys = list(mapping)  # type: ignore[call-overload]
    mapping[key] = 1  # type: ignore[index]
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(yaml.safe_dump(data, sort_keys=False), "gen.yaml")
    (problem,) = caught.value.problems
    assert re.match(rf"^gen\.yaml:\d+: {re.escape(shown + key)}: unknown key {key!r} ", problem)
    listed = problem.split("(expected one of: ")[1].split(")")[0].split(", ")
    assert set(valid_keys) <= set(listed)
    assert key not in listed
