"""The runtime: owns the clock and the agents' lifecycle, and steps virtual time.

Each step: move virtual time to the next tick or the next simulator event, whichever is first;
let agents see the new time (`on_tick`); deliver every message; then let agents decide on the
settled state (`on_idle`) until nobody has anything more to say. An exception in an agent ends
the run with a report naming the agent and the message.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Protocol

from activeobs.core.clock import VirtualClock, WallClock
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import DeliveryError, InProcessBus, LivelockError
from activeobs.runtime.messages import Envelope, RunFinished


class VirtualWorld(Protocol):
    """What the runtime needs of a simulator to step it."""

    def advance(self, until_s: float) -> object: ...

    def next_event_s(self) -> float | None: ...


class AgentHookError(RuntimeError):
    """An agent raised in start, tick, idle or stop: the run stops and names it."""

    def __init__(self, agent: str, hook: str, cause: BaseException) -> None:
        self.agent = agent
        self.cause = cause
        super().__init__(f"agent {agent!r} failed in {hook}: {type(cause).__name__}: {cause}")


class RunStalledError(RuntimeError):
    pass


@dataclass(frozen=True)
class RunOutcome:
    finished: RunFinished | None
    end_s: float
    messages: int
    reason: str

    @property
    def success(self) -> bool:
        return self.finished is not None and self.finished.success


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
        max_idle_rounds: int = 50,
    ) -> None:
        names = [a.name for a in agents]
        if len(set(names)) != len(names):
            raise ValueError(f"agent names must be unique: {names}")
        self._clock = clock
        self._bus = bus
        self._agents = agents
        self._world = world
        self._tick_s = tick_s
        self._max_time_s = max_time_s
        self._max_idle_rounds = max_idle_rounds
        self._finished: RunFinished | None = None

    def _on_finished(self, envelope: Envelope) -> None:
        if isinstance(envelope.payload, RunFinished) and self._finished is None:
            self._finished = envelope.payload

    def run(self) -> RunOutcome:
        self._bus.subscribe(topics.RUN_FINISHED, self._on_finished, subscriber="runtime")
        for agent in self._agents:
            agent.attach(self._bus, self._clock)
        for agent in self._agents:
            with _naming(agent, "start"):
                agent.start()
        self._settle()
        if isinstance(self._clock, WallClock):
            self._run_wall(self._clock)
        else:
            self._run_virtual(self._clock)
        for agent in self._agents:
            with _naming(agent, "stop"):
                agent.stop()
        end = self._clock.now_s()
        if self._finished is None:
            return RunOutcome(None, end, self._bus.delivered, f"stopped at the limit {end:.0f} s")
        return RunOutcome(self._finished, end, self._bus.delivered, self._finished.reason)

    def _run_wall(self, clock: WallClock) -> None:
        """Real time: the robot moves on its own; agents see it every tick."""
        next_s = clock.now_s()
        while self._finished is None and clock.now_s() < self._max_time_s:
            next_s += self._tick_s
            clock.sleep_until(next_s)
            now = clock.now_s()
            self._world.advance(now)
            self._all("tick", now)
            self._settle()

    def _run_virtual(self, clock: VirtualClock) -> None:
        """Virtual time: jump to the next tick or simulator event, whichever comes first."""
        stalled = 0
        while self._finished is None:
            now = clock.now_s()
            if now >= self._max_time_s:
                break
            target = min(now + self._tick_s, self._max_time_s)
            upcoming = self._world.next_event_s()
            if upcoming is not None and upcoming < target:
                target = max(upcoming, now)
            stalled = stalled + 1 if target <= now else 0
            if stalled > 1000:
                raise RunStalledError(f"virtual time is stuck at {now:.3f} s")
            self._world.advance(target)
            clock.advance_to(target)
            self._all("tick", target)
            self._settle()

    def _all(self, hook: str, now_s: float) -> None:
        """Tick (or idle) every agent in order. Agents in other processes are started first
        and completed in order, which gives the same messages as one after the other: agents
        share nothing, and what they publish is only queued."""
        current = self._agents[0]
        try:
            started = []
            for agent in self._agents:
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
        raise RunStalledError(f"agents did not settle at t={now:.2f} s")
