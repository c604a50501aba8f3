"""One agent in its own process, served to the runtime that owns the clock.

    python -m activeobs.distributed.agent_process --spec SPEC.json --agent knowledge

It announces itself over Zenoh (a liveliness token) and answers calls there as queries; a
process the launcher starts on its own host is given `--call-socket`, the launcher's Unix
socket, and answers its calls there instead (`activeobs.distributed.call_socket`).

The spec (written by the launcher, or by hand for an agent on another host) says which scenario,
scheme and seed, and how to reach the others. The process builds only its own agent, and
journals every call it handles under the spec's store folder; a process started after one was
killed replays that journal first and so carries on where the last one stopped.

It exits when the runtime says stop, on SIGTERM or SIGINT, or when the launcher that started it
is gone.
"""

from __future__ import annotations

import argparse
import os
import re
import secrets
import signal
import sys
import threading
import time
from pathlib import Path
from types import FrameType

import msgspec

from activeobs.core.errors import ActiveObsError
from activeobs.distributed.spec import LaunchSpec, build_named_agent, transport_config
from activeobs.runtime.durable import CallJournal, durable_host
from activeobs.runtime.remote import AgentHost, HostService, ReplayError

POLL_S = 0.05
_INCARNATION = re.compile(r"[A-Za-z0-9_-]{1,64}")  # one zenoh key chunk


def make_host(spec: LaunchSpec, agent_name: str) -> AgentHost:
    """The agent, built alone, behind a host that journals; resumed if the journal has calls."""
    agent = build_named_agent(spec, agent_name)
    # Before the journal's replay, which may plan too; the helper starts while we go on.
    agent.warm_up()
    journal = CallJournal(
        Path(spec.store_dir) / f"{agent_name}.sqlite", run_id=spec.run_id, agent=agent_name
    )
    started = time.monotonic()
    host = durable_host(agent, journal)
    if host.calls_handled:
        print(
            f"{agent_name}: replayed {host.calls_handled} journaled call(s) in "
            f"{time.monotonic() - started:.3f} s",
            flush=True,
        )
    return host


def serve(
    spec: LaunchSpec,
    agent_name: str,
    transport_file: str = "",
    incarnation: str = "",
    call_socket: str = "",
) -> int:
    from activeobs.distributed.call_socket import LinkServer
    from activeobs.transport.hosting import ZenohHostServer, open_session

    done = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        done.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    parent = os.getppid()
    started = time.monotonic()
    print(
        f"{agent_name}: pid {os.getpid()}, incarnation {incarnation or '(none given)'}", flush=True
    )
    host = make_host(spec, agent_name)
    service = HostService(host)
    incarnation = incarnation or secrets.token_hex(4)
    # Linked before the token says this incarnation is up: the launcher's first call finds it.
    link = None
    if call_socket:
        try:
            link = LinkServer(call_socket, service, incarnation=incarnation)
        except OSError as exc:
            raise ActiveObsError(f"--call-socket {call_socket}: {exc.strerror or exc}") from None
    session = open_session(transport_config(spec, listen=False, transport_file=transport_file))
    server = ZenohHostServer(
        session, spec.site, spec.robot, service, incarnation=incarnation, queries=link is None
    )
    print(
        f"{agent_name}: up in {time.monotonic() - started:.2f} s ({time.process_time():.2f} s "
        "CPU since the process started)",
        flush=True,
    )
    serving_cpu_s = time.process_time()
    try:
        while not done.is_set():
            if service.stop_answered.is_set() or (spec.exit_with_parent and os.getppid() != parent):
                break
            if service.failure:
                print(f"{agent_name}: cannot go on: {service.failure}", file=sys.stderr)
                return 1
            if link is not None and link.closed.is_set():
                # The launcher dropped this incarnation (or is gone): a successor takes over.
                print(f"{agent_name}: the launcher closed the call socket", file=sys.stderr)
                return 1
            done.wait(POLL_S)
    finally:
        if link is not None:
            link.close()
        server.close()
        session.close()
        # For the benchmark: what serving the calls cost this process.
        print(
            f"{agent_name}: handled {host.calls_handled} call(s) in {service.handling_s:.3f} s, "
            f"with {time.process_time() - serving_cpu_s:.3f} s CPU in all",
            flush=True,
        )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", required=True, type=Path, help="launch spec (JSON)")
    parser.add_argument("--agent", required=True, help="name of the agent to run")
    parser.add_argument("--transport-config", default="", help="this host's transport config")
    parser.add_argument(
        "--incarnation", default="", help="a name for this start of the agent (default: random)"
    )
    parser.add_argument(
        "--call-socket", default="", help="the launcher's Unix socket for calls (on its host)"
    )
    args = parser.parse_args(argv)
    if args.incarnation and not _INCARNATION.fullmatch(args.incarnation):
        print(
            f"--incarnation {args.incarnation!r}: expected letters, digits, '-' or '_'",
            file=sys.stderr,
        )
        return 2
    try:
        spec = msgspec.json.decode(args.spec.read_bytes(), type=LaunchSpec)
    except (OSError, msgspec.DecodeError, msgspec.ValidationError) as exc:
        print(f"{args.spec}: not a launch spec: {exc}", file=sys.stderr)
        return 2
    try:
        return serve(spec, args.agent, args.transport_config, args.incarnation, args.call_socket)
    except (ActiveObsError, ReplayError) as exc:
        print(f"{args.agent}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
