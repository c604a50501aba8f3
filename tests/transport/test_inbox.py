from __future__ import annotations

import threading

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.runtime.messages import Envelope, ScheduleRelease
from activeobs.transport.inbox import InboxQueue


def envelope(sender: str, seq: int) -> Envelope:
    return Envelope("schedule/release", sender, seq, 0.0, ScheduleRelease(f"r{seq}", 0.0))


def test_fifo_and_drain() -> None:
    inbox = InboxQueue()
    items = [envelope("a", i) for i in range(5)]
    for item in items[:2]:
        inbox(item)  # the queue is a handler
    for item in items[2:]:
        inbox.put(item)
    assert len(inbox) == 5
    assert inbox.get(timeout_s=0.0) == items[0]
    assert inbox.drain() == items[1:]
    assert inbox.drain() == []


def test_get_times_out_clearly() -> None:
    with pytest.raises(TimeoutError, match=r"no message arrived within 0\.010 s"):
        InboxQueue().get(timeout_s=0.01)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="maxsize"):
        InboxQueue(-1)
    with pytest.raises(ValueError, match="timeout_s"):
        InboxQueue().get(timeout_s=-1.0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(0, 40), min_size=1, max_size=4))
def test_concurrent_producers_lose_nothing_and_keep_each_ones_order(counts: list[int]) -> None:
    inbox = InboxQueue(maxsize=8)  # small: producers block while the consumer drains

    def produce(producer: int, count: int) -> None:
        for seq in range(count):
            inbox.put(envelope(f"p{producer}", seq))

    producers = [threading.Thread(target=produce, args=(p, n)) for p, n in enumerate(counts)]
    for thread in producers:
        thread.start()
    received = [inbox.get(timeout_s=5.0) for _ in range(sum(counts))]
    for thread in producers:
        thread.join(timeout=5.0)
    assert len(inbox) == 0
    for p, n in enumerate(counts):
        assert [e.seq for e in received if e.sender == f"p{p}"] == list(range(n))
