"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest

from activeobs.scenario import Scenario, default_scenario_path, load_scenario

REPO = Path(__file__).resolve().parent.parent
LIBRARY_YAML = default_scenario_path()


@pytest.fixture(scope="session")
def library_scenario() -> Scenario:
    """The default library scenario, as shipped, loaded and checked like any scenario file."""
    return load_scenario(LIBRARY_YAML)
