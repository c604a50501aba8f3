"""Agents in other processes, in lockstep with the runtime.

The runtime's in-process bus stays the single sequencer of messages: a `RemoteAgent` stands in
for an agent that lives elsewhere, and an `AgentHost` runs that agent in its own process. Every
delivery, tick and idle call is one request to the host; the host runs the agent's handler and
answers with what the agent published meanwhile, which the runtime then queues exactly where the
agent would have queued it in-process. So a distributed run delivers the same messages in the
same order at the same virtual times as an in-process run of the same seed: the same trace.

The channel between the two is pluggable (`HostChannel`): in-process (tests), or a transport
such as Zenoh. Requests and replies are versioned msgspec values, encoded for every call.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import msgspec

from activeobs.core.clock import VirtualClock
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import Handler, InProcessBus, topic_matches
from activeobs.runtime.messages import SCHEMA_VERSION, Envelope, Payload, decode_versioned

# --- the protocol -----------------------------------------------------------------------------


class HostRequest(msgspec.Struct, frozen=True):
    """From the runtime to a host. `call_id` increases by one per call, so that a host that was
    restarted can tell a repeated call from a new one."""

    call_id: int
    kind: str  # start | deliver | reply | tick | idle | stop
    t_s: float
    envelope: Envelope | None = None
    subscription: int = -1  # deliver: which of the agent's subscriptions matched
    reply_key: int = -1  # reply: which of the agent's requests this answers
    schema_version: int = SCHEMA_VERSION


class OutItem(msgspec.Struct, frozen=True):
    """Something the agent did on its bus while handling a call."""

    kind: str  # publish | request | reply
    topic: str
    payload: Payload
    reply_key: int = -1  # request: the host's key for the reply handler


class HostReply(msgspec.Struct, frozen=True):
    call_id: int
    agent: str
    subscriptions: tuple[str, ...] = ()  # start: the agent's subscription patterns, in order
    hooks: tuple[str, ...] = ()  # start: which of on_tick / on_idle the agent overrides
    outbox: tuple[OutItem, ...] = ()
    error: str = ""  # the agent raised: what, and on which call
    # Hints after this call: no tick is needed before tick_at_s, no idle call if not wants_idle.
    tick_at_s: float | None = None
    wants_idle: bool = True
    waiting_for: str = ""  # the agent's own words, for the report on a stalled run
    wake_at_s: float | None = None
    schema_version: int = SCHEMA_VERSION


_REQUEST_DECODER = msgspec.msgpack.Decoder(HostRequest)
_REPLY_DECODER = msgspec.msgpack.Decoder(HostReply)
_ENCODER = msgspec.msgpack.Encoder()


def encode_request(request: HostRequest) -> bytes:
    return _ENCODER.encode(request)


def decode_request(data: bytes) -> HostRequest:
    return decode_versioned(_REQUEST_DECODER, data, "host request", lambda r: f"(call {r.call_id})")


def encode_reply(reply: HostReply) -> bytes:
    return _ENCODER.encode(reply)


def decode_reply(data: bytes) -> HostReply:
    return decode_versioned(_REPLY_DECODER, data, "host reply", lambda r: f"from {r.agent}")


class RemoteAgentError(RuntimeError):
    """An agent raised in its own process; the run stops, naming it."""


# --- the host side ----------------------------------------------------------------------------


class _CapturingBus:
    """The bus an agent sees inside its host: publishing is recorded for the reply."""

    def __init__(self) -> None:
        self.patterns: list[str] = []
        self.handlers: list[Handler] = []
        self.outbox: list[OutItem] = []
        self.reply_handlers: dict[int, Handler] = {}
        self._keys = 0

    def publish(self, topic: str, payload: Payload, *, sender: str) -> None:
        self.outbox.append(OutItem("publish", topic, payload))

    def subscribe(self, pattern: str, handler: Handler, *, subscriber: str) -> None:
        self.patterns.append(pattern)
        self.handlers.append(handler)

    def request(self, topic: str, payload: Payload, *, sender: str, on_reply: Handler) -> None:
        self._keys += 1
        self.reply_handlers[self._keys] = on_reply
        self.outbox.append(OutItem("request", topic, payload, self._keys))

    def reply(self, request: Envelope, payload: Payload, *, sender: str) -> None:
        if not request.reply_to:
            raise ValueError(f"message on {request.topic!r} from {request.sender!r} is no request")
        self.outbox.append(OutItem("reply", request.reply_to, payload))


class AgentHost:
    """Runs one agent for a remote runtime. `handle` is called once per request, in order."""

    def __init__(self, agent: Agent) -> None:
        self.agent = agent
        self._clock = VirtualClock()
        self._bus = _CapturingBus()
        agent.attach(self._bus, self._clock)
        self._last: tuple[int, bytes] | None = None
        self.stopped = False

    def handle_bytes(self, data: bytes) -> bytes:
        request = decode_request(data)
        if self._last is not None and self._last[0] == request.call_id:
            return self._last[1]  # the runtime repeated a call whose reply it did not get
        reply = encode_reply(self.handle(request))
        self._last = (request.call_id, reply)
        self.checkpoint(request, reply)
        return reply

    def checkpoint(self, request: HostRequest, reply: bytes) -> None:
        """Called after each call, before its reply leaves: a durable host saves its state."""

    def resume(self, call_id: int, reply: bytes, t_s: float) -> None:
        """Take over from a previous incarnation that answered `call_id` with `reply`: the agent
        subscribes again, but what its start would publish was published long ago."""
        self._clock.advance_to(t_s)
        self._bus.outbox = []
        self.agent.start()
        self._bus.outbox = []
        self._last = (call_id, reply)

    def handle(self, request: HostRequest) -> HostReply:
        if request.t_s > self._clock.now_s():
            self._clock.advance_to(request.t_s)
        bus = self._bus
        bus.outbox = []
        try:
            self._dispatch(request)
        except Exception as exc:
            what = request.envelope.topic if request.envelope is not None else request.kind
            return HostReply(
                request.call_id, self.agent.name, error=f"{type(exc).__name__}: {exc} ({what})"
            )
        tick_at_s, wants_idle = self.agent.next_tick_s(), self.agent.wants_idle()
        waiting_for, wake_at_s = self.agent.waiting_for(), self.agent.wake_at_s()
        if request.kind != "start":
            return HostReply(
                request.call_id,
                self.agent.name,
                outbox=tuple(bus.outbox),
                tick_at_s=tick_at_s,
                wants_idle=wants_idle,
                waiting_for=waiting_for,
                wake_at_s=wake_at_s,
            )
        kind = type(self.agent)
        hooks = tuple(
            h for h in ("on_tick", "on_idle") if getattr(kind, h) is not getattr(Agent, h)
        )
        return HostReply(
            request.call_id,
            self.agent.name,
            tuple(bus.patterns),
            hooks,
            tuple(bus.outbox),
            tick_at_s=tick_at_s,
            wants_idle=wants_idle,
            waiting_for=waiting_for,
            wake_at_s=wake_at_s,
        )

    def _dispatch(self, request: HostRequest) -> None:
        kind = request.kind
        if kind == "start":
            self.agent.start()
        elif kind == "deliver":
            assert request.envelope is not None
            self._bus.handlers[request.subscription](request.envelope)
        elif kind == "reply":
            assert request.envelope is not None
            self._bus.reply_handlers.pop(request.reply_key)(request.envelope)
        elif kind == "tick":
            self.agent.tick(request.t_s)
        elif kind == "idle":
            self.agent.idle(request.t_s)
        elif kind == "stop":
            self.agent.stop()
            self.stopped = True
        else:
            raise ValueError(f"unknown host request kind {kind!r}")


# --- the runtime side -------------------------------------------------------------------------


Waiter = Callable[[], bytes]


class HostChannel(Protocol):
    def call(self, data: bytes) -> bytes:
        """Send an encoded HostRequest, return the encoded HostReply."""
        ...

    def begin(self, data: bytes) -> Waiter:
        """Send a request now and return what waits for its reply, so that calls to
        different hosts can be under way at once."""
        ...


class LocalChannel:
    """A host in this process, still through encoding: for tests and for single-host runs."""

    def __init__(self, host: AgentHost) -> None:
        self._host = host

    def call(self, data: bytes) -> bytes:
        return self._host.handle_bytes(data)

    def begin(self, data: bytes) -> Waiter:
        reply = self._host.handle_bytes(data)
        return lambda: reply


class _Forward:
    """The handler of one of a remote agent's subscriptions. The bus may `begin` it for
    several agents at once and finish them in subscription order (see InProcessBus)."""

    def __init__(self, agent: RemoteAgent, kind: str, **fields: int) -> None:
        self._agent = agent
        self._kind = kind
        self._fields = fields

    def __call__(self, envelope: Envelope) -> None:
        self.begin(envelope)()

    def begin(self, envelope: Envelope) -> Callable[[], None]:
        waiter = self._agent._begin(self._kind, envelope=envelope, **self._fields)
        return lambda: self._agent._apply(waiter())


class RemoteAgent(Agent):
    """Stands in, inside the runtime, for an agent that runs in an `AgentHost`."""

    def __init__(self, name: str, channel: HostChannel) -> None:
        super().__init__(name)
        self._channel = channel
        self._calls = 0
        self._hooks: frozenset[str] = frozenset()
        self._tick_at_s: float | None = None
        self._wants_idle = True
        self._waiting_for = ""
        self._wake_at_s: float | None = None
        self.calls_made = 0

    def _call(self, kind: str, **fields: object) -> HostReply:
        return self._begin(kind, **fields)()

    def _begin(self, kind: str, **fields: object) -> Callable[[], HostReply]:
        self._calls += 1
        self.calls_made += 1
        request = HostRequest(self._calls, kind, self.now_s(), **fields)  # type: ignore[arg-type]
        waiter = self._channel.begin(encode_request(request))

        def finish() -> HostReply:
            reply = decode_reply(waiter())
            if reply.error:
                raise RemoteAgentError(f"agent {self.name!r} failed: {reply.error}")
            if reply.call_id != request.call_id:
                raise RemoteAgentError(
                    f"agent {self.name!r} answered call {reply.call_id}, expected {request.call_id}"
                )
            self._tick_at_s = reply.tick_at_s
            self._wants_idle = reply.wants_idle
            self._waiting_for = reply.waiting_for
            self._wake_at_s = reply.wake_at_s
            return reply

        return finish

    def _apply(self, reply: HostReply) -> None:
        bus = self.bus
        for item in reply.outbox:
            if item.kind == "publish":
                bus.publish(item.topic, item.payload, sender=self.name)
            elif item.kind == "request":
                bus.request(
                    item.topic,
                    item.payload,
                    sender=self.name,
                    on_reply=self._reply_to(item.reply_key),
                )
            elif item.kind == "reply":
                if not isinstance(bus, InProcessBus):
                    raise TypeError("remote agents need the sequencing in-process bus")
                bus.reply_on(item.topic, item.payload, sender=self.name)
            else:
                raise RemoteAgentError(f"agent {self.name!r} sent unknown item {item.kind!r}")

    def _reply_to(self, key: int) -> Handler:
        def forward(envelope: Envelope) -> None:
            self._apply(self._call("reply", envelope=envelope, reply_key=key))

        return forward

    def _deliver_to(self, index: int) -> Handler:
        return _Forward(self, "deliver", subscription=index)

    def start(self) -> None:
        reply = self._call("start")
        self._hooks = frozenset(reply.hooks)
        for index, pattern in enumerate(reply.subscriptions):
            self.subscribe(pattern, self._deliver_to(index))
        self._apply(reply)

    # An agent without a tick or idle hook does nothing there: no call is needed.
    def tick(self, now_s: float) -> None:
        done = self.begin_tick(now_s)
        if done is not None:
            done()

    def idle(self, now_s: float) -> None:
        done = self.begin_idle(now_s)
        if done is not None:
            done()

    def begin_tick(self, now_s: float) -> Callable[[], None] | None:
        return self._begin_hook("on_tick", "tick")

    def begin_idle(self, now_s: float) -> Callable[[], None] | None:
        return self._begin_hook("on_idle", "idle")

    def _begin_hook(self, hook: str, kind: str) -> Callable[[], None] | None:
        if hook not in self._hooks:
            return lambda: None
        # The agent said, in its last reply, that this call would do nothing.
        wake = self._wake_at_s
        if (
            hook == "on_tick"
            and self._tick_at_s is not None
            and self.now_s() < self._tick_at_s
            and (wake is None or self.now_s() < wake)
        ):
            return lambda: None
        if hook == "on_idle" and not self._wants_idle:
            return lambda: None
        waiter = self._begin(kind)
        return lambda: self._apply(waiter())

    def waiting_for(self) -> str:
        return self._waiting_for  # as of its last call

    def wake_at_s(self) -> float | None:
        return self._wake_at_s

    def stop(self) -> None:
        self._apply(self._call("stop"))


def hosted(agents: list[Agent], keep_local: Callable[[Agent], bool]) -> list[Agent]:
    """Replace every agent but those kept local with a RemoteAgent on an in-process host."""
    return [a if keep_local(a) else RemoteAgent(a.name, LocalChannel(AgentHost(a))) for a in agents]


__all__ = [
    "AgentHost",
    "HostChannel",
    "HostReply",
    "HostRequest",
    "LocalChannel",
    "RemoteAgent",
    "RemoteAgentError",
    "hosted",
    "topic_matches",
]
