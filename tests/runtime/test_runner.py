"""The runtime loop: stepping virtual time, finishing, and the ways a run can go wrong."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from activeobs.core.clock import VirtualClock
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import DeliveryError, InProcessBus
from activeobs.runtime.messages import RunFinished, StaleFact
from activeobs.runtime.outcome import Outcome
from activeobs.runtime.runner import RunOutcome, Runtime, StuckRuntimeError
from tests.conftest import on


class World:
    """A simulator stand-in: records how far it was advanced; may announce events."""

    def __init__(
        self, events_s: tuple[float, ...] = (), stuck: bool = False, busy: bool = True
    ) -> None:
        self.advanced_to: list[float] = []
        self._events_s = list(events_s)
        self._stuck = stuck
        self._busy = busy
        self._now_s = 0.0

    def advance(self, until_s: float) -> object:
        self.advanced_to.append(until_s)
        self._now_s = until_s
        self._events_s = [t for t in self._events_s if t > until_s]
        return None

    def robot_busy(self) -> bool:
        return self._busy

    def next_event_s(self) -> float | None:
        if self._stuck:
            return self._now_s  # an event "now" that never happens
        return self._events_s[0] if self._events_s else None


class Recorder(Agent):
    """Remembers its ticks and whether it was stopped."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.ticks: list[float] = []
        self.stopped = False

    def on_tick(self, now_s: float) -> None:
        self.ticks.append(now_s)

    def on_stop(self) -> None:
        self.stopped = True


class Finisher(Recorder):
    def __init__(self, at_s: float) -> None:
        super().__init__("finisher")
        self._at_s = at_s

    def on_tick(self, now_s: float) -> None:
        super().on_tick(now_s)
        if now_s >= self._at_s:
            self.publish(topics.RUN_FINISHED, RunFinished(now_s, True, ("book_1",), "done"))


class Talker(Agent):
    """Publishes at t = 1."""

    def on_tick(self, now_s: float) -> None:
        if now_s == 1.0:
            self.publish(topics.KNOWLEDGE_STALE, StaleFact(on("book_1", "shelf_1"), now_s, 0.5))


class Crasher(Agent):
    def on_start(self) -> None:
        self.subscribe(topics.KNOWLEDGE_STALE, self._boom)

    def _boom(self, _envelope: object) -> None:
        raise KeyError("book_1")


class Chatterbox(Agent):
    """Always has something more to say: the instant never settles."""

    def on_idle(self, now_s: float) -> None:
        self.publish(topics.KNOWLEDGE_STALE, StaleFact(on("book_1", "shelf_1"), now_s, 0.5))


class Waiter(Agent):
    """Asks once for something nobody answers, and says so."""

    def on_start(self) -> None:
        self.publish(topics.KNOWLEDGE_STALE, StaleFact(on("book_1", "shelf_1"), 0.0, 0.5))

    def waiting_for(self) -> str:
        return "the place of book_1"


def run(
    agents: list[Agent],
    world: World,
    *,
    tick_s: float = 1.0,
    max_time_s: float = 10.0,
    stall_after_s: float = 120.0,
) -> RunOutcome:
    clock = VirtualClock()
    runtime = Runtime(
        clock=clock,
        bus=InProcessBus(clock),
        agents=agents,
        world=world,
        tick_s=tick_s,
        max_time_s=max_time_s,
        stall_after_s=stall_after_s,
    )
    return runtime.run()


def test_a_run_ends_with_the_first_run_finished() -> None:
    finisher = Finisher(at_s=3.0)
    outcome = run([finisher], World())
    assert outcome.finished is not None and outcome.success
    assert outcome.end_s == 3.0
    assert outcome.reason == "done"
    assert finisher.ticks == [1.0, 2.0, 3.0]
    assert finisher.stopped


def test_a_run_that_never_finishes_stops_at_the_time_limit() -> None:
    world = World()
    agent = Recorder("idle")
    outcome = run([agent], world, tick_s=1.5, max_time_s=10.0)
    assert outcome.finished is None and not outcome.success
    assert outcome.end_s == 10.0
    assert outcome.outcome is Outcome.CAPPED
    assert outcome.reason == "stopped by the time cap at 10 s while still working"
    assert agent.ticks == [1.5, 3.0, 4.5, 6.0, 7.5, 9.0, 10.0]  # the last step is cut short
    assert world.advanced_to == agent.ticks
    assert agent.stopped


def test_an_idle_robot_in_an_unfinished_run_is_a_stall_with_who_waits_for_what() -> None:
    waiter, bystander = Waiter("task_exec.fetch"), Recorder("quiet")
    outcome = run(
        [waiter, bystander], World(busy=False), tick_s=1.0, max_time_s=1000.0, stall_after_s=30.0
    )
    assert outcome.outcome is Outcome.STALLED and outcome.finished is None
    assert outcome.end_s == 31.0  # idle from the first step at t = 1, for 30 s
    stalled = outcome.stalled
    assert stalled is not None and stalled.idle_s == 30.0
    waits = {w.agent: w for w in stalled.agents}
    assert waits["task_exec.fetch"].waiting_for == "the place of book_1"
    assert (waits["task_exec.fetch"].last_topic, waits["task_exec.fetch"].last_t_s) == (
        topics.KNOWLEDGE_STALE,
        0.0,
    )
    assert waits["quiet"].waiting_for == "" and waits["quiet"].last_topic == ""
    assert outcome.reason == (
        "stalled: the robot idled 30 s with the run unfinished - "
        "task_exec.fetch: the place of book_1"
    )


def test_a_busy_robot_is_never_a_stall() -> None:
    outcome = run([Waiter("w")], World(busy=True), max_time_s=500.0, stall_after_s=30.0)
    assert outcome.outcome is Outcome.CAPPED


def test_time_stops_at_each_world_event_between_ticks() -> None:
    world = World(events_s=(0.25, 2.5))
    agent = Recorder("r")
    run([agent], world, tick_s=1.0, max_time_s=4.0)
    assert agent.ticks == [0.25, 1.25, 2.25, 2.5, 3.5, 4.0]


def test_an_exception_in_an_agent_ends_the_run_naming_the_agent() -> None:
    with pytest.raises(DeliveryError) as caught:
        run([Talker("talker"), Crasher("crasher")], World())
    error = caught.value
    assert error.subscriber == "crasher"
    assert error.envelope.topic == topics.KNOWLEDGE_STALE and error.envelope.sender == "talker"
    assert isinstance(error.cause, KeyError)
    assert "agent 'crasher' failed on 'knowledge/stale' from 'talker' at t=1.00s" in str(error)


def test_agents_that_never_settle_raise_run_stalled() -> None:
    with pytest.raises(StuckRuntimeError, match=r"did not settle at t=0\.00 s"):
        run([Chatterbox("chatterbox")], World())


def test_a_world_whose_next_event_never_comes_raises_run_stalled() -> None:
    with pytest.raises(StuckRuntimeError, match=r"virtual time is stuck at 0\.000 s"):
        run([Recorder("r")], World(stuck=True))


def test_agent_names_must_be_unique() -> None:
    with pytest.raises(ValueError, match="unique"):
        run([Recorder("twin"), Recorder("twin")], World())


class Overlapping(Recorder):
    """Starts and stops in two halves, as an agent in another process does; logs each."""

    def __init__(self, name: str, log: list[str]) -> None:
        super().__init__(name)
        self._log = log

    def begin_start(self) -> Callable[[], None]:
        self._log.append(f"begin start {self.name}")
        return lambda: self._log.append(f"end start {self.name}")

    def begin_stop(self) -> Callable[[], None]:
        self._log.append(f"begin stop {self.name}")
        return lambda: self._log.append(f"end stop {self.name}")


class InOrder(Recorder):
    def __init__(self, name: str, log: list[str]) -> None:
        super().__init__(name)
        self._log = log

    def on_start(self) -> None:
        self._log.append(f"start {self.name}")

    def on_stop(self) -> None:
        self._log.append(f"stop {self.name}")


def test_agents_in_other_processes_start_and_stop_together_and_complete_in_order() -> None:
    log: list[str] = []
    agents: list[Agent] = [Overlapping("a", log), InOrder("b", log), Overlapping("c", log)]
    run(agents, World(), max_time_s=1.0)
    # Begun together; completed (and the agents between started) in the agents' order.
    assert log == [
        "begin start a",
        "begin start c",
        "end start a",
        "start b",
        "end start c",
        "begin stop a",
        "begin stop c",
        "end stop a",
        "stop b",
        "end stop c",
    ]
