"""A thread-safe hand-over from zenoh's threads to one consumer thread.

Zenoh calls subscription handlers on its own threads, possibly several at once (one per link).
Agents are single-threaded, so a process subscribes with an `InboxQueue` as the handler and its
own thread drains it: the agents see one message at a time, in arrival order.
"""

from __future__ import annotations

import queue

from activeobs.runtime.messages import Envelope


class InboxQueue:
    """FIFO of received envelopes. Use the queue itself as a subscription handler.

    `maxsize` > 0 bounds it: a full inbox blocks the zenoh thread that delivers, which with
    BLOCK congestion control slows the sender down instead of dropping messages.
    """

    def __init__(self, maxsize: int = 0) -> None:
        if maxsize < 0:
            raise ValueError(f"maxsize must be >= 0 (0: unbounded), got {maxsize}")
        self._queue: queue.Queue[Envelope] = queue.Queue(maxsize)

    def __call__(self, envelope: Envelope) -> None:
        self.put(envelope)

    def put(self, envelope: Envelope) -> None:
        self._queue.put(envelope)

    def get(self, timeout_s: float) -> Envelope:
        """The oldest envelope; waits at most `timeout_s`, then raises TimeoutError."""
        if timeout_s < 0:
            raise ValueError(f"timeout_s must be >= 0, got {timeout_s}")
        try:
            return self._queue.get(timeout=timeout_s)
        except queue.Empty:
            raise TimeoutError(f"no message arrived within {timeout_s:.3f} s") from None

    def drain(self) -> list[Envelope]:
        """Every envelope queued now, oldest first, without waiting."""
        items: list[Envelope] = []
        while True:
            try:
                items.append(self._queue.get_nowait())
            except queue.Empty:
                return items

    def __len__(self) -> int:
        return self._queue.qsize()
