"""Loading: path resolution, the default scenario, and problems that stop loading early."""

from __future__ import annotations

from pathlib import Path

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.scenario import (
    Scenario,
    default_scenario_path,
    dump_scenario,
    load_scenario,
    packaged_scenarios,
    parse_scenario,
    resolve_scenario_path,
)
from activeobs.scenario.checks import check_scenario

REPO = Path(__file__).resolve().parents[2]


def test_default_scenario_loads_and_passes_every_check() -> None:
    scenario = load_scenario(default_scenario_path())
    assert scenario.name == "library"
    assert check_scenario(scenario) == []
    assert len(scenario.books) == 3
    assert len(scenario.tasks) == 3


def test_bare_name_resolves_to_the_packaged_file() -> None:
    assert resolve_scenario_path("library") == default_scenario_path()
    assert load_scenario("library") == load_scenario(default_scenario_path())
    assert "library" in packaged_scenarios()


def test_repo_scenarios_directory_is_the_packaged_one() -> None:
    assert (REPO / "scenarios" / "library.yaml").resolve() == default_scenario_path().resolve()


def test_existing_file_wins_over_packaged_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "library").write_text("name: [\n", encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    assert resolve_scenario_path("library") == Path("library")


def test_predicate_on_needs_no_quotes_in_library_yaml() -> None:
    text = default_scenario_path().read_text(encoding="utf-8")
    assert "{on: 600.0}" in text
    assert '"on"' not in text
    assert load_scenario("library").knowledge.half_life_s == {"on": 600.0}


def test_tiny_scenario_is_valid(tiny_scenario: Scenario) -> None:
    assert tiny_scenario.name == "tiny"
    assert tiny_scenario.knowledge.half_life_s == {"on": 300.0}
    assert tiny_scenario.readers.events[0].from_place == "shelf_b"


def test_missing_file() -> None:
    with pytest.raises(ScenarioError) as caught:
        load_scenario("no/such/file.yaml")
    assert caught.value.problems == ["no/such/file.yaml: no such file"]


def test_unknown_bare_name_lists_packaged_scenarios() -> None:
    with pytest.raises(ScenarioError) as caught:
        load_scenario("libary")
    (problem,) = caught.value.problems
    assert problem.startswith("libary: no such file, and no packaged scenario of that name")
    assert "library" in problem


def test_directory_is_not_a_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(tmp_path)
    assert caught.value.problems == [f"{tmp_path}: not a file"]


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: caf\u00e9\n".encode("latin-1"))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert caught.value.problems[0].startswith(f"{path}: not UTF-8 text")


def test_empty_file(tmp_path: Path) -> None:
    path = tmp_path / "empty.yaml"
    path.write_text("# nothing yet\n", encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert caught.value.problems == [f"{path}: the file is empty; expected a scenario mapping"]


def test_top_level_list() -> None:
    with pytest.raises(ScenarioError) as caught:
        parse_scenario("- a\n- b\n", "list.yaml")
    assert caught.value.problems == [
        "list.yaml:1: (top level): expected a mapping of scenario sections"
    ]


def test_wrong_schema_version_is_the_only_problem(make_variant) -> None:
    # The unknown key would be noise: under version 2 the file may legitimately have it.
    variant = make_variant(("schema_version: 1", "schema_version: 2\nfuture_section: {}"))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    assert caught.value.problems == [
        f"{variant.path}:1: schema_version: unsupported schema version 2; "
        "this activeobs reads version 1"
    ]


def test_schema_problems_are_all_listed_before_any_semantic_check(make_variant) -> None:
    variant = make_variant(
        ("marker_id: 1\n    place: shelf_a", "marker_id: 1\n    place: shelf_z"),
        ("  scan_s: 8.0", "  scan_s: -1.0"),
        ("seed: 3", "seed: -3"),
    )
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    lines = str(caught.value).splitlines()
    assert lines[0] == f"{variant.path}: 2 problem(s)"
    # In file order, one per line; the unknown place is a semantic check that has not run yet.
    assert lines[1].startswith(f"  - {variant.path}:3: seed: ")
    scan_line = variant.line_of("scan_s: -1.0")
    assert lines[2].startswith(f"  - {variant.path}:{scan_line}: durations.scan_s: ")
    assert "shelf_z" not in str(caught.value)


def test_dump_scenario_round_trips_the_default_scenario() -> None:
    scenario = load_scenario("library")
    text = dump_scenario(scenario)
    assert parse_scenario(text, "dumped.yaml") == scenario
    assert dump_scenario(parse_scenario(text, "dumped.yaml")) == text
    assert "on: 600.0" in text
