"""One agent in its own process, served over Zenoh to the runtime that owns the clock.

    python -m activeobs.distributed.agent_process --spec SPEC.json --agent knowledge

The spec (written by the launcher, or by hand for an agent on another host) says which scenario,
scheme and seed, and how to reach the others. The knowledge agent keeps its base in SQLite
under the spec's store folder, so a restarted process carries on where the last one stopped.
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from pathlib import Path

import msgspec

from activeobs.agents.knowledge import KnowledgeAgent
from activeobs.core.errors import ActiveObsError
from activeobs.distributed.durable import DurableKnowledgeHost
from activeobs.distributed.spec import LaunchSpec, build_named_agent, transport_config
from activeobs.knowledge.base import KnowledgeBase
from activeobs.knowledge.store import KnowledgeStore
from activeobs.runtime.remote import AgentHost


def make_host(spec: LaunchSpec, agent_name: str) -> AgentHost:
    agent = build_named_agent(spec, agent_name)
    if not isinstance(agent, KnowledgeAgent):
        return AgentHost(agent)
    decay = agent.kb.decay

    def rebuild(kb: KnowledgeBase | None) -> KnowledgeAgent:
        return agent if kb is None else agent.with_base(kb)

    store = KnowledgeStore(Path(spec.store_dir) / f"{agent_name}.sqlite")
    return DurableKnowledgeHost.open(rebuild, store, decay)


def serve(spec: LaunchSpec, agent_name: str, transport_file: str = "") -> int:
    from activeobs.transport.hosting import ZenohHostServer, open_session

    host = make_host(spec, agent_name)
    session = open_session(transport_config(spec, listen=False, transport_file=transport_file))
    server = ZenohHostServer(session, spec.site, spec.robot, host)
    parent = os.getppid()
    done = threading.Event()
    try:
        # Serve until the runtime says stop, or the launcher that started us is gone.
        while not done.is_set():
            if host.stopped or (spec.exit_with_parent and os.getppid() != parent):
                break
            time.sleep(0.05)
    finally:
        server.close()
        session.close()
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", required=True, type=Path, help="launch spec (JSON)")
    parser.add_argument("--agent", required=True, help="name of the agent to run")
    parser.add_argument("--transport-config", default="", help="this host's transport config")
    args = parser.parse_args(argv)
    try:
        spec = msgspec.json.decode(args.spec.read_bytes(), type=LaunchSpec)
    except (OSError, msgspec.DecodeError, msgspec.ValidationError) as exc:
        print(f"{args.spec}: not a launch spec: {exc}", file=sys.stderr)
        return 2
    try:
        return serve(spec, args.agent, args.transport_config)
    except ActiveObsError as exc:
        print(str(exc), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
