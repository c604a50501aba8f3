"""Agents as separate processes over Zenoh (loopback): the same run, and restarts."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("zenoh")

from activeobs.distributed.launcher import Launch, launch_run
from activeobs.experiments.run import run_scenario
from activeobs.scenario.schema import Scenario


def test_distributed_run_gives_the_in_process_trace(
    library_scenario: Scenario, tmp_path: Path
) -> None:
    distributed, launch = launch_run(library_scenario, "active", workdir=tmp_path)
    local = run_scenario(library_scenario, "active")
    assert distributed.metrics.success
    assert distributed.trace == local.trace
    assert launch.restarts == []
    assert all(p.starts == 1 for p in launch.processes.values())


def test_killed_knowledge_agent_is_restarted_and_the_run_completes(
    library_scenario: Scenario, tmp_path: Path
) -> None:
    def kill_knowledge(launch: Launch, agent: str, call: int) -> None:
        if agent == "knowledge" and call == 60:
            launch.processes["knowledge"].kill()

    distributed, launch = launch_run(
        library_scenario,
        "active",
        workdir=tmp_path,
        before_call=kill_knowledge,
        call_timeout_s=3.0,
    )
    assert launch.restarts == ["knowledge"]
    assert launch.processes["knowledge"].starts == 2
    assert distributed.metrics.success and distributed.metrics.deliveries == 3
    # The successor replayed the journal: nothing was lost, so nothing changed.
    assert distributed.trace == run_scenario(library_scenario, "active").trace
