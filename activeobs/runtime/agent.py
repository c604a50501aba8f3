"""The agent base class. The runtime owns the lifecycle; agents override small hooks.

    class MyAgent(Agent):
        def on_start(self) -> None:
            self.subscribe("plan/sequence", self.on_sequence)

Hooks: `on_start` (subscribe, publish initial messages), `on_tick(now_s)` (once per runtime
step, after virtual time moved), `on_idle(now_s)` (when every message of this instant has been
delivered: decide on settled knowledge, for example replan once for several changes), `on_stop`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import msgspec

from activeobs.core.clock import Clock
from activeobs.runtime.bus import Bus
from activeobs.runtime.messages import Decision, Envelope, Payload
from activeobs.world.pose import Pose2D

P = TypeVar("P")


class Ignore(msgspec.Struct, frozen=True, array_like=True):
    """Deliveries on subscription `pattern` that the agent's handler ignores outright (no
    state read or changed): those whose payload's `field`, as text, is one of `values`, or with
    `keep`, is none of them. A payload without the field is never ignored."""

    pattern: str
    field: str
    values: tuple[str, ...]
    keep: bool = False

    def ignores(self, payload: object) -> bool:
        value = getattr(payload, self.field, None)
        if value is None:
            return False  # not the payload the rule is about: the handler decides
        return (str(value) in self.values) != self.keep


class TravelWatch(msgspec.Struct, frozen=True, array_like=True):
    """`on_tick` does nothing while now + the robot's travel time to `goal` < `due_s`: a
    deadline that depends on where the robot is. The robot's pose is the agent's last known
    one, from what it received last of robot/pose, robot/feedback and robot/result (as
    `PoseWatch` keeps it); travel times are the map's (`MapServices.travel_s`)."""

    goal: Pose2D
    due_s: float


class Agent:
    """One agent: a name, a bus, a clock, and handlers. No state shared with other agents."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._bus: Bus | None = None
        self._clock: Clock | None = None

    # --- framework-owned lifecycle ------------------------------------------------------------

    def attach(self, bus: Bus, clock: Clock) -> None:
        self._bus = bus
        self._clock = clock

    def start(self) -> None:
        self.on_start()

    def tick(self, now_s: float) -> None:
        self.on_tick(now_s)

    def idle(self, now_s: float) -> None:
        self.on_idle(now_s)

    # --- hints for agents in other processes: skipping a call that would do nothing ----------

    def next_tick_s(self) -> float | None:
        """Before this time `on_tick` does nothing (None: it may act at any tick). Must never
        be late; the default says nothing."""
        return None

    def tick_watch(self) -> TravelWatch | None:
        """Read with `next_tick_s`: besides it, no tick is needed while the watch holds (see
        `TravelWatch`). Only state that messages change; the default watches nothing."""
        return None

    def wake_at_s(self) -> float | None:
        """A time at which `on_tick` must run even if it falls between two ticks (a deadline
        of the agent's own); None: none. The runtime steps time to it exactly."""
        return None

    def wants_idle(self) -> bool:
        """False only when `on_idle` would do nothing now."""
        return True

    def next_idle_s(self) -> float | None:
        """Read when `wants_idle()`: before this time `on_idle` does nothing, unless a message
        reaches the agent first (None: it may act now). Must never be late."""
        return None

    def quiet_subscriptions(self) -> frozenset[str]:
        """Subscription patterns whose handlers, in the agent's state now, publish nothing and
        change neither its other hints nor this answer: a runtime with the agent elsewhere may
        hold such deliveries back until the agent's next call. Only state that messages
        change, never the time or the robot's pose; the default names none."""
        return frozenset()

    def ignored_deliveries(self) -> tuple[Ignore, ...]:
        """Deliveries its handlers ignore, so that a runtime with the agent elsewhere need not
        send them. Read once, after `on_start`: the rules must not depend on the agent's state,
        and the handler should test them itself (`Ignore.ignores`) so that the two agree."""
        return ()

    def waiting_for(self) -> str:
        """What this agent waits for now, in words, for the report on a stalled run ("" when
        it waits for nothing). Agents override it; it must not change anything."""
        return ""

    def begin_tick(self, now_s: float) -> Callable[[], None] | None:
        """For agents in other processes: start the tick and return what completes it, so
        that several agents tick at once. None: tick synchronously."""
        return None

    def begin_idle(self, now_s: float) -> Callable[[], None] | None:
        return None

    def begin_start(self) -> Callable[[], None] | None:
        """As `begin_tick`, for `start`: agents in other processes start together."""
        return None

    def begin_stop(self) -> Callable[[], None] | None:
        return None

    def stop(self) -> None:
        self.on_stop()

    def warm_up(self) -> None:
        """Called by a process that hosts this agent alone, before it serves the first call:
        start what the agent's first calls would wait for (a planner's helper process). Must
        not change what the agent does; the default does nothing."""

    # --- hooks --------------------------------------------------------------------------------

    def on_start(self) -> None:
        """Subscribe and publish initial messages."""

    def on_tick(self, now_s: float) -> None:
        """Called once per runtime step."""

    def on_idle(self, now_s: float) -> None:
        """Called when the bus is quiet; may publish, which starts another round."""

    def on_stop(self) -> None:
        """Release resources."""

    # --- helpers for subclasses ---------------------------------------------------------------

    @property
    def bus(self) -> Bus:
        if self._bus is None:
            raise RuntimeError(f"agent {self.name!r} is not attached to a bus")
        return self._bus

    def now_s(self) -> float:
        if self._clock is None:
            raise RuntimeError(f"agent {self.name!r} has no clock")
        return self._clock.now_s()

    def publish(self, topic: str, payload: Payload) -> None:
        self.bus.publish(topic, payload, sender=self.name)

    def subscribe(self, pattern: str, handler: Callable[[Envelope], None]) -> None:
        self.bus.subscribe(pattern, handler, subscriber=self.name)

    def on_payload(self, pattern: str, kind: type[P], handler: Callable[[P], None]) -> None:
        """Subscribe and receive payloads of one type; another type on that topic is an error."""

        def typed(envelope: Envelope) -> None:
            payload = envelope.payload
            if not isinstance(payload, kind):
                raise TypeError(
                    f"{self.name} expected {kind.__name__} on {envelope.topic!r}, "
                    f"got {type(payload).__name__} from {envelope.sender!r}"
                )
            handler(payload)

        self.subscribe(pattern, typed)

    def decide(self, what: str, reason: str) -> None:
        """Record a decision and its reason in the run trace."""
        self.publish("trace/decision", Decision(self.name, what, reason, self.now_s()))
