"""`activeobs launch`: the simulator and the runtime in this process, every agent in its own.

The runtime keeps the clock and sequences every message (see `activeobs.runtime.remote`), so
the run is the in-process run of the same seed, message for message.

Calls. The launcher's own processes get their calls over a Unix socket in the work directory
(`activeobs.distributed.call_socket`); agents started elsewhere, or all with `calls="zenoh"`,
as Zenoh queries. Either way the same requests, replies, journals and supervision.

Supervision. Each start of an agent's process is an incarnation with a name of its own, in its
liveliness token and in every reply (`activeobs.transport.hosting`). A call whose host does not
answer acceptably (the process died, the call timed out, or the reply was malformed) is a host
failure: the launcher kills what is left of that process, starts a new incarnation, waits for
its token and repeats the call. Every host journals the calls it handled (`runtime.durable`), so
the new incarnation replays them and answers the repeated call as its predecessor would have.
Only the launcher's own processes are restarted; an agent started elsewhere (`external`) is
waited for until a new incarnation of it appears.

Everything the options say is checked before anything starts (`check_options`). Without a
transport config, the launcher makes one with a fresh password in the work directory (readable
only by the user): a process that cannot read it cannot join the run (docs/distributed.md).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import msgspec

from activeobs.core.errors import ActiveObsError
from activeobs.distributed.forkserver import ForkServer
from activeobs.distributed.spec import ROBOT, LaunchSpec, hosted_agent_names, transport_config
from activeobs.runtime.remote import HostReply, HostRequest, encode_request, state_only

if TYPE_CHECKING:
    import zenoh

    from activeobs.distributed.call_socket import CallListener, SocketCall
    from activeobs.experiments.run import RunArtifacts
    from activeobs.runtime.agent import Agent
    from activeobs.scenario.schema import Scenario
    from activeobs.transport.hosting import HostWatch, PendingCall
    from activeobs.world.pose import Pose2D

CALL_PATHS = ("socket", "zenoh")  # how the runtime reaches the agent processes it starts
MAX_ATTEMPTS = 4  # tries of one call (the first and three repeats after host failures)
MAX_STARTS = 3  # starts of one incarnation that die before they are up
START_TIMEOUT_S = 60.0  # from a process's start to its token
STOP_GRACE_S = 2.0  # after the run: time for the agents to exit on their own
TERM_GRACE_S = 1.0  # after SIGTERM, before SIGKILL


class LaunchOptionError(ActiveObsError):
    """An option of `launch` that cannot work; one line, said before anything starts."""


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass(frozen=True)
class FaultHooks:
    """Fault injection, for tests: called at these points of a launch, never otherwise.

    `before_call(launch, agent, call_id)` before a call is sent; `after_send` right after (the
    host may be handling it); `after_spawn(launch, agent, start)` right after a process start;
    `reply(agent, call_id, data)` may replace the bytes of a reply before they are read."""

    before_call: Callable[[Launch, str, int], None] | None = None
    after_send: Callable[[Launch, str, int], None] | None = None
    after_spawn: Callable[[Launch, str, int], None] | None = None
    reply: Callable[[str, int, bytes], bytes] | None = None


@dataclass
class AgentProcess:
    name: str
    argv: list[str]  # for `activeobs.distributed.agent_process.main`
    log_path: Path
    forks: ForkServer | None = None  # what starts the process (None: started elsewhere)
    pid: int | None = None
    starts: int = 0
    incarnation: str = ""
    started_at: float = 0.0  # time.monotonic() of the last start
    external: bool = False  # started by someone else, maybe on another host

    def start(self) -> None:
        if self.forks is None:
            raise RuntimeError(f"agent {self.name!r} is not started here")
        self.starts += 1
        self.started_at = time.monotonic()
        self.incarnation = f"{self.starts}-{secrets.token_hex(3)}"
        with self.log_path.open("ab") as log:
            log.write(f"--- start {self.starts}, incarnation {self.incarnation}\n".encode())
        self.pid = self.forks.spawn(
            [*self.argv, "--incarnation", self.incarnation], str(self.log_path)
        )

    def alive(self) -> bool:
        return self._code() is None and self.pid is not None

    def _code(self) -> int | None:
        if self.forks is None or self.pid is None:
            return None
        return self.forks.exit_code(self.pid)

    def exit_reason(self) -> str:
        """Why the process is not running ("" while it runs)."""
        if self.pid is None:
            return "not started"
        code = self._code()
        if code is None:
            return ""
        if code < 0:
            return f"its process was killed by {signal.Signals(-code).name}"
        return f"its process exited with code {code}"

    def kill(self) -> None:
        """SIGKILL the agent's process (only it: as a crash would)."""
        if self.pid is not None and self.forks is not None and self.alive():
            with contextlib.suppress(ProcessLookupError):  # it exited meanwhile
                os.kill(self.pid, signal.SIGKILL)
            if not self.forks.wait(self.pid, timeout_s=10.0):
                raise ActiveObsError(f"agent {self.name!r}: process {self.pid} survived SIGKILL")

    def signal_group(self, signum: signal.Signals) -> None:
        """Signal the agent and whatever it started (its session: see the fork server)."""
        if self.pid is not None and self.alive():
            with contextlib.suppress(ProcessLookupError):  # it exited meanwhile
                os.killpg(self.pid, signum)

    def log_tail(self, chars: int = 1500) -> str:
        if not self.log_path.is_file():
            return ""
        return self.log_path.read_text(errors="replace")[-chars:]


@dataclass
class Launch:
    """A running set of agent processes and what the launcher knows of them."""

    spec: LaunchSpec
    workdir: Path
    faults: FaultHooks = field(default_factory=FaultHooks)
    wait_external_s: float = 300.0
    processes: dict[str, AgentProcess] = field(default_factory=dict)
    restarts: list[str] = field(default_factory=list)  # one entry per restart, in order
    restart_reasons: list[str] = field(default_factory=list)
    recovery_s: list[float] = field(default_factory=list)  # failure seen -> new incarnation up
    rejected: list[str] = field(default_factory=list)  # replies not used, and why
    startup_s: float = 0.0  # wall time from the launch's start to every agent up
    run_s: float = 0.0  # wall time of the run itself, once every agent was reachable
    calls: int = 0  # lockstep calls made
    socket_calls: int = 0  # of them, on the call socket (the others: Zenoh queries)
    deferred: int = 0  # deliveries held back and sent with a later call
    resent: int = 0  # queries sent again because they found no route to a live host yet
    watch: HostWatch | None = None
    listener: CallListener | None = None  # the call socket of our own processes (None: zenoh)

    def kill(self, agent: str) -> None:
        """SIGKILL an agent's process (for fault-injection tests)."""
        self.processes[agent].kill()

    def up_s(self) -> dict[str, float]:
        """For each agent of ours: seconds from the start of its current process to its token."""
        watch = self._watch()
        return {
            name: watch.seen_at[(name, proc.incarnation)] - proc.started_at
            for name, proc in self.processes.items()
            if (name, proc.incarnation) in watch.seen_at and not proc.external
        }

    def spawn(self, name: str) -> None:
        proc = self.processes[name]
        proc.start()
        if self.faults.after_spawn is not None:
            self.faults.after_spawn(self, name, proc.starts)

    def wait_up(self, names: list[str], *, timeout_s: float = START_TIMEOUT_S) -> None:
        """Until every agent in `names` has its current incarnation's token (external ones:
        any incarnation). A process of ours that dies before it is up is started again, at
        most MAX_STARTS times in a row."""
        for name in names:
            if self.processes[name].external:
                self._wait_external(name, timeout_s)
            else:
                self._wait_own(name, timeout_s)

    def _wait_external(self, name: str, timeout_s: float) -> None:
        watch = self._watch()
        if not watch.wait(lambda: bool(watch.alive(name)), timeout_s=timeout_s, abort=_never):
            raise ActiveObsError(
                f"agent {name!r} (external) not reachable after {timeout_s:.0f} s: run "
                f"`activeobs agent --spec {self.workdir / 'spec.json'} --agent {name}` where it "
                "should run (wrong credentials look exactly like this)"
            )

    def _wait_own(self, name: str, timeout_s: float) -> None:
        from activeobs.transport.hosting import HostFailedError

        watch, proc = self._watch(), self.processes[name]
        for start in range(1, MAX_STARTS + 1):
            try:
                if not watch.wait(
                    lambda: proc.incarnation in watch.alive(name),
                    timeout_s=timeout_s,
                    abort=proc.exit_reason,
                ):
                    raise ActiveObsError(
                        f"agent {name!r} not up {timeout_s:.0f} s after its start; its log "
                        f"({proc.log_path}) ends:\n{proc.log_tail()}"
                    )
                if self.listener is not None and not self.listener.wait(
                    name, proc.incarnation, timeout_s=timeout_s, abort=proc.exit_reason
                ):
                    raise ActiveObsError(
                        f"agent {name!r} announced itself but did not connect to the call "
                        f"socket {self.listener.path}; its log ({proc.log_path}) ends:\n"
                        f"{proc.log_tail()}"
                    )
                return
            except HostFailedError as died:
                if start == MAX_STARTS:
                    raise ActiveObsError(
                        f"agent {name!r} died before it was up, {MAX_STARTS} times in a row "
                        f"({died}); its log ({proc.log_path}) ends:\n{proc.log_tail()}"
                    ) from None
                self.restarts.append(name)
                self.restart_reasons.append(f"{name}: {died} before it was up")
                self.spawn(name)

    def recover(self, name: str, reason: str) -> None:
        """After a host failure: a new incarnation, up (or, external, waited for)."""
        proc = self.processes[name]
        watch = self._watch()
        if proc.external:
            if watch.alive(name):
                time.sleep(0.2)  # it is there but failed the call: a moment, then repeat
                return
            if not watch.wait(
                lambda: bool(watch.alive(name)), timeout_s=self.wait_external_s, abort=_never
            ):
                raise ActiveObsError(
                    f"agent {name!r} (external) failed ({reason}) and did not come back "
                    f"within {self.wait_external_s:.0f} s"
                )
            return
        began = time.monotonic()
        proc.kill()
        if self.listener is not None:
            self.listener.drop(name, proc.incarnation)
        self.restarts.append(name)
        self.restart_reasons.append(f"{name}: {reason}")
        self.spawn(name)
        self.wait_up([name])
        self.recovery_s.append(time.monotonic() - began)

    def shutdown(self, *, grace_s: float) -> None:
        """Every process of ours gone: `grace_s` to exit on its own, then SIGTERM, then
        SIGKILL, to its whole process group (the agent and any planner it runs)."""
        ours = [p for p in self.processes.values() if p.pid is not None]
        deadline = time.monotonic() + grace_s
        while any(p.alive() for p in ours) and time.monotonic() < deadline:
            time.sleep(0.02)
        for signum, wait_s in ((signal.SIGTERM, TERM_GRACE_S), (signal.SIGKILL, 5.0)):
            left = [p for p in ours if p.alive()]
            for proc in left:
                proc.signal_group(signum)
            deadline = time.monotonic() + wait_s
            while any(p.alive() for p in left) and time.monotonic() < deadline:
                time.sleep(0.02)

    def _watch(self) -> HostWatch:
        if self.watch is None:
            raise RuntimeError("the launch has no session yet")
        return self.watch


def _never() -> str:
    return ""


class SupervisedChannel:
    """A host channel that survives its host: on a host failure, the launcher starts a new
    incarnation (`Launch.recover`) and the call is repeated, at most MAX_ATTEMPTS times."""

    def __init__(
        self, launch: Launch, session: zenoh.Session, name: str, *, timeout_s: float
    ) -> None:
        from activeobs.transport.hosting import host_key, host_querier

        self._launch = launch
        self._name = name
        self._key = host_key(launch.spec.site, launch.spec.robot, name)
        self._timeout_s = timeout_s
        self._proc = launch.processes[name]
        self._listener = None if self._proc.external else launch.listener
        # Declared once: the key, target and routes are not set up again on every call.
        self._querier = (
            host_querier(session, self._key, timeout_s) if self._listener is None else None
        )

    def close(self) -> None:
        if self._querier is not None:
            self._querier.undeclare()

    def begin(self, request: HostRequest) -> Callable[[], HostReply]:
        from activeobs.transport.hosting import HostFailedError

        launch, name, faults = self._launch, self._name, self._launch.faults
        data = encode_request(request)
        launch.calls += 1
        launch.socket_calls += self._listener is not None
        launch.deferred += len(request.deferred)
        if faults.before_call is not None:
            faults.before_call(launch, name, request.call_id)
        pending = self._send(data)
        if faults.after_send is not None:
            faults.after_send(launch, name, request.call_id)

        def finish() -> HostReply:
            nonlocal pending
            failures: list[str] = []
            while True:
                try:
                    reply, _ = pending.wait(
                        request,
                        name,
                        accept=self._accept,
                        gone=self._gone,
                        rejected=launch.rejected.append,
                        tamper=self._tamper(request.call_id),
                    )
                    launch.resent += pending.resent
                    return reply
                except HostFailedError as failure:
                    launch.resent += pending.resent
                    failures.append(str(failure))
                    if len(failures) >= MAX_ATTEMPTS:
                        raise ActiveObsError(
                            f"agent {name!r} failed call {request.call_id} ({request.kind}) "
                            f"{len(failures)} times: {'; '.join(failures)}"
                        ) from None
                    launch.recover(name, f"call {request.call_id}: {failure}")
                    pending = self._send(data)  # the same call again

        return finish

    def _send(self, data: bytes) -> PendingCall | SocketCall:
        from activeobs.distributed.call_socket import SocketCall
        from activeobs.transport.hosting import PendingCall

        if self._listener is not None:
            incarnation = self._proc.incarnation
            link = self._listener.link(self._name, incarnation)
            return SocketCall(link, incarnation, data, self._timeout_s)
        assert self._querier is not None
        return PendingCall(self._querier, self._key, data, self._timeout_s)

    def _accept(self, incarnation: str) -> str:
        proc = self._proc
        if proc.external or incarnation == proc.incarnation:
            return ""
        return f"a reply from incarnation {incarnation!r}, not from {proc.incarnation!r}"

    def _gone(self) -> str:
        proc = self._proc
        if proc.external:
            alive = self._launch._watch().alive(self._name)
            return "" if alive else "no incarnation of it is announced"
        reason = proc.exit_reason()
        if not reason and proc.incarnation not in self._launch._watch().alive(self._name):
            reason = f"incarnation {proc.incarnation} left (its token is gone)"
        return reason

    def _tamper(self, call_id: int) -> Callable[[bytes], bytes] | None:
        hook = self._launch.faults.reply
        if hook is None:
            return None
        name = self._name
        return lambda data: hook(name, call_id, data)


def check_options(
    scenario: Scenario,
    scheme: str,
    *,
    endpoint: str | None,
    external: frozenset[str],
    transport_file: Path | None,
) -> str:
    """Raise LaunchOptionError (one line) or TransportConfigError (a config file's problems)
    for options that cannot work: before anything is started. Returns the endpoint to listen
    on (by default a free loopback port, `tls/` if the transport config has TLS)."""
    from activeobs.schemes.registry import get_scheme
    from activeobs.transport.config import load_transport_config, parse_endpoint
    from activeobs.transport.errors import TransportConfigError

    chosen = get_scheme(scheme)  # an unknown scheme is an ActiveObsError naming the known ones
    if chosen.reads_ground_truth:
        raise LaunchOptionError(
            f"--scheme {scheme}: it reads ground truth: it runs in-process only"
        )
    spec = LaunchSpec(scenario.model_dump_json(by_alias=True), scheme, scenario.seed)
    names = hosted_agent_names(spec)
    unknown = sorted(external - set(names))
    if unknown:
        why = (
            "the robot bridge stays with the simulator"
            if unknown == [ROBOT]
            else f"no such agent; agents: {', '.join(names)}"
        )
        raise LaunchOptionError(f"--external {','.join(unknown)}: {why}")
    base = None
    if transport_file is not None:
        base = load_transport_config(transport_file)  # TransportConfigError lists the file's lines
    if endpoint is None:
        protocol = "tls" if base is not None and base.tls is not None else "tcp"
        chosen_endpoint = f"{protocol}/127.0.0.1:{free_port()}"
    else:
        chosen_endpoint = endpoint
        try:
            parsed = parse_endpoint(endpoint)
        except ValueError as exc:
            raise LaunchOptionError(f"--endpoint {exc}") from None
        if parsed.port == 0:
            raise LaunchOptionError(f"--endpoint {endpoint!r}: agents cannot connect to port 0")
        if not parsed.is_loopback and (base is None or not base.allow_remote):
            raise LaunchOptionError(
                f"--endpoint {endpoint!r} listens beyond this host: give a --transport-config "
                "with allow_remote: true (and TLS and auth: see docs/distributed.md)"
            )
    checked = msgspec.structs.replace(
        spec,
        endpoint=chosen_endpoint,
        transport_file=str(transport_file) if transport_file is not None else "",
    )
    for listen in (True, False):
        try:
            transport_config(checked, listen=listen)
        except TransportConfigError as exc:
            what = f"--endpoint {endpoint!r}" if endpoint is not None else "--transport-config"
            raise LaunchOptionError(f"{what}: {'; '.join(exc.problems)}") from None
    return chosen_endpoint


def write_credentials(folder: Path) -> Path:
    """A transport config with user/password authentication and a fresh random password, in
    `folder` (made readable only by this user); returns its path."""
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    folder.chmod(0o700)
    users = folder / "users.txt"
    config = folder / "transport.yaml"
    _write_private(users, f"activeobs:{secrets.token_urlsafe(32)}\n")
    _write_private(config, "auth: {user: activeobs, credentials_file: users.txt}\n")
    return config


def _write_private(path: Path, text: str) -> None:
    path.unlink(missing_ok=True)  # a file someone else could read: not reused
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w", encoding="utf-8") as out:
        out.write(text)


def launch_run(
    scenario: Scenario,
    scheme: str,
    *,
    workdir: Path,
    seed: int | None = None,
    call_timeout_s: float = 20.0,
    faults: FaultHooks | None = None,
    endpoint: str | None = None,
    external: frozenset[str] = frozenset(),
    wait_external_s: float = 300.0,
    transport_file: Path | None = None,
    on_up: Callable[[Launch], None] | None = None,
    calls: str = "socket",
) -> tuple[RunArtifacts, Launch]:
    """Run `scheme` with each agent in its own process.

    `endpoint` is where this process listens (default: a free port on 127.0.0.1). Agents named
    in `external` are not started here: someone runs `activeobs agent --spec SPEC --agent NAME`
    for them, on this host or another that reaches `endpoint`; the launcher waits for them.
    Without `transport_file`, authentication is on with a password made for this run.
    `on_up(launch)` is called once every agent is up, before the run starts. `calls`: how the
    runtime reaches the processes it starts, "socket" (a Unix socket in `workdir`) or "zenoh"
    (queries, as it reaches the external agents)."""
    from activeobs.distributed.call_socket import SOCKET_NAME, CallListener
    from activeobs.experiments.run import RunContext, run_scenario
    from activeobs.runtime.remote import RemoteAgent
    from activeobs.transport.hosting import HostWatch, open_session

    if calls not in CALL_PATHS:
        raise LaunchOptionError(f"calls={calls!r}: expected one of {', '.join(CALL_PATHS)}")
    listen_on = check_options(
        scenario, scheme, endpoint=endpoint, external=external, transport_file=transport_file
    )
    began = time.monotonic()
    # First: its imports overlap with everything this process does until the agents start.
    forks = ForkServer(domains=(scenario.domain,))
    launch: Launch | None = None
    session: zenoh.Session | None = None
    channels: list[SupervisedChannel] = []
    clean = False
    try:
        try:
            workdir.mkdir(mode=0o700, parents=True, exist_ok=True)
            (workdir / "logs").mkdir(exist_ok=True)
        except OSError as exc:
            raise ActiveObsError(f"work directory {workdir}: {exc.strerror}") from None
        if transport_file is None:
            transport_file = write_credentials(workdir / "auth")
        spec = LaunchSpec(
            scenario_json=scenario.model_dump_json(by_alias=True),
            scheme=scheme,
            seed=scenario.seed if seed is None else seed,
            endpoint=listen_on,
            store_dir=str((workdir / "store").resolve()),
            transport_file=str(transport_file.resolve()),
            run_id=secrets.token_hex(8),
        )
        spec_path = workdir / "spec.json"
        spec_path.write_bytes(msgspec.json.encode(spec))
        launch = Launch(spec, workdir, faults or FaultHooks(), wait_external_s)
        session = open_session(transport_config(spec, listen=True))
        launch.watch = HostWatch(session, spec.site, spec.robot)
        if calls == "socket" and len(external) < len(hosted_agent_names(spec)):
            try:
                launch.listener = CallListener.in_folder(workdir)
            except OSError as exc:
                raise ActiveObsError(
                    f"call socket {workdir / SOCKET_NAME}: {exc.strerror or exc}"
                ) from None
        for name in hosted_agent_names(spec):
            argv = ["--spec", str(spec_path), "--agent", name]
            log = workdir / "logs" / f"{name}.log"
            if name in external:
                proc = AgentProcess(name, argv, log, external=True)
            else:
                if launch.listener is not None:
                    argv += ["--call-socket", str(launch.listener.path)]
                proc = AgentProcess(name, argv, log, forks=forks)
            launch.processes[name] = proc
        # Started before this process builds its own copy of the run: they overlap.
        for name, proc in launch.processes.items():
            if not proc.external:
                launch.spawn(name)
        up_at: list[float] = []
        # The simulator's, and the map services on its path planner: what a travel watch reads.
        context = RunContext.for_scenario(scenario)

        def travel(start: Pose2D, goal: Pose2D) -> float:
            return context.services.travel_s(start, goal)

        def stand_in(name: str) -> Agent | None:
            if name not in launch.processes:
                return None  # the robot stays with the simulator
            assert session is not None
            channel = SupervisedChannel(launch, session, name, timeout_s=call_timeout_s)
            channels.append(channel)
            return RemoteAgent(name, channel, hold_back=state_only, travel=travel)

        def host(agents: list[Agent]) -> list[Agent]:
            out = [a if isinstance(a, RemoteAgent) else stand_in(a.name) or a for a in agents]
            launch.wait_up(
                [n for n, p in launch.processes.items() if not p.external]
                + [n for n, p in launch.processes.items() if p.external],
                timeout_s=wait_external_s if external else START_TIMEOUT_S,
            )
            up_at.append(time.monotonic())
            launch.startup_s = up_at[0] - began
            if on_up is not None:
                on_up(launch)
            return out

        artifacts = run_scenario(
            scenario, scheme, seed=spec.seed, context=context, host=host, remote=stand_in
        )
        launch.run_s = time.monotonic() - up_at[0]
        clean = True
        return artifacts, launch
    finally:
        # After a run every agent got `stop` and exits by itself; otherwise no waiting.
        if launch is not None:
            launch.shutdown(grace_s=STOP_GRACE_S if clean else 0.0)
            if launch.watch is not None:
                launch.watch.close()
            if launch.listener is not None:
                launch.listener.close()
        for channel in channels:
            channel.close()
        forks.close()
        if session is not None:
            session.close()
