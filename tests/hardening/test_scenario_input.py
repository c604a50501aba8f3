"""Hostile scenario input (issue #11, "Scenario input"): each failure class found by fuzzing
`library.yaml` is refused with one line naming the file, the line and the field, before any
geometry runs and before a run could crash or never end on it."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from activeobs.core.errors import MAX_LISTED_PROBLEMS, ScenarioError
from activeobs.domains.library.buildings import grid_building
from activeobs.scenario import dump_scenario, load_scenario, parse_scenario
from activeobs.scenario.loader import MAX_SCENARIO_BYTES, default_scenario_path

LIBRARY = default_scenario_path().read_text(encoding="utf-8")
PACKAGED = default_scenario_path().parent
SOURCE = "lib.yaml"


def _edit(old: str, new: str, text: str = LIBRARY) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _problems(text: str) -> list[str]:
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(text, SOURCE, base_dir=PACKAGED)
    problems = caught.value.problems
    for problem in problems:
        assert "\n" not in problem and problem.startswith(f"{SOURCE}:"), problem
    return problems


def _one_problem(text: str, pattern: str) -> str:
    """The text is refused with exactly one problem, one line matching `pattern`, and the
    error's whole message is that line."""
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(text, SOURCE, base_dir=PACKAGED)
    error = caught.value
    assert len(error.problems) == 1, error.problems
    assert str(error) == error.problems[0]
    assert re.fullmatch(rf"{re.escape(SOURCE)}:\d+: {pattern}", error.problems[0]), error.problems
    return error.problems[0]


def test_the_unedited_library_is_accepted() -> None:
    # The edits below are what make each variant fail.
    assert parse_scenario(LIBRARY, SOURCE, base_dir=PACKAGED).name == "library"


@pytest.mark.parametrize(
    ("old", "new", "field", "shown"),
    [
        ("center: [10.0, 3.5]", "center: [.nan, 3.5]", r"world\.places\[6\]\.center\[0\]", ".nan"),
        ("center: [10.0, 3.5]", "center: [10.0, -.inf]", r"world\.places\[6\]\.center\[1\]",
         "-.inf"),
        ("size_m: [1.2, 0.8], face: south", "size_m: [.inf, 0.8], face: south",
         r"world\.places\[6\]\.size_m\[0\]", ".inf"),
        ("width_m: 16.0", "width_m: .nan", r"world\.room\.width_m", ".nan"),
        ("height_m: 10.0", "height_m: .inf", r"world\.room\.height_m", ".inf"),
    ],
)  # fmt: skip
def test_nan_and_infinity_in_geometry_are_refused_before_shapely(
    old: str, new: str, field: str, shown: str
) -> None:
    # Before the fix: GEOSException from shapely in layout_checks.py.
    _one_problem(_edit(old, new), rf"{field}: expected a finite number, got {re.escape(shown)}")


def test_nan_wall_ends_are_refused() -> None:
    text = _edit(
        "  place_types:", "  walls: [{start: [5.0, 5.0], end: [.nan, 5.0]}]\n  place_types:"
    )
    _one_problem(text, r"world\.walls\[0\]\.end\[0\]: expected a finite number, got \.nan")


@pytest.mark.parametrize(
    ("old", "new", "pattern"),
    [
        ("radius_m: 0.3", 'radius_m: "0.3"',
         r"robot\.radius_m: expected a number, got '0\.3' \(a quoted number is text: write it "
         r"without quotes\)"),
        ("range_m: 3.0", 'range_m: "1.5"', r"camera\.range_m: expected a number, got '1\.5'.*"),
        ("radius_m: 0.3", "radius_m: true", r"robot\.radius_m: expected a number, got true"),
        ("seed: 7", "seed: false", r"seed: expected a whole number, got false"),
        ("slots: 5, occludes", "slots: 5.0, occludes",
         r"world\.place_types\.shelf\.slots: expected a whole number, got 5\.0"),
        ("occludes: true, surface: face", "occludes: 1, surface: face",
         r"world\.place_types\.shelf\.occludes: expected true or false, got 1"),
        ("schema_version: 2", "schema_version: true",
         r"schema_version: expected a whole number, got true"),
    ],
)  # fmt: skip
def test_wrong_types_are_not_coerced(old: str, new: str, pattern: str) -> None:
    _one_problem(_edit(old, new), pattern)


@pytest.mark.parametrize(
    ("key", "field"),
    [
        ("bogus_predicate", r"knowledge\.half_life_s\.bogus_predicate"),
        ("oon", r"knowledge\.half_life_s\.oon"),
    ],
)  # fmt: skip
def test_half_life_keys_must_be_observable_predicates_of_the_domain(key: str, field: str) -> None:
    text = _edit("half_life_s: {on: 600.0}", f"half_life_s: {{on: 600.0, {key}: 60.0}}")
    _one_problem(text, rf"{field}: unknown observable predicate '{key}' \(expected one of: on\).*")


def test_an_empty_half_life_key_is_refused_and_shown_as_such() -> None:
    text = _edit("half_life_s: {on: 600.0}", "half_life_s: {on: 600.0, '': 60.0}")
    _one_problem(text, r"knowledge\.half_life_s\[''\]: expected a non-empty string")


def test_a_predicate_that_is_not_observable_has_no_half_life() -> None:
    # robot-at is a predicate of the library, but nothing observes it: its facts never decay.
    text = _edit("half_life_s: {on: 600.0}", "half_life_s: {on: 600.0, holding: 60.0}")
    _one_problem(text, r"knowledge\.half_life_s\.holding: unknown observable predicate.*")


def test_a_1e308_metre_place_is_refused_with_a_short_number() -> None:
    text = _edit("size_m: [1.2, 0.8], face: south", "size_m: [1e308, 0.8], face: south")
    # Before: accepted and ignored; the number is shown as written, not as 309 digits.
    _one_problem(text, r"world\.places\[6\]\.size_m\[0\]: expected a number <= 10000, got 1e\+308")


@pytest.mark.parametrize(
    ("old", "new", "pattern"),
    [
        # Each was accepted before, and then crashed the run or never ended.
        ("radius_m: 0.3", "radius_m: 1e-300",
         r"robot\.radius_m: expected a number >= 0\.05, got 1e-300"),
        ("half_life_s: {on: 600.0}", "half_life_s: {on: .inf}",
         r"knowledge\.half_life_s\.on: expected a finite number, got \.inf"),
        ("default_half_life_s: 600.0", "default_half_life_s: .inf",
         r"knowledge\.default_half_life_s: expected a finite number, got \.inf"),
        ("confidence: 0.9, age_s: 900.0}", "confidence: 0.9, age_s: .inf}",
         r"knowledge\.prior\[1\]\.age_s: expected a finite number, got \.inf"),
        ("yaw_deg: 90.0", "yaw_deg: .nan",
         r"robot\.start\.yaw_deg: expected a finite number, got \.nan"),
        ("range_m: 3.0", "range_m: 1e-300",
         r"camera\.range_m: expected a number >= 0\.1, got 1e-300"),
        ("tick_s: 0.5", "tick_s: 1e-9",
         r"scheduling\.tick_s: expected a number >= 0\.01, got 1e-09"),
        ("movers:\n", "movers:\n  stochastic: {rate_per_s: 1000000.0}\n",
         r"movers\.stochastic\.rate_per_s: expected a number <= 10, got 1000000"),
    ],
)  # fmt: skip
def test_values_that_crashed_or_hung_runs_are_refused(old: str, new: str, pattern: str) -> None:
    _one_problem(_edit(old, new), pattern)


def test_a_20_mb_file_is_refused_at_once_without_reading_it(tmp_path: Path) -> None:
    path = tmp_path / "huge.yaml"
    path.write_text(LIBRARY + "\nbogus: " + "x" * 20_000_000 + "\n", encoding="utf-8")
    start = time.perf_counter()
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert time.perf_counter() - start < 1.0  # was 27 s and 956 MB
    assert str(caught.value) == (
        f"{path}: larger than 4 MiB; a scenario file may have at most {MAX_SCENARIO_BYTES:,} bytes"
    )
    with pytest.raises(ScenarioError, match="larger than 4 MiB"):
        parse_scenario(path.read_text(encoding="utf-8"), "huge.yaml")


@pytest.mark.parametrize(
    "addition",
    [
        "bogus: " + "x" * 3_000_000 + "\n",  # an unknown key with a huge value
        "? " + "k" * 3_000_000 + "\n: 1\n",  # a huge unknown key (explicit: YAML allows it)
    ],
)
def test_a_huge_unknown_key_within_the_limit_gives_one_short_line(addition: str) -> None:
    start = time.perf_counter()
    problems = _problems(LIBRARY + addition)
    assert time.perf_counter() - start < 5.0
    assert len(problems) == 1 and len(problems[0]) < 400, problems  # was 40 MB of text
    assert re.fullmatch(r"lib\.yaml:\d+: (bogus|k{57}\.\.\.): unknown key .*", problems[0])


def test_error_output_is_capped_with_a_count_of_the_rest() -> None:
    text = LIBRARY + "".join(f"bogus_{i}: 1\n" for i in range(500))
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(text, SOURCE, base_dir=PACKAGED)
    error = caught.value
    assert len(error.problems) == 500  # all kept for callers
    lines = str(error).splitlines()
    assert lines[0] == f"{SOURCE}: 500 problem(s)"
    assert len(lines) == 1 + MAX_LISTED_PROBLEMS + 1
    assert lines[-1] == f"  ... and {500 - MAX_LISTED_PROBLEMS} more problem(s) (fix these first)"


def test_5000_places_validate_in_seconds() -> None:
    # The schema's most: 5,000 places (and thousands of objects). Was 54 s.
    text = dump_scenario(grid_building(5000, seed=0))
    start = time.perf_counter()
    scenario = parse_scenario(text, "big.yaml")
    assert len(scenario.world.places) == 5000
    assert time.perf_counter() - start < 30.0


def test_5001_places_are_refused_by_count_at_once() -> None:
    places = "".join(
        f"    - {{name: p{i}, type: table, center: [1.0, 1.0], size_m: [0.1, 0.1], face: south}}\n"
        for i in range(5001)
    )
    text = _edit("  places:\n", "  places:\n" + places)
    start = time.perf_counter()
    problems = _problems(text)
    assert time.perf_counter() - start < 5.0
    # 5,001 added to the library's 10.
    assert len(problems) == 1
    assert re.fullmatch(
        r"lib\.yaml:\d+: world\.places: expected at most 5000 items, got 5011", problems[0]
    )
