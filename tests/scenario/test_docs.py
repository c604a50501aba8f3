"""docs/scenario.md stays true to the schema and to the packaged library scenario."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from pydantic import BaseModel

from activeobs.scenario import default_scenario_path, load_scenario, schema
from activeobs.scenario.schema_errors import model_keys

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenario.md"

MODELS = [
    schema.Scenario,
    schema.Room,
    schema.Wall,
    schema.PlaceType,
    schema.Place,
    schema.Robot,
    schema.StartPose,
    schema.Camera,
    schema.Simulation,
    schema.Faults,
    schema.WorldObject,
    schema.PriorFact,
    schema.Knowledge,
    schema.MoverEvent,
    schema.StochasticMovers,
    schema.Movers,
    schema.Scheduling,
]


def _doc() -> str:
    return DOC.read_text(encoding="utf-8")


@pytest.mark.parametrize("model", MODELS, ids=lambda m: m.__name__)
def test_every_key_of_the_schema_is_documented(model: type[BaseModel]) -> None:
    text = _doc()
    missing = [key for key in model_keys(model) if f"`{key}`" not in text and f"{key}:" not in text]
    assert missing == []


def test_every_top_level_key_has_a_row() -> None:
    text = _doc()
    assert [k for k in model_keys(schema.Scenario) if f"| `{k}` |" not in text] == []


def _worked_example() -> str:
    return _doc().split("## Worked example")[1]


def test_worked_example_lines_are_the_packaged_file_s() -> None:
    # Issue #9: the page once put the door at x = 8 while the file had 4.5.
    text = default_scenario_path().read_text(encoding="utf-8")
    packaged = {line.split("  #")[0].strip() for line in text.splitlines()}  # comments off
    blocks = re.findall(r"```yaml\n(.*?)```", _worked_example(), flags=re.DOTALL)
    lines = [line.strip() for block in blocks for line in block.splitlines()]
    assert len(lines) > 30
    assert [x for x in lines if x and x != "..." and x not in packaged] == []


def test_worked_example_door_is_the_packaged_one() -> None:
    door_x_m = load_scenario("library").world.room.door_x_m
    assert door_x_m == 4.5
    assert f"x = {door_x_m:g} m" in _worked_example()
