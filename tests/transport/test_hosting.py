"""Agent hosts over Zenoh: incarnations, and replies that cannot be used (loopback)."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import pytest

pytest.importorskip("zenoh")

import zenoh

from activeobs.runtime.agent import Agent
from activeobs.runtime.remote import AgentHost, HostRequest, encode_request
from activeobs.transport.config import TransportConfig
from activeobs.transport.hosting import (
    HostFailedError,
    HostWatch,
    PendingCall,
    ZenohHostServer,
    host_key,
    host_querier,
    open_session,
    token_key,
)
from tests.transport.conftest import CONNECT_TIMEOUT_S, free_port

SITE, ROBOT = "lib", "r1"


@dataclass
class Net:
    runtime: zenoh.Session  # the launcher's side: listens
    port: int
    others: list[zenoh.Session]

    def peer(self) -> zenoh.Session:
        session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{self.port}",)))
        self.others.append(session)
        return session


@pytest.fixture
def net() -> Iterator[Net]:
    port = free_port()
    runtime = open_session(TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)))
    network = Net(runtime, port, [])
    try:
        yield network
    finally:
        for session in network.others:
            session.close()
        runtime.close()


def _token(session: zenoh.Session, agent: str, incarnation: str) -> zenoh.LivelinessToken:
    return session.liveliness().declare_token(token_key(SITE, ROBOT, agent, incarnation))


def test_a_late_goodbye_of_a_predecessor_is_not_its_successors(net: Net) -> None:
    """The launcher once knew agents by name only: the token of a killed predecessor that
    disappeared after its successor was up passed for the successor's death, and the launcher
    restarted a process nobody had killed. Tokens now name the incarnation."""
    watch = HostWatch(net.runtime, SITE, ROBOT)
    try:
        first, second = net.peer(), net.peer()
        tokens = [_token(first, "knowledge", "1-a"), _token(second, "knowledge", "2-b")]
        assert watch.wait(
            lambda: watch.alive("knowledge") == {"1-a", "2-b"},
            timeout_s=CONNECT_TIMEOUT_S,
            abort=lambda: "",
        )
        first.close()  # the predecessor's goodbye arrives after its successor is up
        net.others.remove(first)
        assert watch.wait(
            lambda: watch.alive("knowledge") == {"2-b"},
            timeout_s=CONNECT_TIMEOUT_S,
            abort=lambda: "",
        )
        assert sorted(watch.seen["knowledge"]) == ["1-a", "2-b"]  # in either order
        assert len(tokens) == 2  # kept: a dropped token is undeclared
        # Waiting for an incarnation that never came is not satisfied by another one.
        assert not watch.wait(
            lambda: "3-c" in watch.alive("knowledge"), timeout_s=0.2, abort=lambda: ""
        )
    finally:
        watch.close()


def test_waiting_for_a_host_stops_as_soon_as_it_is_known_dead(net: Net) -> None:
    watch = HostWatch(net.runtime, SITE, ROBOT)
    try:
        with pytest.raises(HostFailedError, match="exited with code 3"):
            watch.wait(lambda: False, timeout_s=10.0, abort=lambda: "exited with code 3")
    finally:
        watch.close()


def _serve(session: zenoh.Session, agent: str, answer: bytes) -> zenoh.Queryable[None]:
    def reply(query: zenoh.Query) -> None:
        query.reply(query.key_expr, answer, attachment=b"rogue")

    return session.declare_queryable(host_key(SITE, ROBOT, agent), reply)


def _call(net: Net, agent: str, *, timeout_s: float = 2.0) -> tuple[object, list[str]]:
    rejected: list[str] = []
    key = host_key(SITE, ROBOT, agent)
    querier = host_querier(net.runtime, key, timeout_s)
    pending = PendingCall(querier, key, encode_request(HostRequest(1, "start", 0.0)), timeout_s)
    try:
        reply, incarnation = pending.wait(
            HostRequest(1, "start", 0.0),
            agent,
            accept=lambda inc: "",
            gone=lambda: "",
            rejected=rejected.append,
        )
    except HostFailedError as failure:
        return failure, rejected
    finally:
        querier.undeclare()
    return (reply, incarnation), rejected


def _wait_matching(net: Net, agent: str, count: int) -> None:
    """Until `count` queryables answer on the agent's key (the declarations travelled)."""
    import time

    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while time.monotonic() < deadline:
        replies = list(
            net.runtime.get(
                host_key(SITE, ROBOT, agent),
                target=zenoh.QueryTarget.ALL,
                consolidation=zenoh.ConsolidationMode.NONE,
                payload=b"",
                timeout=1.0,
            )
        )
        if len(replies) >= count:
            return
        time.sleep(0.02)
    raise AssertionError(f"fewer than {count} queryables on {agent}")


def test_a_host_that_answers_garbage_fails_the_call_and_does_not_crash(net: Net) -> None:
    rogue = net.peer()
    queryable = _serve(rogue, "probe", b"\x00garbage")
    _wait_matching(net, "probe", 1)
    failure, rejected = _call(net, "probe")
    queryable.undeclare()
    assert isinstance(failure, HostFailedError)
    assert "no acceptable reply" in str(failure) and "does not decode" in str(failure)
    assert len(rejected) == 1 and "'rogue'" in rejected[0]


def test_among_a_rogue_and_the_host_the_host_is_heard(net: Net) -> None:
    rogue, genuine = net.peer(), net.peer()
    queryable = _serve(rogue, "probe", b"\x00garbage")
    server = ZenohHostServer(genuine, SITE, ROBOT, AgentHost(Agent("probe")), incarnation="7-x")
    try:
        _wait_matching(net, "probe", 2)
        answer, rejected = _call(net, "probe")
        assert isinstance(answer, tuple)
        _, incarnation = answer
        assert incarnation == "7-x"
        assert len(rejected) <= 1  # the rogue's, if it came first
    finally:
        queryable.undeclare()
        server.close()


def test_a_call_to_no_host_at_all_fails_at_its_timeout(net: Net) -> None:
    failure, rejected = _call(net, "nobody", timeout_s=0.3)
    assert isinstance(failure, HostFailedError)
    assert rejected == []


def test_a_host_rejects_garbage_and_keeps_serving(net: Net) -> None:
    from activeobs.runtime.remote import decode_reply

    genuine = net.peer()
    server = ZenohHostServer(genuine, SITE, ROBOT, AgentHost(Agent("probe")), incarnation="1-a")
    try:
        _wait_matching(net, "probe", 1)
        replies = list(
            net.runtime.get(host_key(SITE, ROBOT, "probe"), payload=b"\x00not a call", timeout=2)
        )
        assert replies[0].ok is not None
        rejected = decode_reply(replies[0].ok.payload.to_bytes())
        assert rejected.error.startswith("rejected by the host")
        answer, _ = _call(net, "probe")
        assert isinstance(answer, tuple) and answer[0].error == ""  # type: ignore[attr-defined]
    finally:
        server.close()


def test_a_call_ends_when_the_link_to_its_host_closes(net: Net) -> None:
    """The wait is a blocking read of the query's channel, not a poll: when the host's process
    dies (here: its session closes while the call is unanswered), zenoh ends the query and the
    call fails with why the host is gone, long before the call's timeout would say so."""
    doomed = net.peer()
    held: list[zenoh.Query] = []  # kept unanswered: no reply, no end of the query
    queryable = doomed.declare_queryable(host_key(SITE, ROBOT, "probe"), held.append)
    _wait_matching(net, "probe", 1)
    held.clear()  # the probes of _wait_matching
    key = host_key(SITE, ROBOT, "probe")
    querier = host_querier(net.runtime, key, 30.0)
    request = HostRequest(1, "start", 0.0)
    died: list[str] = []
    try:
        pending = PendingCall(querier, key, encode_request(request), 30.0)
        _wait_until(lambda: bool(held))
        queryable.undeclare()
        held.clear()
        doomed.close()  # as when its process is killed: the link closes
        net.others.remove(doomed)
        died.append("its process was killed by SIGKILL")
        with pytest.raises(HostFailedError) as failed:
            pending.wait(
                request,
                "probe",
                accept=lambda inc: "",
                gone=lambda: died[0] if died else "",
                rejected=lambda problem: None,
            )
        assert "killed by SIGKILL" in str(failed.value)
        assert "Timeout" not in str(failed.value)  # zenoh's timeout reply: 30 s later
    finally:
        querier.undeclare()


def _wait_until(ready: Callable[[], bool]) -> None:
    import time

    deadline = time.monotonic() + CONNECT_TIMEOUT_S
    while not ready():
        if time.monotonic() > deadline:
            raise AssertionError("not ready in time")
        time.sleep(0.01)
