from __future__ import annotations

import pytest

from activeobs.core.clock import VirtualClock
from activeobs.runtime.bus import DeliveryError, InProcessBus, LivelockError, topic_matches
from activeobs.runtime.messages import (
    Envelope,
    MessageError,
    ScheduleRelease,
    StaleFact,
    decode,
    encode,
)
from tests.conftest import on


def test_topic_patterns() -> None:
    assert topic_matches("**", "a/b")
    assert topic_matches("task/**", "task/fetch/command")
    assert not topic_matches("task/**", "taskx/fetch")
    assert topic_matches("a/b", "a/b")
    assert not topic_matches("a/b", "a/b/c")


def test_fifo_delivery_in_subscription_order() -> None:
    bus = InProcessBus(VirtualClock())
    seen: list[tuple[str, str]] = []
    bus.subscribe("x", lambda e: seen.append(("first", e.topic)), subscriber="a")
    bus.subscribe("**", lambda e: seen.append(("tap", e.topic)), subscriber="b")

    def chain(envelope: Envelope) -> None:
        bus.publish("y", ScheduleRelease("r", 0.0), sender="c")

    bus.subscribe("x", chain, subscriber="c")
    bus.publish("x", ScheduleRelease("r", 0.0), sender="s")
    bus.publish("z", ScheduleRelease("r", 0.0), sender="s")
    assert bus.dispatch() == 3
    assert seen == [("first", "x"), ("tap", "x"), ("tap", "z"), ("tap", "y")]


def test_messages_are_copied_not_shared() -> None:
    bus = InProcessBus(VirtualClock())
    got: list[object] = []
    bus.subscribe("k", lambda e: got.append(e.payload), subscriber="a")
    payload = StaleFact(on("b", "s"), 1.0, 0.5)
    bus.publish("k", payload, sender="s")
    bus.dispatch()
    assert got == [payload]
    assert got[0] is not payload


def test_request_reply_reaches_only_the_requester() -> None:
    bus = InProcessBus(VirtualClock())
    replies: list[str] = []
    bus.subscribe(
        "ask", lambda e: bus.reply(e, ScheduleRelease("ok", 0.0), sender="srv"), subscriber="srv"
    )
    bus.request(
        "ask",
        ScheduleRelease("q", 0.0),
        sender="cli",
        on_reply=lambda e: replies.append(e.payload.request_id),
    )  # type: ignore[union-attr]
    bus.dispatch()
    assert replies == ["ok"]


def test_handler_error_names_agent_and_topic() -> None:
    bus = InProcessBus(VirtualClock())

    def boom(envelope: Envelope) -> None:
        raise ZeroDivisionError("bad")

    bus.subscribe("t", boom, subscriber="broken_agent")
    bus.publish("t", ScheduleRelease("r", 0.0), sender="s")
    with pytest.raises(DeliveryError, match=r"broken_agent.*'t'.*ZeroDivisionError"):
        bus.dispatch()


def test_livelock_is_detected() -> None:
    bus = InProcessBus(VirtualClock(), max_messages_per_instant=50)
    bus.subscribe("ping", lambda e: bus.publish("ping", e.payload, sender="a"), subscriber="a")
    bus.publish("ping", ScheduleRelease("r", 0.0), sender="a")
    with pytest.raises(LivelockError):
        bus.dispatch()


def test_wrong_schema_version_and_garbage_are_rejected() -> None:
    envelope = Envelope("t", "alice", 1, 0.0, ScheduleRelease("r", 0.0), schema_version=99)
    with pytest.raises(MessageError, match=r"alice.*version 99"):
        decode(encode(envelope))
    with pytest.raises(MessageError, match="undecodable"):
        decode(b"\x93garbage")
