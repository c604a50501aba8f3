"""SkillServer and SkillClient over the bus, against the real library simulator."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from activeobs.core.clock import VirtualClock
from activeobs.robot.skills import (
    NavigateGoal,
    PickGoal,
    ScanGoal,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import InProcessBus
from activeobs.runtime.messages import (
    BridgedFeedback,
    BridgedResult,
    Envelope,
    SkillControl,
    SkillStateUpdate,
)
from activeobs.runtime.skill_client import SkillClient
from activeobs.runtime.skill_server import SkillServer
from activeobs.scenario import Scenario
from activeobs.sim.backend import SimBackend
from activeobs.sim.registry import make


class Client(Agent):
    """An execution agent reduced to its skill client; it records what comes back to it."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.skills = SkillClient(self)
        self.results: list[SkillResult] = []
        self.states: list[SkillStateUpdate] = []

    def on_start(self) -> None:
        self.skills.start()

    def send(self, goal: SkillGoal) -> str:
        return self.skills.send(goal, self.results.append, self.states.append)


@dataclass
class Bridge:
    clock: VirtualClock
    bus: InProcessBus
    sim: SimBackend
    server: SkillServer
    clients: dict[str, Client]
    sent: list[Envelope] = field(default_factory=list)

    def step(self, until_s: float) -> None:
        """What the runtime does each step: the world, the clock, the ticks, delivery."""
        self.sim.advance(until_s)
        self.clock.advance_to(until_s)
        for agent in (self.server, *self.clients.values()):
            agent.tick(until_s)
        self.bus.dispatch()

    def run_until_result(self, client: Client, max_s: float = 300.0) -> SkillResult:
        count = len(client.results)
        while len(client.results) == count:
            upcoming = self.sim.next_event_s()
            now = self.clock.now_s()
            assert now < max_s, "no result in time"
            self.step(min(now + 0.5, upcoming) if upcoming is not None else now + 0.5)
        return client.results[-1]

    def on(self, topic: str) -> list[Envelope]:
        return [e for e in self.sent if e.topic == topic]


@pytest.fixture
def bridge(library_scenario: Scenario) -> Bridge:
    sim = make("world", library_scenario)
    sim.reset(seed=1)
    clock = VirtualClock()
    bus = InProcessBus(clock)
    b = Bridge(clock, bus, sim, SkillServer(sim), {n: Client(n) for n in ("a", "b")})
    bus.subscribe("**", b.sent.append, subscriber="recorder")
    for agent in (b.server, *b.clients.values()):
        agent.attach(bus, clock)
        agent.start()
    bus.dispatch()
    return b


def test_a_goal_runs_on_the_simulator_under_the_client_goal_id(bridge: Bridge) -> None:
    a = bridge.clients["a"]
    goal_id = a.send(NavigateGoal(place="shelf_1"))
    assert goal_id == "a#1"
    bridge.bus.dispatch()
    result = bridge.run_until_result(a)
    assert (result.goal_id, result.state) == ("a#1", SkillState.SUCCEEDED)
    target = bridge.sim.floorplan.place("shelf_1").access_pose
    assert result.pose.distance_to(target) < 1e-6
    assert result.elapsed_s > 0.0 and result.distance_m > 0.0
    # Every message about the goal names the client's id, never the simulator's.
    feedback = [e.payload for e in bridge.on(topics.ROBOT_FEEDBACK)]
    assert feedback and all(isinstance(f, BridgedFeedback) for f in feedback)
    assert {f.feedback.goal_id for f in feedback if isinstance(f, BridgedFeedback)} == {"a#1"}
    [bridged] = [e.payload for e in bridge.on(topics.ROBOT_RESULT)]
    assert isinstance(bridged, BridgedResult) and bridged.goal == NavigateGoal(place="shelf_1")
    assert bridge.sim.state("g1") is SkillState.SUCCEEDED


def test_results_reach_only_the_client_that_sent_the_goal(bridge: Bridge) -> None:
    a, b = bridge.clients["a"], bridge.clients["b"]
    a.send(ScanGoal(place="shelf_1"))
    bridge.bus.dispatch()
    first = bridge.run_until_result(a)
    assert first.scan is not None
    b_id = b.send(NavigateGoal(place="table_1"))
    assert b_id == "b#1"  # ids are per client; the server keeps them apart
    bridge.bus.dispatch()
    second = bridge.run_until_result(b)
    assert second.goal_id == "b#1"
    assert [r.goal_id for r in a.results] == ["a#1"]
    assert [r.goal_id for r in b.results] == ["b#1"]
    assert bridge.sim.state("g2") is SkillState.SUCCEEDED


def test_suspend_and_resume_are_mapped_and_confirmed(bridge: Bridge) -> None:
    a = bridge.clients["a"]
    goal_id = a.send(NavigateGoal(place="shelf_4"))
    bridge.bus.dispatch()
    bridge.step(2.0)
    a.skills.control(goal_id, "suspend")
    bridge.bus.dispatch()
    assert [(s.goal_id, s.state) for s in a.states] == [(goal_id, SkillState.SUSPENDED)]
    assert bridge.sim.state("g1") is SkillState.SUSPENDED
    a.skills.control(goal_id, "resume")
    bridge.bus.dispatch()
    assert a.states[-1].state is SkillState.ACTIVE
    assert bridge.run_until_result(a).state is SkillState.SUCCEEDED


def test_a_goal_the_backend_refuses_becomes_a_failed_result(bridge: Bridge) -> None:
    a, b = bridge.clients["a"], bridge.clients["b"]
    b.send(PickGoal(object="book_1", place="nowhere"))
    bridge.bus.dispatch()  # no exception escapes
    a.send(NavigateGoal(place="shelf_4"))
    b.send(NavigateGoal(place="table_1"))  # one goal at a time: the simulator raises SkillError
    bridge.bus.dispatch()
    assert [(r.goal_id, r.state) for r in b.results] == [
        ("b#1", SkillState.FAILED),
        ("b#2", SkillState.FAILED),
    ]
    assert "unknown place 'nowhere'" in b.results[0].reason
    assert "one goal at a time" in b.results[1].reason
    # The running goal is untouched.
    assert bridge.run_until_result(a).state is SkillState.SUCCEEDED


def test_a_control_for_an_unknown_goal_is_answered_not_raised(bridge: Bridge) -> None:
    bridge.bus.publish(topics.ROBOT_CONTROL, SkillControl("z#9", "cancel"), sender="z")
    bridge.bus.dispatch()
    [reply] = [e.payload for e in bridge.on(topics.ROBOT_STATE)]
    assert isinstance(reply, SkillStateUpdate)
    assert (reply.goal_id, reply.state, reply.reason) == (
        "z#9",
        SkillState.FAILED,
        "unknown goal id",
    )


def test_a_refused_control_reports_the_goal_state(bridge: Bridge) -> None:
    a = bridge.clients["a"]
    goal_id = a.send(ScanGoal(place="shelf_1"))
    bridge.bus.dispatch()
    a.skills.control(goal_id, "suspend")  # only navigation can be suspended
    a.skills.control(goal_id, "jump")  # not an operation at all
    bridge.bus.dispatch()
    assert [s.state for s in a.states] == [SkillState.ACTIVE, SkillState.ACTIVE]
    assert all(s.reason.startswith("refused: ") for s in a.states)
    assert "jump" in a.states[1].reason
    assert bridge.run_until_result(a).state is SkillState.SUCCEEDED


def test_a_cancel_ends_the_goal_with_a_canceled_result(bridge: Bridge) -> None:
    a = bridge.clients["a"]
    goal_id = a.send(NavigateGoal(place="shelf_6"))
    bridge.bus.dispatch()
    bridge.step(1.0)
    a.skills.control(goal_id, "cancel")
    bridge.bus.dispatch()
    assert [(r.goal_id, r.state) for r in a.results] == [(goal_id, SkillState.CANCELED)]
    assert not a.skills.owns(goal_id)  # the handler is gone with the result
