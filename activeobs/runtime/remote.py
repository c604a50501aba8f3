"""Agents in other processes, in lockstep with the runtime.

The runtime's in-process bus stays the single sequencer of messages: a `RemoteAgent` stands in
for an agent that lives elsewhere, and an `AgentHost` runs that agent in its own process. Every
delivery, tick and idle call is one request to the host; the host runs the agent's handler and
answers with what the agent published meanwhile, which the runtime then queues exactly where the
agent would have queued it in-process. So a distributed run delivers the same messages in the
same order at the same virtual times as an in-process run of the same seed: the same trace.

Fewer calls: deliveries that only tell the receiver where the robot is (`state_only`: robot
feedback, every tick; results and state changes of goals the receiver did not send) are not
sent on their own. The runtime holds them back and sends them with the agent's next call, whose
host applies them first, in order, at their own times. The agent then sees exactly the sequence
it would have seen in-process, because nothing else reached it in between. It is only correct
if such a handler publishes nothing and leaves the agent's tick/idle hints alone; the host
checks both, and a handler that breaks the rule fails the run naming it.

An agent may also name, after each call, subscriptions whose handlers are quiet in its state
then (`Agent.quiet_subscriptions`: they publish nothing and leave its hints alone, say while it
has nothing to do); their deliveries are held back the same way, under the same check, which
also fails the run if such a delivery changes what the agent calls quiet.

Fewer still: deliveries an agent says its handler ignores outright (`Agent.ignored_deliveries`,
rules on the payload alone, such as task-behavior events for an observation agent) are neither
sent nor a reason for a call: in-process the handler would return at once. A runtime made with
`check_ignored` holds them back instead, so that the host's check above catches a wrong rule.

The channel between the two is pluggable (`HostChannel`): in-process (tests), or a transport
such as Zenoh. Requests and replies are versioned msgspec values, encoded for every call.
A host may journal every call it handled (`activeobs.runtime.durable`), so that its successor
can replay them and carry on.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Protocol

import msgspec

from activeobs.core.clock import VirtualClock
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent, Ignore, TravelWatch
from activeobs.runtime.bus import Handler, InProcessBus, topic_matches
from activeobs.runtime.messages import (
    SCHEMA_VERSION,
    BridgedResult,
    Envelope,
    MessageError,
    Payload,
    SkillStateUpdate,
    decode_versioned,
)
from activeobs.runtime.skill_client import robot_pose_in
from activeobs.world.pose import Pose2D

# At most this many held-back deliveries per agent before they are sent on their own.
MAX_DEFERRED = 256
# A tick the agent's travel watch rules out is still sent once it is due within this much:
# this process's map and the agent's may round a travel time differently.
WATCH_MARGIN_S = 1.0

HoldBack = Callable[[Envelope, str], bool]  # (delivery, receiving agent): hold it back?
Travel = Callable[[Pose2D, Pose2D], float]  # the map's travel time from one pose to another


def state_only(envelope: Envelope, agent: str) -> bool:
    """Whether a delivery to `agent` can only update where it thinks the robot is: robot
    feedback, and the result or a state change of a goal another agent sent (a SkillClient
    numbers its goals `<agent>#<n>` and heeds only its own; PoseWatch takes the pose)."""
    topic = envelope.topic
    if topic == topics.ROBOT_FEEDBACK:
        return True
    payload = envelope.payload
    if topic == topics.ROBOT_RESULT and isinstance(payload, BridgedResult):
        return not payload.result.goal_id.startswith(f"{agent}#")
    if topic == topics.ROBOT_STATE and isinstance(payload, SkillStateUpdate):
        return not payload.goal_id.startswith(f"{agent}#")
    return False


# --- the protocol -----------------------------------------------------------------------------


class Deferred(msgspec.Struct, frozen=True, array_like=True):
    """A delivery the runtime held back, to be applied before the call that carries it."""

    subscription: int
    t_s: float
    envelope: Envelope


class HostRequest(msgspec.Struct, frozen=True):
    """From the runtime to a host. `call_id` increases by one per call, so that a host that was
    restarted can tell a repeated call from a new one."""

    call_id: int
    kind: str  # start | deliver | reply | tick | idle | sync | stop
    t_s: float
    envelope: Envelope | None = None
    subscription: int = -1  # deliver: which of the agent's subscriptions matched
    reply_key: int = -1  # reply: which of the agent's requests this answers
    deferred: tuple[Deferred, ...] = ()  # applied first, in order (sync: nothing else)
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
    ignores: tuple[Ignore, ...] = ()  # start: deliveries the agent's handlers ignore
    outbox: tuple[OutItem, ...] = ()
    error: str = ""  # the agent raised, or the call was refused: what, and on which call
    # Hints after this call: no tick is needed before tick_at_s, no idle call if not wants_idle
    # or before idle_from_s.
    tick_at_s: float | None = None
    wants_idle: bool = True
    idle_from_s: float | None = None
    waiting_for: str = ""  # the agent's own words, for the report on a stalled run
    wake_at_s: float | None = None
    quiet: tuple[int, ...] = ()  # subscriptions whose deliveries may wait for the next call
    watch: TravelWatch | None = None  # no tick either while it holds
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
    """An agent raised in its own process, or refused a call; the run stops, naming it."""


class DeferralError(RuntimeError):
    """A held-back (state-only) delivery made the agent publish or change its hints."""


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


class CallJournal(Protocol):
    """Where a host records the calls it handled (see `activeobs.runtime.durable`)."""

    def append(self, call_id: int, request: bytes, reply: bytes) -> None:
        """Record one call; must be durable when it returns (before the reply leaves)."""
        ...


class AgentHost:
    """Runs one agent for a remote runtime. `handle_bytes` is called once per request, in order
    of `call_id`; a repeat of the last call gets the same reply without running again."""

    def __init__(self, agent: Agent, journal: CallJournal | None = None) -> None:
        self.agent = agent
        self._clock = VirtualClock()
        self._bus = _CapturingBus()
        agent.attach(self._bus, self._clock)
        self._last: tuple[int, bytes] | None = None
        self._next_call = 1
        self._journal = journal
        self.stopped = False

    @property
    def calls_handled(self) -> int:
        return self._next_call - 1

    def handle_bytes(self, data: bytes) -> bytes:
        request = decode_request(data)
        if self._last is not None and self._last[0] == request.call_id:
            return self._last[1]  # the runtime repeated a call whose reply it did not get
        if request.call_id != self._next_call:
            # Not journaled and not run: this host lacks the calls before (no journal?).
            return encode_reply(
                HostReply(
                    request.call_id,
                    self.agent.name,
                    error=f"call {request.call_id} ({request.kind}) is out of order: this host "
                    f"has handled {self.calls_handled} call(s) and expects call {self._next_call}",
                )
            )
        reply = encode_reply(self.handle(request))
        if self._journal is not None:
            self._journal.append(request.call_id, data, reply)
        self._record(request.call_id, reply)
        return reply

    def replay(self, call_id: int, request: bytes, reply: bytes) -> None:
        """Run a call its predecessor handled, discarding what the agent publishes: handlers
        are deterministic, so the agent ends in the predecessor's state. A different reply
        means they are not, and the successor cannot stand in for it."""
        if call_id != self._next_call:
            raise ReplayError(
                f"agent {self.agent.name!r}: the journal jumps from call {self.calls_handled} "
                f"to {call_id}"
            )
        again = encode_reply(self.handle(decode_request(request)))
        if again != reply:
            raise ReplayError(
                f"agent {self.agent.name!r}: replaying call {call_id} gave another reply than "
                "the journaled one: its handlers are not deterministic"
            )
        self._record(call_id, reply)

    def _record(self, call_id: int, reply: bytes) -> None:
        self._last = (call_id, reply)
        self._next_call = call_id + 1

    def handle(self, request: HostRequest) -> HostReply:
        bus = self._bus
        bus.outbox = []
        try:
            for item in request.deferred:
                self._apply_deferred(item)
            if request.t_s > self._clock.now_s():
                self._clock.advance_to(request.t_s)
            self._dispatch(request)
        except Exception as exc:
            what = request.envelope.topic if request.envelope is not None else request.kind
            return HostReply(
                request.call_id, self.agent.name, error=f"{type(exc).__name__}: {exc} ({what})"
            )
        tick_at_s, wants_idle = self.agent.next_tick_s(), self.agent.wants_idle()
        waiting_for, wake_at_s = self.agent.waiting_for(), self.agent.wake_at_s()
        idle_from_s = self.agent.next_idle_s() if wants_idle else None
        quiet, watch = self._quiet(), self.agent.tick_watch()
        if request.kind != "start":
            return HostReply(
                request.call_id,
                self.agent.name,
                outbox=tuple(bus.outbox),
                tick_at_s=tick_at_s,
                wants_idle=wants_idle,
                idle_from_s=idle_from_s,
                waiting_for=waiting_for,
                wake_at_s=wake_at_s,
                quiet=quiet,
                watch=watch,
            )
        kind = type(self.agent)
        hooks = tuple(
            h for h in ("on_tick", "on_idle") if getattr(kind, h) is not getattr(Agent, h)
        )
        ignores = self.agent.ignored_deliveries()
        unknown = sorted({i.pattern for i in ignores} - set(bus.patterns))
        if unknown:
            return HostReply(
                request.call_id,
                self.agent.name,
                error=f"it ignores deliveries on {', '.join(map(repr, unknown))}, to which it "
                "does not subscribe",
            )
        return HostReply(
            request.call_id,
            self.agent.name,
            tuple(bus.patterns),
            hooks,
            ignores,
            tuple(bus.outbox),
            tick_at_s=tick_at_s,
            wants_idle=wants_idle,
            idle_from_s=idle_from_s,
            waiting_for=waiting_for,
            wake_at_s=wake_at_s,
            quiet=quiet,
            watch=watch,
        )

    def _quiet(self) -> tuple[int, ...]:
        quiet = self.agent.quiet_subscriptions()
        if not quiet:
            return ()
        return tuple(i for i, pattern in enumerate(self._bus.patterns) if pattern in quiet)

    def _hints(
        self,
    ) -> tuple[float | None, bool, float | None, float | None, frozenset[str], TravelWatch | None]:
        agent = self.agent
        return (
            agent.next_tick_s(),
            agent.wants_idle(),
            agent.wake_at_s(),
            agent.next_idle_s(),
            agent.quiet_subscriptions(),
            agent.tick_watch(),
        )

    def _apply_deferred(self, item: Deferred) -> None:
        if item.t_s > self._clock.now_s():
            self._clock.advance_to(item.t_s)
        before = self._hints()
        self._bus.handlers[item.subscription](item.envelope)
        # The runtime skipped calls on the strength of hints it had before this delivery.
        if self._bus.outbox or self._hints() != before:
            did = "published" if self._bus.outbox else "changed its tick/idle hints"
            raise DeferralError(
                f"it {did} on {item.envelope.topic!r} from {item.envelope.sender!r} at "
                f"t={item.t_s:.2f}s, a delivery the runtime holds back (state-only, quiet as "
                "the agent said, or one it says it ignores)"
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
        elif kind == "sync":
            pass  # only the deferred deliveries
        elif kind == "stop":
            self.agent.stop()
            self.stopped = True
        else:
            raise ValueError(f"unknown host request kind {kind!r}")


class ReplayError(RuntimeError):
    """A successor host could not rebuild its predecessor's state from the journal."""


class HostService:
    """An AgentHost served to whatever carries the calls (a Zenoh queryable, a socket), one
    call at a time.

    A call the host cannot handle (its journal cannot be written) sets `failure` and gets no
    reply: the process must exit, since the agent may have moved past what the journal says;
    its successor replays the journal. A call it cannot read (another version, garbage) is
    answered with an error reply, and the host goes on serving."""

    def __init__(self, host: AgentHost) -> None:
        self.host = host
        self._lock = threading.Lock()
        self.failure = ""
        # Set once the reply to `stop` has left (`sent`): closing the process's links before
        # would lose it (the host's own `stopped` is set while the call is handled).
        self.stop_answered = threading.Event()
        self.handling_s = 0.0  # wall time spent handling calls, for the benchmark

    def answer(self, data: bytes) -> bytes | None:
        """The reply to one call; None when the host failed (`failure` says why)."""
        with self._lock:
            if self.failure:
                return None
            began = time.perf_counter()
            try:
                return self.host.handle_bytes(data)
            except MessageError as exc:
                return encode_reply(
                    HostReply(-1, self.host.agent.name, error=f"rejected by the host: {exc}")
                )
            except Exception as exc:
                self.failure = f"{type(exc).__name__}: {exc}"
                return None
            finally:
                self.handling_s += time.perf_counter() - began

    def sent(self) -> None:
        """A reply has left."""
        if self.host.stopped:
            self.stop_answered.set()


# --- the runtime side -------------------------------------------------------------------------


Waiter = Callable[[], HostReply]


class HostChannel(Protocol):
    def begin(self, request: HostRequest) -> Waiter:
        """Send a request now and return what waits for its reply, so that calls to
        different hosts can be under way at once. The reply answers this very call (its
        call_id and agent are checked by the channel)."""
        ...


def check_reply(reply: HostReply, request: HostRequest, agent: str) -> str:
    """Why `reply` cannot be the answer of `agent` to `request` ("" if it can)."""
    if reply.agent != agent:
        return f"a reply from {reply.agent!r}"
    if reply.call_id != request.call_id:
        # Also for error replies: a host that could not read the call answers call -1.
        detail = f" ({reply.error})" if reply.error else ""
        return f"the reply to call {reply.call_id}, not to call {request.call_id}{detail}"
    return ""


class LocalChannel:
    """A host in this process, still through encoding: for tests and for single-host runs."""

    def __init__(self, host: AgentHost) -> None:
        self._host = host

    def begin(self, request: HostRequest) -> Waiter:
        reply = decode_reply(self._host.handle_bytes(encode_request(request)))
        wrong = check_reply(reply, request, self._host.agent.name)
        if wrong:
            raise RemoteAgentError(f"agent {self._host.agent.name!r} sent {wrong}")
        return lambda: reply


class _Forward:
    """The handler of one of a remote agent's subscriptions. The bus may `begin` it for
    several agents at once and finish them in subscription order (see InProcessBus)."""

    def __init__(self, agent: RemoteAgent, index: int, ignores: tuple[Ignore, ...]) -> None:
        self._agent = agent
        self._index = index
        self._ignores = ignores

    def __call__(self, envelope: Envelope) -> None:
        self.begin(envelope)()

    def begin(self, envelope: Envelope) -> Callable[[], None]:
        agent = self._agent
        if self._ignores and any(rule.ignores(envelope.payload) for rule in self._ignores):
            # The handler would return at once: no call, nothing sent. Checking, it is held
            # back instead, so that the host fails the run if the handler does act on it.
            agent.deliveries_ignored += 1
            if agent.check_ignored:
                agent._heard(envelope)
                agent._defer(Deferred(self._index, agent.now_s(), envelope))
            return _nothing
        agent._heard(envelope)
        if self._index in agent._quiet or (
            agent.hold_back is not None and agent.hold_back(envelope, agent.name)
        ):
            agent._defer(Deferred(self._index, agent.now_s(), envelope))
            return _nothing
        waiter = agent._begin("deliver", envelope=envelope, subscription=self._index)
        return lambda: agent._apply(waiter())


def _nothing() -> None:
    pass


class RemoteAgent(Agent):
    """Stands in, inside the runtime, for an agent that runs in an `AgentHost`.

    Deliveries for which `hold_back(envelope, name)` holds are held back and sent with the next
    call (see the module docstring); at most `max_deferred` wait at a time. Deliveries the agent
    declared it ignores (`Agent.ignored_deliveries`) are not sent at all; with `check_ignored`
    they are held back instead, so that the host checks they change nothing it can see.

    With `travel` (the map's travel times, as the agent's), a tick the agent's `TravelWatch`
    rules out is not sent either, from the robot pose of the deliveries it got; it is sent once
    it is due within WATCH_MARGIN_S."""

    def __init__(
        self,
        name: str,
        channel: HostChannel,
        *,
        hold_back: HoldBack | None = None,
        max_deferred: int = MAX_DEFERRED,
        check_ignored: bool = False,
        travel: Travel | None = None,
    ) -> None:
        super().__init__(name)
        self._channel = channel
        self._calls = 0
        self._hooks: frozenset[str] = frozenset()
        self._tick_at_s: float | None = None
        self._wants_idle = True
        self._idle_from_s: float | None = None
        self._waiting_for = ""
        self._wake_at_s: float | None = None
        self._deferred: list[Deferred] = []
        self._quiet: frozenset[int] = frozenset()  # subscriptions held back, as the host said
        self._max_deferred = max_deferred
        self.hold_back = hold_back
        self.check_ignored = check_ignored
        self.travel = travel
        self.pose: Pose2D | None = None  # the robot's, as the agent last heard (with `travel`)
        self._watch: TravelWatch | None = None
        self.ticks_watched = 0  # ticks not sent because the travel watch ruled them out
        self.calls_made = 0
        self.deliveries_deferred = 0
        self.deliveries_ignored = 0
        self.syncs = 0  # calls made only to send held-back deliveries (too many waited)

    def _call(self, kind: str, **fields: object) -> HostReply:
        return self._begin(kind, **fields)()

    def _begin(self, kind: str, **fields: object) -> Callable[[], HostReply]:
        self._calls += 1
        self.calls_made += 1
        deferred, self._deferred = tuple(self._deferred), []
        request = HostRequest(self._calls, kind, self.now_s(), deferred=deferred, **fields)  # type: ignore[arg-type]
        waiter = self._channel.begin(request)

        def finish() -> HostReply:
            reply = waiter()
            if reply.error:
                raise RemoteAgentError(f"agent {self.name!r} failed: {reply.error}")
            self._tick_at_s = reply.tick_at_s
            self._wants_idle = reply.wants_idle
            self._idle_from_s = reply.idle_from_s
            self._waiting_for = reply.waiting_for
            self._wake_at_s = reply.wake_at_s
            self._quiet = frozenset(reply.quiet)
            self._watch = reply.watch
            return reply

        return finish

    def _heard(self, envelope: Envelope) -> None:
        """A delivery reaches the agent (now or with its next call)."""
        if self.travel is not None:
            pose = robot_pose_in(envelope.payload)
            if pose is not None:
                self.pose = pose  # where the agent, too, now thinks the robot is

    def _defer(self, item: Deferred) -> None:
        self._deferred.append(item)
        self.deliveries_deferred += 1
        if len(self._deferred) >= self._max_deferred:
            self._sync()

    def _sync(self) -> None:
        """Send the held-back deliveries now."""
        if self._deferred:
            self.syncs += 1
            self._apply(self._call("sync"))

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

    def start(self) -> None:
        self.begin_start()()

    def begin_start(self) -> Callable[[], None]:
        waiter = self._begin("start")

        def finish() -> None:
            reply = waiter()
            self._hooks = frozenset(reply.hooks)
            for index, pattern in enumerate(reply.subscriptions):
                ignores = tuple(rule for rule in reply.ignores if rule.pattern == pattern)
                self.subscribe(pattern, _Forward(self, index, ignores))
            self._apply(reply)

        return finish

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
            return _nothing
        # The agent said, in its last reply, that this call would do nothing.
        wake = self._wake_at_s
        if (
            hook == "on_tick"
            and self._tick_at_s is not None
            and self.now_s() < self._tick_at_s
            and (wake is None or self.now_s() < wake)
        ):
            return _nothing
        if hook == "on_tick" and self._watch_holds(wake):
            self.ticks_watched += 1
            return _nothing
        if hook == "on_idle" and (
            not self._wants_idle
            or (self._idle_from_s is not None and self.now_s() < self._idle_from_s)
        ):
            return _nothing
        waiter = self._begin(kind)
        return lambda: self._apply(waiter())

    def _watch_holds(self, wake: float | None) -> bool:
        watch, travel, pose, now = self._watch, self.travel, self.pose, self.now_s()
        if watch is None or travel is None or pose is None or (wake is not None and now >= wake):
            return False
        return now + travel(pose, watch.goal) + WATCH_MARGIN_S < watch.due_s

    def waiting_for(self) -> str:
        self._sync()  # its words must reflect every delivery, held back or not
        return self._waiting_for

    def wake_at_s(self) -> float | None:
        return self._wake_at_s

    def stop(self) -> None:
        self.begin_stop()()

    def begin_stop(self) -> Callable[[], None]:
        waiter = self._begin("stop")
        return lambda: self._apply(waiter())


def hosted(
    agents: list[Agent],
    keep_local: Callable[[Agent], bool],
    *,
    hold_back: HoldBack | None = state_only,
    check_ignored: bool = False,
    travel: Travel | None = None,
) -> list[Agent]:
    """Replace every agent but those kept local with a RemoteAgent on an in-process host."""
    return [
        a
        if keep_local(a)
        else RemoteAgent(
            a.name,
            LocalChannel(AgentHost(a)),
            hold_back=hold_back,
            check_ignored=check_ignored,
            travel=travel,
        )
        for a in agents
    ]


__all__ = [
    "MAX_DEFERRED",
    "WATCH_MARGIN_S",
    "AgentHost",
    "CallJournal",
    "DeferralError",
    "Deferred",
    "HoldBack",
    "HostChannel",
    "HostReply",
    "HostRequest",
    "HostService",
    "LocalChannel",
    "RemoteAgent",
    "RemoteAgentError",
    "ReplayError",
    "Travel",
    "check_reply",
    "hosted",
    "state_only",
    "topic_matches",
]
