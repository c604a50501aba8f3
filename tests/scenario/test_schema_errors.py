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
    variant = make_variant(("  scan_s: 8.0", "  scan_s: -8.0"))
    problem = variant.problem(_error(variant), variant.line_of("scan_s"), "durations.scan_s")
    assert problem.endswith("expected a number >= 0, got -8")


def test_negative_limit_that_may_be_null(make_variant) -> None:
    variant = make_variant(("durations:\n", "limits:\n  fetch_s: -5\ndurations:\n"))
    problem = variant.problem(_error(variant), variant.line_of("fetch_s: -5"), "limits.fetch_s")
    assert problem.endswith("expected a number >= 0, got -5")


def test_zero_size_must_be_positive(make_variant) -> None:
    variant = make_variant(("size_m: [1.0, 0.6]", "size_m: [0.0, 0.6]"))
    error = _error(variant)
    problem = variant.problem(error, variant.line_of("[0.0, 0.6]"), "world.furniture[2].size_m[0]")
    assert problem.endswith("expected a number > 0, got 0")


def test_unknown_key_lists_expected_keys_and_suggests(make_variant) -> None:
    variant = make_variant(("  scan_s: 8.0", "  scna_s: 8.0"))
    problem = variant.problem(_error(variant), variant.line_of("scna_s"), "durations.scna_s")
    assert problem.endswith(
        "unknown key 'scna_s' (expected one of: scan_s, fetch_s, fetch_failed_s, place_s, "
        "jitter_fraction); did you mean 'scan_s'?"
    )


def test_unknown_key_without_a_close_match(make_variant) -> None:
    variant = make_variant(("seed: 3", "seed: 3\nzzz: 1"))
    problem = variant.problem(_error(variant), variant.line_of("zzz"), "zzz")
    assert "unknown key 'zzz' (expected one of: schema_version, name, description" in problem
    assert "did you mean" not in problem


def test_unknown_key_uses_the_file_spelling_of_aliases(make_variant) -> None:
    variant = make_variant(("      from: shelf_b", "      frm: shelf_b"))
    problem = variant.problem(_error(variant), variant.line_of("frm:"), "readers.events[0].frm")
    assert "(expected one of: t_s, book, from, to); did you mean 'from'?" in problem


def test_missing_required_key_points_at_its_mapping(make_variant) -> None:
    variant = make_variant(("    marker_id: 2\n", ""))
    problem = variant.problem(
        _error(variant), variant.line_of("- name: book_b"), "books[1].marker_id"
    )
    assert problem.endswith("required key 'marker_id' is missing")


def test_point_with_one_coordinate(make_variant) -> None:
    variant = make_variant(("center: [4.5, 1.0]", "center: [4.5]"))
    problem = variant.problem(
        _error(variant), variant.line_of("[4.5]"), "world.furniture[2].center"
    )
    assert problem.endswith("expected 2 items, got a list")


def test_enum_suggests_the_close_value(make_variant) -> None:
    variant = make_variant(("kind: table", "kind: tabel"))
    problem = variant.problem(_error(variant), variant.line_of("tabel"), "world.furniture[2].kind")
    assert problem.endswith("expected one of: shelf, table, got 'tabel'; did you mean 'table'?")


def test_bad_name(make_variant) -> None:
    variant = make_variant(("- name: book_b", "- name: book b"))
    problem = variant.problem(_error(variant), variant.line_of("book b"), "books[1].name")
    assert problem.endswith("expected a name (a letter, then letters, digits or '_'), got 'book b'")


def test_yaml_11_boolean_word_is_not_a_boolean(make_variant) -> None:
    # Under YAML 1.1 `yes` would silently be accepted as true.
    variant = make_variant(("      face: north", "      face: north\n      occludes: yes"))
    problem = variant.problem(
        _error(variant), variant.line_of("occludes"), "world.furniture[2].occludes"
    )
    assert problem.endswith("expected true or false, got 'yes'")


def test_section_of_the_wrong_type(make_variant) -> None:
    variant = make_variant(("robot:\n  radius_m: 0.3\n", "robot: 0.3\nrobot_:\n  radius_m: 0.3\n"))
    problem = variant.problem(_error(variant), variant.line_of("robot: 0.3"), "robot")
    assert problem.endswith(
        "expected a mapping with keys: radius_m, linear_speed_mps, angular_speed_radps, "
        "standoff_m, start, got 0.3"
    )


def test_whole_number_expected(make_variant) -> None:
    variant = make_variant(("seed: 3", "seed: 3.5"))
    problem = variant.problem(_error(variant), 3, "seed")
    assert problem.endswith("expected a whole number, got 3.5")


# Every mapping of the tiny scenario, with its display path.
_MAPPINGS: list[tuple[tuple[str | int, ...], str]] = [
    ((), ""),
    (("world",), "world."),
    (("world", "room"), "world.room."),
    (("world", "furniture", 1), "world.furniture[1]."),
    (("robot",), "robot."),
    (("robot", "start"), "robot.start."),
    (("durations",), "durations."),
    (("books", 0), "books[0]."),
    (("knowledge",), "knowledge."),
    (("knowledge", "prior", 0), "knowledge.prior[0]."),
    (("readers",), "readers."),
    (("readers", "events", 0), "readers.events[0]."),
    (("tasks", 0), "tasks[0]."),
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
