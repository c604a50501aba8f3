"""Shared fixtures."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from activeobs.scenario.schema import Scenario

REPO = Path(__file__).resolve().parent.parent
LIBRARY_YAML = REPO / "activeobs" / "scenarios" / "library.yaml"


@pytest.fixture(scope="session")
def library_scenario() -> Scenario:
    """The default library scenario, as shipped."""
    return Scenario.model_validate(yaml.safe_load(LIBRARY_YAML.read_text()))
