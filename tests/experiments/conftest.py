"""Purpose-built scenarios (tests/scenarios/*.yaml) and one run of each scheme on them."""

from __future__ import annotations

from pathlib import Path

import pytest

from activeobs.experiments.run import RunArtifacts, RunContext, run_scenario
from activeobs.scenario import Scenario, load_scenario

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
SCHEMES = ("active", "reactive", "accompanying", "oracle")


def scenario_named(name: str) -> Scenario:
    return load_scenario(SCENARIO_DIR / f"{name}.yaml")


def run_every_scheme(scenario: Scenario) -> dict[str, RunArtifacts]:
    context = RunContext.for_scenario(scenario)
    return {scheme: run_scenario(scenario, scheme, context=context) for scheme in SCHEMES}


@pytest.fixture(scope="session")
def no_moves() -> Scenario:
    return scenario_named("no_moves")


@pytest.fixture(scope="session")
def missing_book() -> Scenario:
    return scenario_named("missing_book")


@pytest.fixture(scope="session")
def noisy() -> Scenario:
    return scenario_named("noisy")


@pytest.fixture(scope="session")
def no_moves_runs(no_moves: Scenario) -> dict[str, RunArtifacts]:
    return run_every_scheme(no_moves)


@pytest.fixture(scope="session")
def missing_book_runs(missing_book: Scenario) -> dict[str, RunArtifacts]:
    return run_every_scheme(missing_book)
