"""The runtime: owns the clock and the agents' lifecycle, and steps virtual time.

Each step: move virtual time to the next tick or the next simulator event, whichever is first;
let agents see the new time (`on_tick`); deliver every message; then let agents decide on the
settled state (`on_idle`) until nobody has anything more to say. An exception in an agent ends
the run with a report naming the agent and the message.

A watchdog ends a run that cannot progress: when the robot has run no goal for `stall_after_s`
and the run is not finished, nothing that happens later will move it (agents wait for each
other, or for knowledge no one is getting). The run then stops as stalled, with what each agent
says it waits for and the last thing it published, instead of idling to the time cap.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from operator import methodcaller
from typing import Protocol

from activeobs.core.clock import VirtualClock, WallClock
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import DeliveryError, InProcessBus, LivelockError
from activeobs.runtime.messages import AgentWait, Envelope, RunFinished, RunStalled
from activeobs.runtime.outcome import Outcome


class VirtualWorld(Protocol):
    """What the runtime needs of a simulator to step it."""

    def advance(self, until_s: float) -> object: ...

    def next_event_s(self) -> float | None: ...

    def robot_busy(self) -> bool:
        """A goal is running on the robot."""
        ...


class AgentHookError(RuntimeError):
    """An agent raised in start, tick, idle or stop: the run stops and names it."""

    def __init__(self, agent: str, hook: str, cause: BaseException) -> None:
        self.agent = agent
        self.cause = cause
        super().__init__(f"agent {agent!r} failed in {hook}: {type(cause).__name__}: {cause}")


class StuckRuntimeError(RuntimeError):
    """Messages that never stop, or time that cannot move: a bug in an agent or a world."""


@dataclass(frozen=True)
class RunOutcome:
    finished: RunFinished | None
    end_s: float
    messages: int
    reason: str
    outcome: Outcome
    stalled: RunStalled | None = None

    @property
    def success(self) -> bool:
        return self.outcome is Outcome.SUCCEEDED


_HOOKS = ("tick", "idle")
_LIFECYCLE = ("start", "stop")  # every agent takes part, overriding them or not


def _overrides(agent: Agent, hook: str) -> bool:
    """Whether `agent` changes what Agent's `hook` does (tick and idle: itself, through its
    `on_` hook or its `begin_` hook; any other: itself)."""
    names = (hook, f"on_{hook}", f"begin_{hook}") if hook in _HOOKS else (hook,)
    return any(getattr(type(agent), n) is not getattr(Agent, n) for n in names)


@contextmanager
def _naming(agent: Agent, hook: str) -> Iterator[None]:
    try:
        yield
    except (DeliveryError, LivelockError, AgentHookError):
        raise
    except Exception as exc:
        raise AgentHookError(agent.name, hook, exc) from exc


class Runtime:
    def __init__(
        self,
        *,
        clock: VirtualClock | WallClock,
        bus: InProcessBus,
        agents: list[Agent],
        world: VirtualWorld,
        tick_s: float,
        max_time_s: float,
        stall_after_s: float = 120.0,
        max_idle_rounds: int = 50,
    ) -> None:
        names = [a.name for a in agents]
        if len(set(names)) != len(names):
            raise ValueError(f"agent names must be unique: {names}")
        self._clock = clock
        self._bus = bus
        self._agents = agents
        # Agents whose tick (idle) can do anything, in order: the others keep Agent's no-op
        # hooks, and skipping them is a fifth of an in-process run's time.
        self._acting = {hook: [a for a in agents if _overrides(a, hook)] for hook in _HOOKS}
        self._concurrent = {
            hook: any(_overrides(a, f"begin_{hook}") for a in agents)
            for hook in (*_HOOKS, *_LIFECYCLE)
        }
        self._waking = [a for a in agents if _overrides(a, "wake_at_s")]
        self._world = world
        self._tick_s = tick_s
        self._max_time_s = max_time_s
        self._max_idle_rounds = max_idle_rounds
        self._stall_after_s = stall_after_s
        self._finished: RunFinished | None = None
        self._stalled: RunStalled | None = None
        self._idle_since_s: float | None = None
        self._last_said: dict[str, tuple[str, float]] = {}

    def _on_finished(self, envelope: Envelope) -> None:
        if isinstance(envelope.payload, RunFinished) and self._finished is None:
            self._finished = envelope.payload

    def _on_any(self, envelope: Envelope) -> None:
        if not envelope.topic.startswith(("trace/", topics.ROBOT_FEEDBACK)):
            self._last_said[envelope.sender] = (envelope.topic, envelope.t_s)

    @property
    def _done(self) -> bool:
        return self._finished is not None or self._stalled is not None

    def _watch(self, now_s: float) -> None:
        """Stop the run once the robot has idled `stall_after_s` with nothing left to wait for."""
        if self._world.robot_busy() or self._bus.pending():
            self._idle_since_s = None
            return
        if self._idle_since_s is None:
            self._idle_since_s = now_s
            return
        idle_s = now_s - self._idle_since_s
        if idle_s < self._stall_after_s:
            return
        waits = []
        for agent in self._agents:
            topic, t_s = self._last_said.get(agent.name, ("", 0.0))
            waits.append(AgentWait(agent.name, agent.waiting_for(), topic, t_s))
        self._stalled = RunStalled(now_s, idle_s, tuple(waits))
        self._bus.publish(topics.RUN_STALLED, self._stalled, sender="runtime")
        self._bus.dispatch()

    def run(self) -> RunOutcome:
        self._bus.subscribe(topics.RUN_FINISHED, self._on_finished, subscriber="runtime")
        self._bus.subscribe("**", self._on_any, subscriber="runtime")
        for agent in self._agents:
            agent.attach(self._bus, self._clock)
        self._each("start")
        self._settle()
        if isinstance(self._clock, WallClock):
            self._run_wall(self._clock)
        else:
            self._run_virtual(self._clock)
        self._each("stop")
        end = self._clock.now_s()
        delivered = self._bus.delivered
        if self._finished is not None:
            outcome = Outcome.SUCCEEDED if self._finished.success else Outcome.FAILED
            return RunOutcome(self._finished, end, delivered, self._finished.reason, outcome)
        if self._stalled is not None:
            reason = stall_summary(self._stalled)
            return RunOutcome(None, end, delivered, reason, Outcome.STALLED, self._stalled)
        reason = f"stopped by the time cap at {end:.0f} s while still working"
        return RunOutcome(None, end, delivered, reason, Outcome.CAPPED)

    def _run_wall(self, clock: WallClock) -> None:
        """Real time: the robot moves on its own; agents see it every tick."""
        next_s = clock.now_s()
        while not self._done and clock.now_s() < self._max_time_s:
            next_s += self._tick_s
            clock.sleep_until(next_s)
            now = clock.now_s()
            self._world.advance(now)
            self._all("tick", now)
            self._settle()
            self._watch(now)

    def _run_virtual(self, clock: VirtualClock) -> None:
        """Virtual time: jump to the next tick or simulator event, whichever comes first."""
        stalled = 0
        while not self._done:
            now = clock.now_s()
            if now >= self._max_time_s:
                break
            target = min(now + self._tick_s, self._max_time_s)
            upcoming = self._world.next_event_s()
            if upcoming is not None and upcoming < target:
                target = max(upcoming, now)
            for agent in self._waking:
                wake = agent.wake_at_s()
                if wake is not None and now < wake < target:
                    target = wake
            stalled = stalled + 1 if target <= now else 0
            if stalled > 1000:
                raise StuckRuntimeError(f"virtual time is stuck at {now:.3f} s")
            self._world.advance(target)
            clock.advance_to(target)
            self._all("tick", target)
            self._settle()
            self._watch(target)

    def _each(self, hook: str) -> None:
        """Start (or stop) every agent in order. As with `_all`, agents in other processes are
        begun first and completed in order: what they publish and subscribe is only recorded,
        so the bus ends up as if they had started one after the other."""
        call, begin = methodcaller(hook), methodcaller(f"begin_{hook}")
        started: list[Callable[[], None] | None] = [None] * len(self._agents)
        if self._concurrent[hook]:
            for i, agent in enumerate(self._agents):
                with _naming(agent, hook):
                    started[i] = begin(agent)
        for agent, done in zip(self._agents, started, strict=True):
            with _naming(agent, hook):
                if done is not None:
                    done()
                else:
                    call(agent)

    def _all(self, hook: str, now_s: float) -> None:
        """Tick (or idle) every agent in order. Agents in other processes are started first
        and completed in order, which gives the same messages as one after the other: agents
        share nothing, and what they publish is only queued."""
        agents = self._acting[hook]
        if not agents:
            return
        current = agents[0]
        try:
            if not self._concurrent[hook]:
                for agent in agents:
                    current = agent
                    if hook == "tick":
                        agent.tick(now_s)
                    else:
                        agent.idle(now_s)
                return
            started = []
            for agent in agents:
                current = agent
                begun = agent.begin_tick(now_s) if hook == "tick" else agent.begin_idle(now_s)
                started.append((agent, begun))
            for agent, done in started:
                current = agent
                if done is not None:
                    done()
                elif hook == "tick":
                    agent.tick(now_s)
                else:
                    agent.idle(now_s)
        except (DeliveryError, LivelockError, AgentHookError):
            raise
        except Exception as exc:
            raise AgentHookError(current.name, hook, exc) from exc

    def _settle(self) -> None:
        self._bus.dispatch()
        now = self._clock.now_s()
        for _ in range(self._max_idle_rounds):
            self._all("idle", now)
            if self._bus.pending() == 0:
                return
            self._bus.dispatch()
        raise StuckRuntimeError(f"agents did not settle at t={now:.2f} s")


def stall_summary(stalled: RunStalled) -> str:
    """One line: how long the robot idled and who waits for what."""
    waits = "; ".join(f"{w.agent}: {w.waiting_for}" for w in stalled.agents if w.waiting_for)
    return (
        f"stalled: the robot idled {stalled.idle_s:.0f} s with the run unfinished"
        f"{' - ' + waits if waits else ''}"
    )
