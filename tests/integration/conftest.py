"""Shared set-up for whole runs: one RunContext (viewpoints, domain, plan memo) per session."""

from __future__ import annotations

import json
from typing import Any

import pytest

from activeobs.experiments.run import RunContext
from activeobs.scenario.schema import Scenario


@pytest.fixture(scope="session")
def library_context(library_scenario: Scenario) -> RunContext:
    return RunContext.for_scenario(library_scenario)


def trace_records(trace: bytes) -> list[dict[str, Any]]:
    return [json.loads(line) for line in trace.splitlines()]


def behavior_events(trace: bytes) -> list[dict[str, Any]]:
    return [r["msg"] for r in trace_records(trace) if r["msg"].get("type") == "behavior_event"]
