"""Agents as separate processes (loopback): the same run, whatever happens to them, with
calls on the call socket or as Zenoh queries.

Each launch costs a few seconds (ten processes), so each test puts several failures in one.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import msgspec
import pytest

pytest.importorskip("zenoh")

from activeobs.distributed.launcher import FaultHooks, Launch, launch_run
from activeobs.distributed.spec import LaunchSpec
from activeobs.experiments.run import run_scenario
from activeobs.scenario.schema import Scenario

PEERS = Path(__file__).with_name("peers.py")


@pytest.fixture(scope="module")
def in_process_trace(library_scenario: Scenario) -> bytes:
    return run_scenario(library_scenario, "active").trace


def _when_spec_exists(spec: Path, start: list[subprocess.Popen[bytes]], command: list[str]) -> None:
    deadline = time.monotonic() + 60
    while not spec.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    start.append(subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT))


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    for proc in procs:
        proc.terminate()
        proc.wait(timeout=10)


def test_the_distributed_run_is_the_in_process_run_and_rogue_peers_cannot_fail_it(
    library_scenario: Scenario, tmp_path: Path, in_process_trace: bytes
) -> None:
    """Two local processes answer every host query with garbage (and claim to be the knowledge
    agent's host): one without credentials, which authentication (on by default) keeps out;
    one with the run's credentials, whose replies are rejected while the hosts' are used.
    (Every call as a Zenoh query, as to agents on other hosts.)"""
    workdir = tmp_path / "run"
    rogues: list[subprocess.Popen[bytes]] = []
    starters = [
        threading.Thread(
            target=_when_spec_exists,
            args=(
                workdir / "spec.json",
                rogues,
                [
                    sys.executable,
                    str(PEERS),
                    str(workdir / "spec.json"),
                    mode,
                    str(tmp_path / mode),
                ],
            ),
        )
        for mode in ("outsider", "insider")
    ]
    for starter in starters:
        starter.start()

    def rogues_up(launch: Launch) -> None:
        for starter in starters:
            starter.join()
        for rogue in rogues:  # each prints one line once its queryable is declared
            assert rogue.stdout is not None and rogue.stdout.readline() == b"rogue up\n"
        watch = launch.watch
        assert watch is not None
        insider = watch.wait(
            lambda: "insider" in watch.alive("knowledge"), timeout_s=10.0, abort=lambda: ""
        )
        assert insider

    try:
        run, launch = launch_run(
            library_scenario, "active", workdir=workdir, on_up=rogues_up, calls="zenoh"
        )
    finally:
        for starter in starters:
            starter.join()
        _stop(rogues)
    assert run.metrics.success, run.outcome.reason
    assert run.trace == in_process_trace
    assert launch.restarts == [], launch.restart_reasons
    assert all(p.starts == 1 for p in launch.processes.values())
    assert launch.deferred > 0 and launch.calls < 2 * launch.deferred  # feedback rode along
    assert launch.socket_calls == 0  # every call a query
    # The insider was in the run: its garbage reached us and was rejected, call after call.
    assert int((tmp_path / "insider").read_text()) > 0
    assert launch.rejected and all("'insider'" in r for r in launch.rejected)
    # The outsider never got in: no query reached it, its token was never seen.
    assert int((tmp_path / "outsider").read_text()) == 0
    assert launch.watch is not None and "outsider" not in launch.watch.seen["knowledge"]
    # Generated credentials, readable only by this user.
    assert (workdir / "auth").stat().st_mode & 0o777 == 0o700
    assert (workdir / "auth" / "users.txt").stat().st_mode & 0o777 == 0o600


def test_every_kind_of_agent_killed_mid_run_comes_back_and_the_run_is_the_same(
    library_scenario: Scenario, tmp_path: Path, in_process_trace: bytes
) -> None:
    """One launch, one failure per agent kind at different calls and moments: SIGKILL before
    a call is sent, or right after (the host may be handling it); knowledge twice in a row (its
    successor is killed as it starts, while it replays); and a malformed reply."""
    kill_before = {"knowledge": 4, "observation_decision": 6, "observation_exec.verify": 40}
    kill_after_send = {
        "task_decision": 9,
        "scheduler": 40,
        "observation_exec.search": 60,
        "task_exec.fetch": 8,
    }
    garble = {("task_exec.goto_table", 12)}  # once: the repeated call is answered intact

    def before_call(launch: Launch, agent: str, call: int) -> None:
        if kill_before.get(agent) == call:
            launch.kill(agent)

    def after_send(launch: Launch, agent: str, call: int) -> None:
        if kill_after_send.get(agent) == call:
            launch.kill(agent)

    def after_spawn(launch: Launch, agent: str, start: int) -> None:
        if agent == "knowledge" and start == 2:
            launch.kill(agent)

    def reply(agent: str, call: int, data: bytes) -> bytes:
        if (agent, call) in garble:
            garble.discard((agent, call))
            return data[:5]
        return data

    faults = FaultHooks(before_call, after_send, after_spawn, reply)
    run, launch = launch_run(library_scenario, "active", workdir=tmp_path, faults=faults)
    assert run.metrics.success and run.metrics.deliveries == 3, run.outcome.reason
    assert run.trace == in_process_trace
    expected = Counter([*kill_before, *kill_after_send, "task_exec.goto_table", "knowledge"])
    assert Counter(launch.restarts) == expected, launch.restart_reasons
    reasons = "\n".join(launch.restart_reasons)
    assert "killed by SIGKILL" in reasons and "does not decode" in reasons
    assert launch.processes["knowledge"].starts == 3  # the first, the killed successor, and one
    # Every call on the call socket (the default), the garbled reply rejected there.
    assert launch.socket_calls == launch.calls > 0
    assert (
        [r for r in launch.rejected if "does not decode" in r]
        == [r for r in launch.rejected if "task_exec.goto_table" in r]
        != []
    )


def test_an_agent_started_by_hand_joins_and_a_wrong_password_stays_out(
    library_scenario: Scenario, tmp_path: Path, in_process_trace: bytes
) -> None:
    """As on a second host: the launcher waits; a process with a wrong password comes first
    and is refused (it is not taken for the agent); `activeobs agent` then joins."""
    workdir = tmp_path / "run"
    spec = workdir / "spec.json"
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("listen: []\nauth: {user: activeobs, password: not-the-password}\n")
    procs: list[subprocess.Popen[bytes]] = []

    def intruder_then_agent() -> None:
        # The intruder cannot read the work directory: its journal is elsewhere.
        theirs = tmp_path / "intruder-spec.json"
        _when_spec_exists(spec, [], ["true"])
        data = msgspec.json.decode(spec.read_bytes(), type=LaunchSpec)
        store = str(tmp_path / "intruder-store")
        theirs.write_bytes(msgspec.json.encode(msgspec.structs.replace(data, store_dir=store)))
        procs.append(
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "activeobs.distributed.agent_process",
                    *("--spec", str(theirs), "--agent", "observation_decision"),
                    *("--transport-config", str(wrong), "--incarnation", "intruder"),
                ],
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
            )
        )
        out = procs[0].stdout
        assert out is not None
        out.readline()  # "observation_decision: up in ...": it is serving, refused or not
        agent = ["--spec", str(spec), "--agent", "observation_decision"]
        procs.append(subprocess.Popen([sys.executable, "-m", "activeobs.cli", "agent", *agent]))

    helper = threading.Thread(target=intruder_then_agent)
    helper.start()
    try:
        run, launch = launch_run(
            library_scenario,
            "active",
            workdir=workdir,
            external=frozenset({"observation_decision"}),
            wait_external_s=60.0,
        )
        helper.join()
        assert procs[1].wait(timeout=30) == 0  # the joined agent ends with the run
        assert procs[0].poll() is None  # the intruder is still there, never let in
    finally:
        helper.join()
        _stop([p for p in procs if p.poll() is None])
    assert run.metrics.success
    assert run.trace == in_process_trace
    assert launch.processes["observation_decision"].starts == 0
    # The launcher's own processes on the call socket, the external agent's calls as queries.
    assert 0 < launch.socket_calls < launch.calls
    assert launch.watch is not None
    seen = launch.watch.seen["observation_decision"]
    assert len(seen) == 1 and seen != ["intruder"]


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has ended


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue  # gone meanwhile
            if int(fields[1]) == pid:
                kids.append(int(entry.name))
    return kids


def _agent_pids(workdir: Path) -> list[int]:
    """The agent processes of a launch, from the pids they log as they start."""
    pids = []
    for log in (workdir / "logs").glob("*.log"):
        pids += [int(m) for m in re.findall(r": pid (\d+), incarnation", log.read_text())]
    return pids


@pytest.fixture
def launcher(tmp_path: Path) -> Iterator[subprocess.Popen[bytes]]:
    # The warehouse: its distributed run lasts many seconds, so Ctrl-C lands mid-run (the
    # library's can end in about a second, before the signal).
    proc = subprocess.Popen(
        [sys.executable, "-m", "activeobs.cli", "launch", "warehouse", "--workdir", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # as in a terminal of its own: nothing else gets the signal
    )
    yield proc
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=10)
    for pid in _agent_pids(tmp_path):
        if _running(pid):
            os.kill(pid, signal.SIGKILL)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_ctrl_c_stops_every_process_within_5_s(
    launcher: subprocess.Popen[bytes], tmp_path: Path
) -> None:
    assert launcher.stderr is not None
    line = launcher.stderr.readline()  # "9 agents up in ... s; running"
    assert b"agents up" in line, line
    ours = [*_agent_pids(tmp_path), *_children(launcher.pid)]  # the agents, the fork server
    assert len(ours) == int(line.split()[0]) + 1 and all(_running(pid) for pid in ours)
    launcher.send_signal(signal.SIGINT)  # to the launcher only: it must stop the others
    deadline = time.monotonic() + 5.0
    while (launcher.poll() is None or any(_running(p) for p in ours)) and (
        time.monotonic() < deadline
    ):
        time.sleep(0.05)
    assert launcher.poll() == 130
    assert [pid for pid in ours if _running(pid)] == []
