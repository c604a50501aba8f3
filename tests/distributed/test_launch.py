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
        if agent == "knowledge" and call == 8:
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


def test_an_agent_started_by_hand_joins_the_run(library_scenario: Scenario, tmp_path: Path) -> None:
    """As on a second host: the launcher waits; `activeobs agent` joins with the spec."""
    import subprocess
    import sys
    import threading
    import time

    spec = tmp_path / "spec.json"
    joined: list[subprocess.Popen[bytes]] = []

    def join_when_ready() -> None:
        deadline = time.monotonic() + 60
        while not spec.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        joined.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "activeobs.cli",
                    "agent",
                    "--spec",
                    str(spec),
                    "--agent",
                    "observation_decision",
                ],
            )
        )

    helper = threading.Thread(target=join_when_ready)
    helper.start()
    try:
        run, launch = launch_run(
            library_scenario,
            "active",
            workdir=tmp_path,
            external=frozenset({"observation_decision"}),
            wait_external_s=90.0,
        )
    finally:
        helper.join()
    assert run.metrics.success
    assert launch.processes["observation_decision"].starts == 0
    assert run.trace == run_scenario(library_scenario, "active").trace
    joined[0].wait(timeout=30)
    assert joined[0].returncode == 0


def _auth_files(folder: Path, password: str) -> Path:
    users = folder / "users.txt"
    users.write_text("robot:right-password\n")
    users.chmod(0o600)
    config = folder / f"transport-{password}.yaml"
    config.write_text(f"auth: {{user: robot, password: {password}, credentials_file: {users}}}\n")
    return config


def test_a_launch_with_authentication_runs(library_scenario: Scenario, tmp_path: Path) -> None:
    config = _auth_files(tmp_path, "right-password")
    run, _ = launch_run(library_scenario, "active", workdir=tmp_path / "run", transport_file=config)
    assert run.metrics.success


def test_an_agent_with_a_wrong_password_is_refused(
    library_scenario: Scenario, tmp_path: Path
) -> None:
    import subprocess
    import sys
    import threading
    import time

    from activeobs.core.errors import ActiveObsError

    good = _auth_files(tmp_path, "right-password")
    bad = _auth_files(tmp_path, "wrong-password")
    spec = tmp_path / "run" / "spec.json"
    intruder: list[subprocess.Popen[bytes]] = []

    def join_with_wrong_password() -> None:
        deadline = time.monotonic() + 60
        while not spec.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        intruder.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "activeobs.distributed.agent_process",
                    "--spec",
                    str(spec),
                    "--agent",
                    "observation_decision",
                    "--transport-config",
                    str(bad),
                ],
            )
        )

    helper = threading.Thread(target=join_with_wrong_password)
    helper.start()
    try:
        with pytest.raises(ActiveObsError, match=r"not reachable.*observation_decision"):
            launch_run(
                library_scenario,
                "active",
                workdir=tmp_path / "run",
                transport_file=good,
                external=frozenset({"observation_decision"}),
                wait_external_s=8.0,
            )
    finally:
        helper.join()
        for proc in intruder:
            proc.kill()
            proc.wait(timeout=10)


def test_a_host_rejects_garbage_and_keeps_serving() -> None:
    import time

    from activeobs.distributed.launcher import free_port
    from activeobs.runtime.agent import Agent
    from activeobs.runtime.remote import AgentHost, HostRequest, decode_reply, encode_request
    from activeobs.transport.config import TransportConfig
    from activeobs.transport.hosting import (
        HostUnavailableError,
        ZenohHostChannel,
        ZenohHostServer,
        open_session,
    )

    port = free_port()
    server_session = open_session(TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)))
    client_session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    server = ZenohHostServer(server_session, "site", "robot", AgentHost(Agent("probe")))
    channel = ZenohHostChannel(client_session, "site", "robot", "probe", timeout_s=1.0)
    try:
        deadline = time.monotonic() + 10.0
        while True:  # until the two sessions have found each other
            try:
                rejected = decode_reply(channel.call(b"\x00not a request"))
                break
            except HostUnavailableError:
                if time.monotonic() > deadline:
                    raise
        assert rejected.error.startswith("rejected by the host")
        ok = decode_reply(channel.call(encode_request(HostRequest(1, "start", 0.0))))
        assert ok.error == ""
        assert ok.call_id == 1
    finally:
        server.close()
        client_session.close()
        server_session.close()
