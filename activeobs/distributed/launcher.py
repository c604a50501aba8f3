"""`activeobs launch`: the simulator and the runtime in this process, every agent in its own.

The runtime keeps the clock and sequences every message (see `activeobs.runtime.remote`), so
the run is the in-process run of the same seed, message for message. Agents announce
liveliness with Zenoh tokens; when one disappears, or a call goes unanswered and its process
has died, the launcher starts it again and repeats the call. The knowledge agent journals its
base to SQLite, so its successor loses nothing.
"""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import msgspec

from activeobs.core.errors import ActiveObsError
from activeobs.distributed.spec import LaunchSpec, transport_config
from activeobs.experiments.run import RunArtifacts, run_scenario
from activeobs.runtime.agent import Agent
from activeobs.runtime.remote import RemoteAgent
from activeobs.runtime.skill_server import SkillServer
from activeobs.scenario.schema import Scenario

if TYPE_CHECKING:
    import zenoh


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class AgentProcess:
    name: str
    command: list[str]
    log_path: Path
    process: subprocess.Popen[bytes] | None = None
    starts: int = 0
    external: bool = False  # started by someone else, maybe on another host

    def start(self) -> None:
        log = self.log_path.open("ab")
        self.process = subprocess.Popen(self.command, stdout=log, stderr=subprocess.STDOUT)
        log.close()
        self.starts += 1

    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def kill(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.kill()
            self.process.wait(timeout=10)

    def stop(self, timeout_s: float = 5.0) -> None:
        if self.process is None:
            return
        try:
            self.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(timeout=10)


@dataclass
class Launch:
    """A running set of agent processes and the session that reaches them."""

    spec: LaunchSpec
    workdir: Path
    processes: dict[str, AgentProcess] = field(default_factory=dict)
    gone: set[str] = field(default_factory=set)  # liveliness tokens seen to disappear
    restarts: list[str] = field(default_factory=list)
    startup_s: float = 0.0  # wall time to start the agent processes and see them alive
    run_s: float = 0.0  # wall time of the run itself, once every agent was reachable


class SupervisedChannel:
    """A host channel that restarts the agent's process when it dies, then repeats the call."""

    def __init__(
        self,
        launch: Launch,
        session: zenoh.Session,
        name: str,
        *,
        timeout_s: float,
        before_call: Callable[[str, int], None] | None = None,
    ) -> None:
        from activeobs.transport.hosting import ZenohHostChannel

        self._launch = launch
        self._session = session
        self._name = name
        self._inner = ZenohHostChannel(
            session,
            launch.spec.site,
            launch.spec.robot,
            name,
            timeout_s=timeout_s,
        )
        self._before_call = before_call
        self._calls = 0

    def call(self, data: bytes) -> bytes:
        return self.begin(data)()

    def begin(self, data: bytes) -> Callable[[], bytes]:
        from activeobs.transport.hosting import HostUnavailableError

        self._calls += 1
        if self._before_call is not None:
            self._before_call(self._name, self._calls)
        waiter = self._inner.begin(data)

        def finish() -> bytes:
            nonlocal waiter
            for _attempt in range(3):
                try:
                    return waiter()
                except HostUnavailableError:
                    proc = self._launch.processes[self._name]
                    if proc.external or (proc.alive() and self._name not in self._launch.gone):
                        raise
                    self._restart(proc)
                    waiter = self._inner.begin(data)  # the same call again
            raise ActiveObsError(f"agent {self._name!r} keeps failing after restarts")

        return finish

    def _restart(self, proc: AgentProcess) -> None:
        proc.kill()
        self._launch.gone.discard(self._name)
        proc.start()
        self._launch.restarts.append(self._name)
        wait_alive(self._session, self._launch, {self._name}, timeout_s=60.0)


def wait_alive(
    session: zenoh.Session, launch: Launch, names: set[str], *, timeout_s: float
) -> None:
    from activeobs.transport.hosting import alive_agents

    deadline = time.monotonic() + timeout_s
    while True:
        seen = alive_agents(session, launch.spec.site, launch.spec.robot, timeout_s=1.0)
        missing = names - seen
        if not missing:
            return
        dead = [
            n
            for n in missing
            if not launch.processes[n].external and not launch.processes[n].alive()
        ]
        if dead:
            log = launch.processes[dead[0]].log_path
            tail = log.read_text(errors="replace")[-1500:] if log.is_file() else ""
            raise ActiveObsError(f"agent process {dead[0]!r} exited at start; its log:\n{tail}")
        if time.monotonic() > deadline:
            raise ActiveObsError(
                f"agents not reachable after {timeout_s:.0f} s: {', '.join(sorted(missing))}"
            )
        time.sleep(0.1)


def launch_run(
    scenario: Scenario,
    scheme: str,
    *,
    workdir: Path,
    seed: int | None = None,
    call_timeout_s: float = 20.0,
    before_call: Callable[[Launch, str, int], None] | None = None,
    endpoint: str | None = None,
    external: frozenset[str] = frozenset(),
    wait_external_s: float = 300.0,
    transport_file: Path | None = None,
) -> tuple[RunArtifacts, Launch]:
    """Run `scheme` with each agent in its own process.

    `endpoint` is where this process listens (default: a free port on 127.0.0.1). Agents named
    in `external` are not started here: someone runs `activeobs agent --spec SPEC --agent NAME`
    for them, on this host or another that reaches `endpoint`; the launcher waits for them.
    `before_call(launch, agent, n)` is a hook for fault-injection tests."""
    from activeobs.transport.hosting import LivelinessWatch, open_session

    if scheme == "oracle":
        raise ActiveObsError("the oracle reads ground truth: it runs in-process only")
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "logs").mkdir(exist_ok=True)
    spec = LaunchSpec(
        scenario_json=scenario.model_dump_json(by_alias=True),
        scheme=scheme,
        seed=scenario.seed if seed is None else seed,
        endpoint=endpoint or f"tcp/127.0.0.1:{free_port()}",
        store_dir=str(workdir / "store"),
        transport_file=str(transport_file.resolve()) if transport_file is not None else "",
    )
    spec_path = workdir / "spec.json"
    spec_path.write_bytes(msgspec.json.encode(spec))
    launch = Launch(spec, workdir)
    session = open_session(transport_config(spec, listen=True))
    watcher = LivelinessWatch(session, spec.site, spec.robot, launch.gone.add)
    try:

        def host(agents: list[Agent]) -> list[Agent]:
            out: list[Agent] = []
            for agent in agents:
                if isinstance(agent, SkillServer):
                    out.append(agent)  # the robot stays with the simulator
                    continue
                command = [
                    sys.executable,
                    "-m",
                    "activeobs.distributed.agent_process",
                    "--spec",
                    str(spec_path),
                    "--agent",
                    agent.name,
                ]
                proc = AgentProcess(agent.name, command, workdir / "logs" / f"{agent.name}.log")
                launch.processes[agent.name] = proc
                if agent.name in external:
                    proc.external = True
                else:
                    proc.start()
                hook = None
                if before_call is not None:
                    hook = lambda name, n: before_call(launch, name, n)  # noqa: E731
                out.append(
                    RemoteAgent(
                        agent.name,
                        SupervisedChannel(
                            launch, session, agent.name, timeout_s=call_timeout_s, before_call=hook
                        ),
                    )
                )
            wait_alive(
                session,
                launch,
                set(launch.processes),
                timeout_s=wait_external_s if external else 120.0,
            )
            marks.append(time.monotonic())
            return out

        marks = [time.monotonic()]
        artifacts = run_scenario(scenario, scheme, seed=spec.seed, host=host)
        launch.startup_s = marks[1] - marks[0]
        launch.run_s = time.monotonic() - marks[1]
        return artifacts, launch
    finally:
        for proc in launch.processes.values():
            proc.stop()
        watcher.close()
        session.close()
