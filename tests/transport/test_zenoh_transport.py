"""ZenohTransport on loopback: pub/sub, request/reply, rejection, liveliness, peers."""

from __future__ import annotations

import logging
import threading
from collections.abc import Iterator

import msgspec
import pytest

pytest.importorskip("zenoh")

import zenoh

from activeobs.runtime import topics
from activeobs.runtime.messages import Envelope, ScheduleRelease, StaleFact, encode
from activeobs.transport.config import TransportConfig
from activeobs.transport.errors import (
    HandlerError,
    MatchTimeoutError,
    NoServerError,
    PeerTimeoutError,
    RemoteError,
    RequestTimeoutError,
    TransportClosedError,
    TransportError,
)
from activeobs.transport.inbox import InboxQueue
from activeobs.transport.zenoh_transport import ZenohTransport
from tests.conftest import on
from tests.transport.conftest import (
    CONNECT_TIMEOUT_S,
    ROBOT,
    SITE,
    Pair,
    free_port,
    wait_until,
)

WAIT_S = CONNECT_TIMEOUT_S


def stale(seq: int, *, topic: str = topics.KNOWLEDGE_STALE, sender: str = "knowledge") -> Envelope:
    fact = on(f"book_{seq}", "shelf_1")
    return Envelope(topic, sender, seq, 0.5 * seq, StaleFact(fact, 0.5 * seq, 0.25))


def release(topic: str, sender: str, seq: int) -> Envelope:
    return Envelope(topic, sender, seq, 1.0, ScheduleRelease(f"req_{seq}", 1.0))


@pytest.fixture
def raw(pair: Pair) -> Iterator[zenoh.Session]:
    """A bare zenoh session next to the pair, to put bytes no transport would send."""
    session = zenoh.open(TransportConfig(connect=(f"tcp/127.0.0.1:{pair.port}",)).to_zenoh())
    try:
        assert wait_until(lambda: len(session.info.peers_zid()) >= 1)
        yield session
    finally:
        session.close()  # type: ignore[no-untyped-call]  # untyped in zenoh's stubs


def matched(publisher: zenoh.Publisher) -> bool:
    return bool(publisher.matching_status.matching)  # type: ignore[attr-defined]


# --- publish / subscribe ----------------------------------------------------------------------


def test_pub_sub_round_trip_keeps_values_and_order(pair: Pair) -> None:
    inbox = InboxQueue()
    pair.dialer.subscribe("knowledge/**", inbox, subscriber="observation_decision")
    pair.listener.wait_for_subscribers(topics.KNOWLEDGE_STALE, timeout_s=WAIT_S)
    sent = [stale(i) for i in range(300)]
    for envelope in sent:
        pair.listener.publish(topics.KNOWLEDGE_STALE, envelope)
    assert [inbox.get(timeout_s=WAIT_S) for _ in sent] == sent
    assert pair.dialer.rejected == 0


def test_patterns_select_the_topics_the_bus_would(pair: Pair) -> None:
    exact, prefix, everything = InboxQueue(), InboxQueue(), InboxQueue()
    pair.dialer.subscribe(topics.STEP_STATUS, exact)
    pair.dialer.subscribe("task/**", prefix)
    pair.dialer.subscribe("**", everything)
    sent = ["task/status", topics.task_command("fetch"), "taskx/status", "knowledge/stale"]
    for topic in sent:
        pair.listener.wait_for_subscribers(topic, timeout_s=WAIT_S)
    for seq, topic in enumerate(sent):
        pair.listener.publish(topic, release(topic, "scheduler", seq))
    assert [everything.get(timeout_s=WAIT_S).topic for _ in sent] == sent
    # Each subscription has its own order; nothing orders one against another.
    assert wait_until(lambda: len(prefix) == 2 and len(exact) == 1)
    assert [e.topic for e in prefix.drain()] == sent[:2]
    assert [e.topic for e in exact.drain()] == sent[:1]


def test_another_robot_does_not_hear_this_one(pair: Pair) -> None:
    other = ZenohTransport(
        TransportConfig(connect=(f"tcp/127.0.0.1:{pair.port}",)), SITE, "r2", name="r2"
    )
    try:
        theirs, ours = InboxQueue(), InboxQueue()
        other.subscribe("**", theirs)
        pair.dialer.subscribe("**", ours)
        pair.listener.wait_for_subscribers(topics.STEP_STATUS, timeout_s=WAIT_S)
        other.wait_for_peers(timeout_s=WAIT_S)
        pair.listener.publish(topics.STEP_STATUS, release(topics.STEP_STATUS, "a", 1))
        assert ours.get(timeout_s=WAIT_S).seq == 1
        # r2 subscribes to its own keys only: nothing can match, whatever the timing.
        assert other.keys.pattern_key("**") == "activeobs/lib/r2/**"
        assert len(theirs) == 0
    finally:
        other.close()


def test_subscribers_in_the_same_session_get_messages_too(pair: Pair) -> None:
    inbox = InboxQueue()
    pair.listener.subscribe(topics.TRACE_DECISION, inbox)
    envelope = release(topics.TRACE_DECISION, "scheduler", 7)
    pair.listener.publish(topics.TRACE_DECISION, envelope)
    assert inbox.get(timeout_s=WAIT_S) == envelope


def test_publish_checks_the_envelope_is_addressed_to_the_topic(pair: Pair) -> None:
    with pytest.raises(ValueError, match="addressed to 'knowledge/stale', not to 'plan/sequence'"):
        pair.listener.publish(topics.PLAN_SEQUENCE, stale(1))


def test_closed_subscription_hears_nothing_more(pair: Pair) -> None:
    inbox, tap = InboxQueue(), InboxQueue()
    subscription = pair.dialer.subscribe(topics.STEP_STATUS, inbox)
    pair.dialer.subscribe("**", tap)
    pair.listener.wait_for_subscribers(topics.STEP_STATUS, timeout_s=WAIT_S)
    pair.listener.publish(topics.STEP_STATUS, release(topics.STEP_STATUS, "a", 1))
    assert inbox.get(timeout_s=WAIT_S).seq == 1
    subscription.close()
    subscription.close()  # idempotent
    pair.listener.publish(topics.STEP_STATUS, release(topics.STEP_STATUS, "a", 2))
    assert [tap.get(timeout_s=WAIT_S).seq for _ in range(2)] == [1, 2]
    assert len(inbox) == 0


# --- rejection --------------------------------------------------------------------------------


def test_bad_messages_are_rejected_named_and_counted(
    pair: Pair, raw: zenoh.Session, caplog: pytest.LogCaptureFixture
) -> None:
    inbox = InboxQueue()
    pair.dialer.subscribe("knowledge/**", inbox)
    key = pair.dialer.keys.topic_key(topics.KNOWLEDGE_STALE)
    publisher = raw.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
    assert wait_until(lambda: matched(publisher))
    good = stale(3, sender="intruder")
    with caplog.at_level(logging.ERROR, logger="activeobs.transport.zenoh_transport"):
        publisher.put(b"\x00\xffnot msgpack")
        publisher.put(encode(msgspec.structs.replace(good, schema_version=99)))
        publisher.put(encode(stale(2, topic=topics.PLAN_SEQUENCE, sender="intruder")))
        publisher.put(encode(good))
        # The receiver survived all three: the good message, sent last, still arrives.
        assert inbox.get(timeout_s=WAIT_S) == good
    assert pair.dialer.rejected == 3
    assert len(inbox) == 0
    lines = [r.getMessage() for r in caplog.records if "rejected" in r.getMessage()]
    assert len(lines) == 3, lines
    assert all(key in line for line in lines)
    assert "from an unknown sender: undecodable message" in lines[0]
    assert "from 'intruder'" in lines[1] and "schema version 99, expected 1" in lines[1]
    assert "from 'intruder'" in lines[2] and "addressed to topic 'plan/sequence'" in lines[2]


def test_a_bad_request_is_answered_with_an_error(pair: Pair) -> None:
    pair.dialer.serve(topics.SCHEDULE_REQUEST, lambda e: e)
    pair.listener.wait_for_server(topics.SCHEDULE_REQUEST, timeout_s=WAIT_S)
    with pytest.raises(RemoteError, match="rejected: undecodable message"):
        pair.listener.request_bytes(topics.SCHEDULE_REQUEST, b"junk", timeout_s=WAIT_S)
    assert pair.dialer.rejected == 1


# --- request / reply --------------------------------------------------------------------------


def test_request_reply(pair: Pair) -> None:
    def grant(request: Envelope) -> Envelope:
        assert isinstance(request.payload, ScheduleRelease)
        return Envelope("_reply", "scheduler", request.seq, request.t_s, request.payload)

    pair.dialer.serve(topics.SCHEDULE_REQUEST, grant, server="scheduler")
    pair.listener.wait_for_server(topics.SCHEDULE_REQUEST, timeout_s=WAIT_S)
    for seq in range(20):
        request = release(topics.SCHEDULE_REQUEST, "observation_exec.verify", seq)
        reply = pair.listener.request(topics.SCHEDULE_REQUEST, request, timeout_s=WAIT_S)
        assert (reply.sender, reply.seq, reply.payload) == ("scheduler", seq, request.payload)


def test_request_bytes_for_other_encodings(pair: Pair) -> None:
    pair.dialer.serve_bytes("host/knowledge", lambda data: data[::-1])
    pair.listener.wait_for_server("host/knowledge", timeout_s=WAIT_S)
    assert pair.listener.request_bytes("host/knowledge", b"abc", timeout_s=WAIT_S) == b"cba"


def test_request_without_server(pair: Pair) -> None:
    request = release(topics.SCHEDULE_REQUEST, "x", 1)
    with pytest.raises(NoServerError, match="nothing serves 'schedule/request'"):
        pair.listener.request(topics.SCHEDULE_REQUEST, request, timeout_s=WAIT_S)
    with pytest.raises(MatchTimeoutError, match="no server of 'schedule/request'"):
        pair.listener.wait_for_server(topics.SCHEDULE_REQUEST, timeout_s=0.05)


def test_a_failing_server_answers_with_its_error(pair: Pair) -> None:
    def broken(request: Envelope) -> Envelope:
        raise KeyError("no such request")

    pair.dialer.serve(topics.SCHEDULE_REQUEST, broken, server="scheduler")
    pair.listener.wait_for_server(topics.SCHEDULE_REQUEST, timeout_s=WAIT_S)
    request = release(topics.SCHEDULE_REQUEST, "observation_exec.verify", 1)
    with pytest.raises(RemoteError, match=r"scheduler failed on .* KeyError: 'no such request'"):
        pair.listener.request(topics.SCHEDULE_REQUEST, request, timeout_s=WAIT_S)
    assert pair.dialer.handler_failures == 1
    with pytest.raises(HandlerError, match="scheduler failed") as caught:
        pair.dialer.check()
    assert isinstance(caught.value.cause, KeyError)


def test_a_slow_server_times_out(pair: Pair) -> None:
    release_server = threading.Event()

    def slow(request: Envelope) -> Envelope:
        release_server.wait(timeout=WAIT_S)
        return request

    pair.dialer.serve(topics.SCHEDULE_REQUEST, slow)
    pair.listener.wait_for_server(topics.SCHEDULE_REQUEST, timeout_s=WAIT_S)
    request = release(topics.SCHEDULE_REQUEST, "x", 1)
    try:
        with pytest.raises(RequestTimeoutError, match=r"no reply on .* within 0\.200 s"):
            pair.listener.request(topics.SCHEDULE_REQUEST, request, timeout_s=0.2)
    finally:
        release_server.set()


# --- handlers ---------------------------------------------------------------------------------


def test_a_raising_handler_is_logged_counted_and_raised_by_check(pair: Pair) -> None:
    received: list[int] = []

    def fragile(envelope: Envelope) -> None:
        received.append(envelope.seq)
        if envelope.seq == 0:
            raise RuntimeError("cannot handle zero")

    pair.dialer.subscribe(topics.KNOWLEDGE_STALE, fragile, subscriber="knowledge_view")
    pair.listener.wait_for_subscribers(topics.KNOWLEDGE_STALE, timeout_s=WAIT_S)
    for seq in range(3):
        pair.listener.publish(topics.KNOWLEDGE_STALE, stale(seq))
    assert wait_until(lambda: len(received) == 3)
    assert received == [0, 1, 2]  # the subscription went on after the failure
    assert pair.dialer.handler_failures == 1
    with pytest.raises(HandlerError, match=r"knowledge_view failed on .* from 'knowledge'"):
        pair.dialer.check()


# --- liveliness -------------------------------------------------------------------------------


def test_liveliness_follows_announce_retract_and_session_end(pair: Pair) -> None:
    events: InboxQueue = InboxQueue()
    seen: list[tuple[str, bool]] = []
    lock = threading.Lock()

    def record(agent: str, alive: bool) -> None:
        with lock:
            seen.append((agent, alive))

    def count() -> int:
        with lock:
            return len(seen)

    pair.listener.watch_liveliness(record)
    agent_process = ZenohTransport(
        TransportConfig(connect=(f"tcp/127.0.0.1:{pair.port}",)), SITE, ROBOT, name="agents"
    )
    try:
        agent_process.announce("knowledge")
        agent_process.announce("scheduler")
        assert wait_until(lambda: count() == 2)
        assert sorted(seen) == [("knowledge", True), ("scheduler", True)]
        # The dialer hears of the tokens through the listener, in its own time: a query answers
        # with what has reached it so far, so ask until both have.
        assert wait_until(
            lambda: pair.dialer.alive_agents(timeout_s=1.0) == {"knowledge", "scheduler"}
        )
        # A watcher that starts later hears of the agents already alive.
        late: list[tuple[str, bool]] = []
        pair.dialer.watch_liveliness(lambda agent, alive: late.append((agent, alive)))
        assert wait_until(lambda: len(late) == 2)
        agent_process.retract("scheduler")
        assert wait_until(lambda: count() == 3)
        assert seen[2] == ("scheduler", False)
    finally:
        agent_process.close()
    assert wait_until(lambda: count() == 4)
    assert seen[3] == ("knowledge", False)
    assert len(events) == 0


def test_announce_and_retract_misuse(pair: Pair) -> None:
    pair.listener.announce("knowledge")
    with pytest.raises(ValueError, match="announced already"):
        pair.listener.announce("knowledge")
    with pytest.raises(ValueError, match="was not announced"):
        pair.listener.retract("scheduler")
    with pytest.raises(ValueError, match="not a valid agent name"):
        pair.listener.announce("bad/name")


# --- peers and lifecycle ----------------------------------------------------------------------


def test_peers_and_links(pair: Pair) -> None:
    assert len(pair.listener.peers()) == 1
    assert len(pair.dialer.peers()) == 1
    assert pair.listener.peers() != pair.dialer.peers()
    ((local, remote),) = pair.dialer.links()
    assert remote == f"tcp/127.0.0.1:{pair.port}"
    assert local.startswith("tcp/127.0.0.1:")


def test_no_peer_is_a_clear_error() -> None:
    port = free_port()  # nothing listens there
    config = TransportConfig(listen=(), connect=(f"tcp/127.0.0.1:{port}",))
    with ZenohTransport(config, SITE, ROBOT, name="lonely") as lonely:
        with pytest.raises(PeerTimeoutError, match=rf"lonely: 0 of 1 .*tcp/127.0.0.1:{port}"):
            lonely.wait_for_peers(timeout_s=0.1)
        with pytest.raises(MatchTimeoutError, match="no subscriber of 'task/status'"):
            lonely.wait_for_subscribers(topics.STEP_STATUS, timeout_s=0.05)


def test_a_listen_port_in_use_is_a_clear_error(pair: Pair) -> None:
    config = TransportConfig(listen=(f"tcp/127.0.0.1:{pair.port}",))
    with pytest.raises(TransportError, match=rf"cannot open a zenoh session .*:{pair.port}"):
        ZenohTransport(config, SITE, ROBOT)


def test_closed_transport_refuses_use() -> None:
    transport = ZenohTransport(TransportConfig(), SITE, ROBOT)
    transport.close()
    transport.close()  # idempotent
    assert transport.closed
    with pytest.raises(TransportClosedError):
        transport.publish(topics.KNOWLEDGE_STALE, stale(1))
    with pytest.raises(TransportClosedError):
        transport.subscribe("**", InboxQueue())
    with pytest.raises(TransportClosedError):
        transport.announce("knowledge")
    with pytest.raises(TransportClosedError):
        transport.request(topics.KNOWLEDGE_STALE, stale(1), timeout_s=0.1)
