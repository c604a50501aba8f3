"""Loading: path resolution, the default scenario, and problems that stop loading early."""

from __future__ import annotations

from pathlib import Path

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.domains.registry import domain_folder
from activeobs.scenario import (
    Scenario,
    default_scenario_path,
    dump_scenario,
    load_scenario,
    packaged_scenarios,
    parse_scenario,
    resolve_scenario_path,
)
from activeobs.scenario.checks import MIGRATE_HINT, check_scenario

REPO = Path(__file__).resolve().parents[2]
LIBRARY_V1 = Path(__file__).resolve().parent / "fixtures" / "library_v1.yaml"


def test_default_scenario_loads_and_passes_every_check() -> None:
    scenario = load_scenario(default_scenario_path())
    assert scenario.name == "library"
    assert check_scenario(scenario) == []
    assert scenario.domain == "library"
    assert [o.name for o in scenario.objects] == ["book_1", "book_2", "book_3"]
    assert scenario.tasks == ("on(book_1, table_4)", "on(book_2, table_2)", "on(book_3, table_3)")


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
    assert tiny_scenario.movers.events[0].from_place == "shelf_b"
    assert tiny_scenario.knowledge.prior[0].fact == "on(book_a, shelf_a)"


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
    # The unknown key would be noise: under version 3 the file may legitimately have it.
    variant = make_variant(("schema_version: 2", "schema_version: 3\nfuture_section: {}"))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    assert caught.value.problems == [
        f"{variant.path}:1: schema_version: unsupported schema version 3; "
        "this activeobs reads version 2"
    ]


def test_version_1_is_refused_with_a_hint_to_migrate() -> None:
    with pytest.raises(ScenarioError) as caught:
        load_scenario(LIBRARY_V1)
    line = LIBRARY_V1.read_text(encoding="utf-8").splitlines().index("schema_version: 1") + 1
    assert caught.value.problems == [
        f"{LIBRARY_V1}:{line}: schema_version: unsupported schema version 1; this activeobs "
        f"reads version 2 ({MIGRATE_HINT})"
    ]
    assert MIGRATE_HINT.endswith("`activeobs migrate OLD NEW` converts it")


def test_version_1_without_schema_version_is_refused_with_a_hint(tmp_path: Path) -> None:
    # Version 1 files could leave schema_version out: it defaulted to 1.
    text = LIBRARY_V1.read_text(encoding="utf-8").replace("schema_version: 1\n", "")
    path = tmp_path / "old.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    (problem,) = caught.value.problems
    assert problem.startswith(
        f"{path}:13: (top level): no schema_version, and durations, limits, books, readers, "
        "world.furniture are version 1 keys; this activeobs reads version 2 ("
    )
    assert problem.endswith(f"({MIGRATE_HINT})")


def test_version_2_may_leave_schema_version_out(tiny_yaml: str) -> None:
    scenario = parse_scenario(tiny_yaml.replace("schema_version: 2\n", ""), "tiny.yaml")
    assert scenario.schema_version == 2


def test_schema_problems_are_all_listed_before_any_semantic_check(make_variant) -> None:
    variant = make_variant(
        ("marker_id: 1\n    at: shelf_a", "marker_id: 1\n    at: shelf_z"),
        ("  verify: 8.0", "  verify: -1.0"),
        ("seed: 3", "seed: -3"),
    )
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    lines = str(caught.value).splitlines()
    assert lines[0] == f"{variant.path}: 2 problem(s)"
    # In file order, one per line; the unknown place is a semantic check that has not run yet.
    assert lines[1].startswith(f"  - {variant.path}:3: seed: ")
    verify_line = variant.line_of("verify: -1.0")
    assert lines[2].startswith(f"  - {variant.path}:{verify_line}: durations_s.verify: ")
    assert "shelf_z" not in str(caught.value)


def test_dump_scenario_round_trips_the_default_scenario() -> None:
    scenario = load_scenario("library")
    text = dump_scenario(scenario)
    assert parse_scenario(text, "dumped.yaml") == scenario
    assert dump_scenario(parse_scenario(text, "dumped.yaml")) == text
    assert "on: 600.0" in text


def test_a_domain_folder_is_found_next_to_the_scenario(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, tiny_yaml: str
) -> None:
    # A copy of the library's files in a folder of its own: a domain that is not registered.
    folder = tmp_path / "my_domain"
    folder.mkdir()
    library = domain_folder("library")
    for name in ("domain.pddl", "behaviors.yaml"):
        (folder / name).write_text((library / name).read_text(encoding="utf-8"), "utf-8")
    path = tmp_path / "tiny.yaml"
    path.write_text(tiny_yaml.replace("domain: library", "domain: my_domain"), encoding="utf-8")
    monkeypatch.chdir(REPO)  # anywhere but next to the scenario
    scenario = load_scenario(path)
    assert scenario.domain == str(folder.resolve())
    # Made absolute, it means the same folder from any working directory.
    assert parse_scenario(dump_scenario(scenario), "copy.yaml") == scenario


def test_a_domain_folder_that_does_not_exist(make_variant) -> None:
    variant = make_variant(("domain: library", "domain: no_such_folder"))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(variant.path)
    (problem,) = caught.value.problems
    assert problem.startswith(
        f"{variant.path}:4: domain: unknown domain 'no_such_folder': neither a registered domain"
    )
