"""Version 1 to version 2: `migrate_v1` and `activeobs migrate OLD NEW`.

The fixture is the packaged library scenario as it was in version 1 (git history); migrated, it
is the packaged version 2 library.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from activeobs.cli.main import app
from activeobs.core.errors import ScenarioError
from activeobs.scenario import Scenario, default_scenario_path, load_scenario, parse_scenario
from activeobs.scenario.migrate import migrate_v1
from activeobs.scenario.yaml_io import dump_yaml, read_yaml

LIBRARY_V1 = Path(__file__).resolve().parent / "fixtures" / "library_v1.yaml"
runner = CliRunner()


def _v1(text: str | None = None) -> dict[str, Any]:
    data = read_yaml(text or LIBRARY_V1.read_text(encoding="utf-8"), "old.yaml").data
    assert isinstance(data, dict)
    return data


def _loaded(data: dict[str, Any]) -> Scenario:
    return parse_scenario(dump_yaml(data), "new.yaml")


def _but_description(scenario: Scenario) -> Scenario:
    return scenario.model_copy(update={"description": ""})


def test_the_version_1_library_becomes_the_packaged_one() -> None:
    migrated = _loaded(migrate_v1(_v1(), "old.yaml"))
    assert _but_description(migrated) == _but_description(load_scenario("library"))


def test_the_fixture_is_version_1() -> None:
    data = _v1()
    assert data["schema_version"] == 1
    assert "furniture" in data["world"] and "books" in data and "readers" in data


def test_each_version_1_field_lands_where_version_2_reads_it() -> None:
    out = migrate_v1(_v1(), "old.yaml")
    assert out["world"]["places"][0] == {
        "name": "shelf_1",
        "type": "shelf",
        "center": [0.2, 2.5],
        "size_m": [0.4, 1.2],
        "face": "east",
    }
    # scan_s was the duration of a scan, in a search and in a verify alike.
    assert out["durations_s"] == {"search": 8.0, "verify": 8.0, "fetch": 25.0, "place": 12.0}
    assert out["simulation"] == {"jitter_fraction": 0.05, "absent_attempt_s": 20.0}
    assert out["knowledge"]["prior"][1] == {
        "fact": "on(book_2, shelf_2)",
        "confidence": 0.9,
        "age_s": 900.0,
    }
    assert out["movers"]["events"][0] == {
        "t_s": 0.0,
        "object": "book_2",
        "from": "shelf_2",
        "to": "shelf_3",
    }
    assert out["tasks"] == ["on(book_1, table_4)", "on(book_2, table_2)", "on(book_3, table_3)"]


def test_version_1_defaults_are_spelled_out_where_version_2_reads_them_otherwise() -> None:
    data = _v1()
    del data["search_order"]
    data["readers"]["stochastic"] = {"rate_per_s": 0.01}
    out = migrate_v1(data, "old.yaml")
    shelves = ["shelf_1", "shelf_2", "shelf_3", "shelf_4", "shelf_5", "shelf_6"]
    # Version 1: search every shelf first, and random readers put books on shelves only.
    assert out["search_order"] == shelves
    assert out["movers"]["stochastic"] == {"rate_per_s": 0.01, "places": shelves}
    assert _loaded(out).movers.stochastic.places == tuple(shelves)


def test_own_durations_and_slots_are_kept() -> None:
    data = _v1()
    data["durations"] = {"scan_s": 5.0}
    data["limits"] = {"search_s": 120.0}
    data["world"]["furniture"][6]["slots"] = 1
    scenario = _loaded(migrate_v1(data, "old.yaml"))
    assert scenario.durations_s["search"] == scenario.durations_s["verify"] == 5.0
    assert scenario.limits_s["search"] == 120.0
    assert scenario.world.slots_of(scenario.world.place_named("table_1")) == 1
    assert scenario.simulation.jitter_fraction == 0.0


def test_version_2_is_refused() -> None:
    text = default_scenario_path().read_text(encoding="utf-8")
    with pytest.raises(ScenarioError) as caught:
        migrate_v1(_v1(text), "new.yaml")
    assert caught.value.problems == [
        "new.yaml: schema_version: expected a version 1 scenario, got schema_version 2; "
        "only version 1 files need migrating"
    ]


def test_version_2_without_schema_version_is_refused() -> None:
    data = _v1(default_scenario_path().read_text(encoding="utf-8"))
    del data["schema_version"]
    with pytest.raises(ScenarioError) as caught:
        migrate_v1(data, "new.yaml")
    (problem,) = caught.value.problems
    assert problem.startswith(
        "new.yaml: (top level): expected a version 1 scenario, but domain, simulator, durations_s"
    )


def test_a_key_the_conversion_would_lose_is_an_error_with_its_line() -> None:
    text = LIBRARY_V1.read_text(encoding="utf-8").replace("  scan_s: 8.0", "  scna_s: 8.0")
    document = read_yaml(text, "old.yaml")
    assert isinstance(document.data, dict)
    line = text.splitlines().index("  scna_s: 8.0") + 1
    with pytest.raises(ScenarioError) as caught:
        migrate_v1(document.data, "old.yaml", document=document)
    assert caught.value.problems == [
        f"old.yaml:{line}: durations.scna_s: unknown version 1 key 'scna_s' (expected one of: "
        "scan_s, fetch_s, fetch_failed_s, place_s, jitter_fraction); did you mean 'scan_s'?"
    ]


def test_a_furniture_kind_is_checked_against_the_old_file() -> None:
    # The kind picks the place type; a wrong one is reported where the author wrote it.
    needle = "{name: table_1, kind: tabel,"
    text = LIBRARY_V1.read_text(encoding="utf-8").replace("{name: table_1, kind: table,", needle)
    document = read_yaml(text, "old.yaml")
    assert isinstance(document.data, dict)
    line = next(n for n, x in enumerate(text.splitlines(), start=1) if needle in x)
    with pytest.raises(ScenarioError) as caught:
        migrate_v1(document.data, "old.yaml", document=document)
    assert caught.value.problems == [
        f"old.yaml:{line}: world.furniture[6].kind: expected one of: shelf, table, got 'tabel'; "
        "did you mean 'table'?"
    ]


def test_missing_keys_are_problems_not_a_crash() -> None:
    data = _v1()
    del data["books"][1]["place"]
    del data["tasks"][0]["to"]
    data["readers"] = "none"
    with pytest.raises(ScenarioError) as caught:
        migrate_v1(data, "old.yaml")
    assert caught.value.problems == [
        "old.yaml: books[1]: required key 'place' is missing",
        "old.yaml: readers: expected a mapping with keys: events, stochastic, spare_delivered, "
        "got 'none'",
        "old.yaml: tasks[0]: required key 'to' is missing",
    ]


def test_cli_writes_a_version_2_file_that_loads(tmp_path: Path) -> None:
    new = tmp_path / "library_v2.yaml"
    result = runner.invoke(app, ["migrate", str(LIBRARY_V1), str(new)])
    assert result.exit_code == 0, result.output
    assert result.stdout.strip() == f"wrote {new}"
    assert _but_description(load_scenario(new)) == _but_description(load_scenario("library"))


def test_cli_refuses_a_version_2_file_and_writes_nothing(tmp_path: Path) -> None:
    new = tmp_path / "again.yaml"
    result = runner.invoke(app, ["migrate", str(default_scenario_path()), str(new)])
    assert result.exit_code == 2
    assert "expected a version 1 scenario, got schema_version 2" in result.output
    assert not new.exists()
