"""`activeobs launch` refuses options that cannot work at once: one line, exit code 2, nothing
started (no zenoh session, no process, no work directory)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from activeobs.cli.main import app


@pytest.mark.parametrize(
    ("options", "says"),
    [
        (["--external", "nosuchagent"], "--external nosuchagent: no such agent; agents: knowledge"),
        (["--external", "robot"], "--external robot: the robot bridge stays with the simulator"),
        (
            ["--endpoint", "udp/1.2.3.4:1"],
            "--endpoint 'udp/1.2.3.4:1': protocol 'udp' is not supported (expected tcp or tls)",
        ),
        (["--endpoint", "tcp/127.0.0.1:0"], "agents cannot connect to port 0"),
        (["--endpoint", "tcp/0.0.0.0:7447"], "listens beyond this host: give a --transport-config"),
        (["--scheme", "oracle"], "--scheme oracle: it reads ground truth"),
        (["--scheme", "nosuchscheme"], "nosuchscheme"),
        (["--bus", "inprocess", "--external", "knowledge"], "need --bus zenoh"),
        (["--bus", "inprocess", "--calls", "zenoh"], "--calls need --bus zenoh"),
        (["--trace", "/nonexistent-folder/trace.jsonl"], "there is no folder /nonexistent-folder"),
    ],
)
def test_a_bad_option_is_refused_before_anything_starts(
    tmp_path: Path, options: list[str], says: str
) -> None:
    workdir = tmp_path / "run"
    started = time.monotonic()
    result = CliRunner().invoke(app, ["launch", "library", "--workdir", str(workdir), *options])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and says in lines[0], result.output
    assert not workdir.exists()
    assert time.monotonic() - started < 10.0  # at once, not after a wait for agents


def test_a_work_directory_that_is_a_file_is_refused(tmp_path: Path) -> None:
    (tmp_path / "run").write_text("")
    result = CliRunner().invoke(app, ["launch", "library", "--workdir", str(tmp_path / "run")])
    assert result.exit_code == 2 and "not a folder" in result.output


def test_a_broken_transport_config_is_refused_with_its_problems(tmp_path: Path) -> None:
    config = tmp_path / "transport.yaml"
    config.write_text("listen: [udp/127.0.0.1:1]\n")
    result = CliRunner().invoke(
        app,
        [
            "launch",
            "library",
            "--workdir",
            str(tmp_path / "run"),
            "--transport-config",
            str(config),
        ],
    )
    assert result.exit_code == 2
    assert "transport.yaml:1: listen[0]: protocol 'udp' is not supported" in result.output
    assert not (tmp_path / "run").exists()
