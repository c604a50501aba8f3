"""The message bus interface and its deterministic in-process implementation.

Agents only ever publish and subscribe; they never call each other. The in-process bus delivers
in one global FIFO order, and by default encodes and decodes every message, so nothing mutable can
leak between agents and a run behaves as it would across processes.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

from activeobs.core.clock import Clock
from activeobs.runtime.messages import Envelope, Payload, decode, encode

Handler = Callable[[Envelope], None]


class Bus(Protocol):
    def publish(self, topic: str, payload: Payload, *, sender: str) -> None: ...

    def subscribe(self, pattern: str, handler: Handler, *, subscriber: str) -> None:
        """`pattern` is a topic, or a prefix ending in '/**', or '**' for every topic."""
        ...

    def request(self, topic: str, payload: Payload, *, sender: str, on_reply: Handler) -> None:
        """Publish a request; `on_reply` receives the one reply."""
        ...

    def reply(self, request: Envelope, payload: Payload, *, sender: str) -> None: ...


def topic_matches(pattern: str, topic: str) -> bool:
    if pattern == "**":
        return True
    if pattern.endswith("/**"):
        return topic.startswith(pattern[:-2]) or topic == pattern[:-3]
    return pattern == topic


class DeliveryError(RuntimeError):
    """A handler raised: the run stops and says which agent, on which message."""

    def __init__(self, subscriber: str, envelope: Envelope, cause: BaseException) -> None:
        self.subscriber = subscriber
        self.envelope = envelope
        self.cause = cause
        super().__init__(
            f"agent {subscriber!r} failed on {envelope.topic!r} from {envelope.sender!r} "
            f"at t={envelope.t_s:.2f}s: {type(cause).__name__}: {cause}"
        )


class LivelockError(RuntimeError):
    """Agents kept exchanging messages without virtual time moving."""


@dataclass(frozen=True)
class _Subscription:
    pattern: str
    handler: Handler
    subscriber: str


class InProcessBus:
    """Deterministic single-threaded bus. Messages are queued and delivered by `dispatch`."""

    def __init__(
        self, clock: Clock, *, serialize: bool = True, max_messages_per_instant: int = 100_000
    ) -> None:
        self._clock = clock
        self._serialize = serialize
        self._max_per_instant = max_messages_per_instant
        self._subs: list[_Subscription] = []
        # topic -> its subscriptions, and which of them may start early (see `_deliver`)
        self._routes: dict[str, tuple[tuple[_Subscription, ...], frozenset[int]]] = {}
        self._queue: deque[Envelope | bytes] = deque()
        self._seq = 0
        self._reply_handlers: dict[str, Handler] = {}
        self.delivered = 0

    def subscribe(self, pattern: str, handler: Handler, *, subscriber: str) -> None:
        self._subs.append(_Subscription(pattern, handler, subscriber))
        self._routes.clear()

    def publish(self, topic: str, payload: Payload, *, sender: str) -> None:
        self._enqueue(topic, payload, sender, reply_to="")

    def request(self, topic: str, payload: Payload, *, sender: str, on_reply: Handler) -> None:
        reply_topic = f"_reply/{sender}/{self._seq + 1}"
        self._reply_handlers[reply_topic] = on_reply
        self._enqueue(topic, payload, sender, reply_to=reply_topic)

    def reply(self, request: Envelope, payload: Payload, *, sender: str) -> None:
        if not request.reply_to:
            raise ValueError(f"message on {request.topic!r} from {request.sender!r} is no request")
        self.reply_on(request.reply_to, payload, sender=sender)

    def reply_on(self, reply_topic: str, payload: Payload, *, sender: str) -> None:
        """Answer a request whose reply topic is known (an agent in another process)."""
        self._enqueue(reply_topic, payload, sender, reply_to="")

    def _enqueue(self, topic: str, payload: Payload, sender: str, reply_to: str) -> None:
        self._seq += 1
        envelope = Envelope(topic, sender, self._seq, self._clock.now_s(), payload, reply_to)
        self._queue.append(encode(envelope) if self._serialize else envelope)

    def pending(self) -> int:
        return len(self._queue)

    def dispatch(self) -> int:
        """Deliver queued messages, and those they cause, until the queue is empty."""
        count = 0
        while self._queue:
            item = self._queue.popleft()
            envelope = decode(item) if isinstance(item, bytes) else item
            count += 1
            if count > self._max_per_instant:
                raise LivelockError(
                    f"more than {self._max_per_instant} messages at t={envelope.t_s:.2f}s "
                    f"without time moving; last on {envelope.topic!r} from {envelope.sender!r}"
                )
            self._deliver(envelope)
        self.delivered += count
        return count

    def _route(self, topic: str) -> tuple[tuple[_Subscription, ...], frozenset[int]]:
        """The subscriptions a topic reaches, in subscription order, and the indices of those
        whose handlers can start together: agents in other processes (a `begin`), each with
        one subscription to the topic. Reply topics are used once: they are not kept."""
        route = self._routes.get(topic)
        if route is None:
            targets = tuple(s for s in self._subs if topic_matches(s.pattern, topic))
            counts = Counter(s.subscriber for s in targets)
            early = frozenset(
                i
                for i, s in enumerate(targets)
                if getattr(s.handler, "begin", None) is not None and counts[s.subscriber] == 1
            )
            route = (targets, early)
            if not topic.startswith("_reply/"):
                self._routes[topic] = route
        return route

    def _deliver(self, envelope: Envelope) -> None:
        reply_handler = self._reply_handlers.pop(envelope.topic, None)
        targets, early = self._route(envelope.topic)
        if reply_handler is not None:
            self._call(envelope.topic.split("/")[1], reply_handler, envelope)
        if not early:  # the common case: every handler in this process, in order
            for sub in targets:
                self._call(sub.subscriber, sub.handler, envelope)
            return
        # Handlers of agents in other processes can start together (each agent once per
        # message); they are completed in subscription order, so the queue ends up as if they
        # had run one after the other.
        started: dict[int, Handler] = {}
        for index in sorted(early):
            sub = targets[index]
            started[index] = self._begin(sub.subscriber, envelope, sub.handler.begin)  # type: ignore[attr-defined]
        for index, sub in enumerate(targets):
            self._call(sub.subscriber, started.get(index, sub.handler), envelope)

    @staticmethod
    def _begin(
        subscriber: str, envelope: Envelope, begin: Callable[[Envelope], Callable[[], None]]
    ) -> Handler:
        """Start a handler; what is returned completes it when called."""
        try:
            finish = begin(envelope)
        except (DeliveryError, LivelockError):
            raise
        except Exception as exc:
            raise DeliveryError(subscriber, envelope, exc) from exc
        return lambda _envelope: finish()

    @staticmethod
    def _call(subscriber: str, handler: Handler, envelope: Envelope) -> None:
        try:
            handler(envelope)
        except (DeliveryError, LivelockError):
            raise
        except Exception as exc:
            raise DeliveryError(subscriber, envelope, exc) from exc
