"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

from activeobs.domain.facts import Fact
from activeobs.scenario import Scenario, default_scenario_path, load_scenario

REPO = Path(__file__).resolve().parent.parent
LIBRARY_YAML = default_scenario_path()


def on(obj: str, place: str) -> Fact:
    """The library domain's location fact on(obj, place), for tests written in its terms."""
    return Fact("on", (obj, place))


@pytest.fixture(scope="session")
def library_scenario() -> Scenario:
    """The default library scenario, as shipped, loaded and checked like any scenario file."""
    return load_scenario(LIBRARY_YAML)
