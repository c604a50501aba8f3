"""The fork server starts agent processes and reports how each one ended."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

from activeobs.distributed.forkserver import ForkServer, ForkServerError


@pytest.fixture
def forks() -> Iterator[ForkServer]:
    server = ForkServer()
    try:
        yield server
    finally:
        server.close()


def test_a_child_runs_the_agent_process_with_its_output_in_its_log(
    forks: ForkServer, tmp_path: Path
) -> None:
    log = tmp_path / "agent.log"
    pid = forks.spawn(["--spec", str(tmp_path / "missing.json"), "--agent", "knowledge"], str(log))
    assert forks.wait(pid, timeout_s=30.0)
    assert forks.exit_code(pid) == 2  # what agent_process.main says of a missing spec
    assert "missing.json: not a launch spec" in log.read_text()


def test_a_killed_child_is_reported_with_its_signal(forks: ForkServer, tmp_path: Path) -> None:
    spec = tmp_path / "spec.fifo"
    os.mkfifo(spec)  # the child blocks reading it: alive until killed
    pid = forks.spawn(["--spec", str(spec), "--agent", "knowledge"], str(tmp_path / "log"))
    assert forks.exit_code(pid) is None
    os.kill(pid, signal.SIGKILL)
    assert forks.wait(pid, timeout_s=30.0)
    assert forks.exit_code(pid) == -signal.SIGKILL


def test_a_closed_server_starts_nothing(tmp_path: Path) -> None:
    server = ForkServer()
    server.close()
    with pytest.raises(ForkServerError, match="not running"):
        server.spawn(["--agent", "knowledge"], str(tmp_path / "log"))
