"""Shared fixtures."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from activeobs.domain.facts import Fact
from activeobs.scenario import Scenario, default_scenario_path, load_scenario

REPO = Path(__file__).resolve().parent.parent
WORKERS = 2  # the development machine's cores


@pytest.hookimpl(tryfirst=True)
def pytest_cmdline_main(config: pytest.Config) -> None:
    """Two worker processes unless told otherwise (`-n N`; `-n 0` for one process), when
    pytest-xdist (a dev dependency) is installed; without it the suite runs in one process.
    Set here rather than as `-n 2` in addopts, which would make pytest refuse to start
    without the plugin. Runs before xdist's own hook, which turns the count into workers."""
    if importlib.util.find_spec("xdist") is None or hasattr(config, "workerinput"):
        return
    if getattr(config.option, "numprocesses", 0) is None and not config.option.collectonly:
        config.option.numprocesses = WORKERS


LIBRARY_YAML = default_scenario_path()


def on(obj: str, place: str) -> Fact:
    """The library domain's location fact on(obj, place), for tests written in its terms."""
    return Fact("on", (obj, place))


@pytest.fixture(scope="session")
def library_scenario() -> Scenario:
    """The default library scenario, as shipped, loaded and checked like any scenario file."""
    return load_scenario(LIBRARY_YAML)
