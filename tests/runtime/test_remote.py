"""Agents behind hosts give the same run as agents in-process, message for message."""

from __future__ import annotations

import pytest

from activeobs.core.clock import VirtualClock
from activeobs.experiments.run import RunContext, run_scenario
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import InProcessBus
from activeobs.runtime.messages import MessageError, ScheduleRelease
from activeobs.runtime.remote import (
    AgentHost,
    HostRequest,
    LocalChannel,
    RemoteAgent,
    RemoteAgentError,
    decode_request,
    encode_request,
    hosted,
)
from activeobs.runtime.skill_server import SkillServer
from activeobs.scenario.schema import Scenario


@pytest.mark.parametrize("scheme", ["active", "reactive"])
def test_hosted_agents_give_the_same_trace(library_scenario: Scenario, scheme: str) -> None:
    context = RunContext.for_scenario(library_scenario)
    local = run_scenario(library_scenario, scheme, context=context)
    remote = run_scenario(
        library_scenario,
        scheme,
        context=context,
        host=lambda agents: hosted(agents, lambda a: isinstance(a, SkillServer)),
    )
    assert remote.trace == local.trace
    assert remote.metrics == local.metrics


class _Echo(Agent):
    def on_start(self) -> None:
        self.subscribe("ping", lambda e: self.publish("pong", e.payload))
        self.subscribe("boom", lambda e: 1 / 0)


def _wired() -> tuple[InProcessBus, RemoteAgent, list[str]]:
    clock = VirtualClock()
    bus = InProcessBus(clock)
    seen: list[str] = []
    bus.subscribe("pong", lambda e: seen.append(e.sender), subscriber="test")
    remote = RemoteAgent("echo", LocalChannel(AgentHost(_Echo("echo"))))
    remote.attach(bus, clock)
    remote.start()
    bus.dispatch()
    return bus, remote, seen


def test_a_hosted_agent_publishes_under_its_own_name() -> None:
    bus, _, seen = _wired()
    bus.publish("ping", ScheduleRelease("r", 0.0), sender="test")
    bus.dispatch()
    assert seen == ["echo"]


def test_an_exception_in_a_hosted_agent_names_it() -> None:
    bus, _, _ = _wired()
    bus.publish("boom", ScheduleRelease("r", 0.0), sender="test")
    with pytest.raises(Exception, match=r"echo.*ZeroDivisionError"):
        bus.dispatch()


def test_a_repeated_call_gets_the_same_reply_without_running_twice() -> None:
    host = AgentHost(_Echo("echo"))
    start = encode_request(HostRequest(1, "start", 0.0))
    assert host.handle_bytes(start) == host.handle_bytes(start)
    assert len(host._bus.patterns) == 2  # started once, not twice


def test_bad_host_requests_are_rejected() -> None:
    with pytest.raises(MessageError, match="undecodable"):
        decode_request(b"\x00\x01garbage")
    old = encode_request(HostRequest(1, "start", 0.0, schema_version=0))
    with pytest.raises(MessageError, match="schema version 0"):
        decode_request(old)
    host = AgentHost(_Echo("echo"))
    with pytest.raises(RemoteAgentError):
        remote = RemoteAgent("echo", LocalChannel(host))
        clock = VirtualClock()
        remote.attach(InProcessBus(clock), clock)
        remote._call("dance")
