"""Agent unit tests: real domains, a clock we move by hand, a bus that records, a flat map.

Each test drives one agent; the test itself plays every other agent by publishing on the topics
of `activeobs.runtime.topics`. `make_harness` also works inside hypothesis tests, where
function-scoped fixtures cannot be used.

The domains are real: the packaged library scenario's, and the ward of `ward/` (a scenario and
a domain folder of its own: medicine from a cabinet to a patient who walks between rooms), whose
two observable predicates and non-observable goal keep the agents honest about being generic.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import pytest

from activeobs.core.clock import VirtualClock
from activeobs.domain.facts import Fact
from activeobs.domain.specs import Observable
from activeobs.domains.pddl import PddlDomain
from activeobs.domains.registry import make_domain
from activeobs.robot.skills import FailureKind, SkillResult, SkillState
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import InProcessBus
from activeobs.runtime.messages import (
    BeliefChange,
    BridgedResult,
    Envelope,
    KnowledgeDelta,
    Payload,
    SkillRequest,
)
from activeobs.scenario import default_scenario_path, load_scenario
from activeobs.world.pose import Pose2D

WARD_YAML = Path(__file__).resolve().parent / "ward" / "ward.yaml"


@cache
def library() -> PddlDomain:
    """The library domain of the packaged scenario (loaded and checked like any scenario file;
    `.scenario` is the scenario)."""
    return make_domain(load_scenario(default_scenario_path()))


@cache
def ward() -> PddlDomain:
    """The ward's domain, for the ward scenario."""
    return make_domain(load_scenario(WARD_YAML))


def locators_of(domain: PddlDomain, *extra: str) -> Mapping[str, Observable]:
    """Object -> its observable predicate, for the scenario's objects, as a run wires them;
    `extra` names objects of the first located type that the scenario does not list (a book
    nobody asked for)."""
    found = {o.name: domain.locator_of(o.name) for o in domain.scenario.objects}
    located = {name: loc for name, loc in found.items() if loc is not None}
    first = next(iter(located.values()))
    return {**located, **{name: first for name in extra}}


class FlatMap:
    """1 m/s, no turning: travel time is the straight-line distance times `path_factor`.

    A factor above 1 stands for paths around obstacles: the straight-line `lower_bound_s` then
    underestimates, as it does on a real map.
    """

    def __init__(
        self,
        places: dict[str, Pose2D],
        viewpoints: dict[str, tuple[Pose2D, ...]],
        *,
        path_factor: float = 1.0,
    ):
        self.places = places
        self.views = viewpoints
        self.scan_s = 8.0
        self.path_factor = path_factor
        self.max_speed_mps = 1.0

    def travel_s(self, start: Pose2D, goal: Pose2D) -> float:
        return start.distance_to(goal) * self.path_factor

    def lower_bound_s(self, start: Pose2D, goal: Pose2D) -> float:
        return start.distance_to(goal)

    def access_pose(self, place: str) -> Pose2D:
        return self.places[place]

    def viewpoints(self, place: str) -> tuple[Pose2D, ...]:
        return self.views.get(place, ())

    def scan_work_s(self, pose: Pose2D, place: str) -> float:
        return self.scan_s


@dataclass
class Harness:
    """One agent under test on a real in-process bus; everything else is us."""

    clock: VirtualClock
    bus: InProcessBus
    agent: Agent
    sent: list[Envelope] = field(default_factory=list)

    def send(self, topic: str, payload: Payload, sender: str = "test") -> None:
        self.bus.publish(topic, payload, sender=sender)
        self.settle()

    def request(self, topic: str, payload: Payload, on_reply: Callable[[Envelope], None]) -> None:
        self.bus.request(topic, payload, sender="test", on_reply=on_reply)
        self.settle()

    def settle(self) -> None:
        self.bus.dispatch()
        self.agent.idle(self.clock.now_s())
        self.bus.dispatch()

    def at(self, t_s: float) -> None:
        self.clock.advance_to(t_s)
        self.agent.tick(t_s)
        self.settle()

    def published(self, topic_prefix: str) -> list[Payload]:
        return [
            e.payload
            for e in self.sent
            if e.sender == self.agent.name and e.topic.startswith(topic_prefix)
        ]

    def envelopes(self, topic: str) -> list[Envelope]:
        """What the agent sent on exactly `topic`, with the envelopes (to reply to requests)."""
        return [e for e in self.sent if e.sender == self.agent.name and e.topic == topic]

    def reply(self, request: Envelope, payload: Payload, sender: str = "test") -> None:
        self.bus.reply(request, payload, sender=sender)
        self.settle()

    def goals(self) -> list[SkillRequest]:
        """Skill goals the agent sent to the robot, oldest first."""
        return [p for p in self.published(topics.ROBOT_GOAL) if isinstance(p, SkillRequest)]

    def finish_goal(
        self,
        request: SkillRequest,
        state: SkillState,
        pose: Pose2D,
        *,
        reason: str = "",
        result: SkillResult | None = None,
        failure: FailureKind | None = None,
    ) -> None:
        """Play the robot: end the goal of `request` (`result` overrides the plain one)."""
        ended = result or SkillResult(
            request.goal_id, self.clock.now_s(), state, reason, pose, 0.0, 0.0, failure=failure
        )
        self.send(topics.ROBOT_RESULT, BridgedResult(ended, request.goal), sender="robot")


def make_harness(agent: Agent) -> Harness:
    clock = VirtualClock()
    bus = InProcessBus(clock)
    h = Harness(clock, bus, agent)
    bus.subscribe("**", h.sent.append, subscriber="recorder")
    agent.attach(bus, clock)
    agent.start()
    h.settle()
    return h


@pytest.fixture
def harness() -> Callable[[Agent], Harness]:
    return make_harness


def change(
    kind: str, fact: Fact, t_s: float, confidence: float = 1.0, source: str = "observed"
) -> BeliefChange:
    """One knowledge change as the knowledge agent would publish it."""
    return BeliefChange(kind, fact, source, t_s, confidence)


def delta(t_s: float, *changes: BeliefChange, snapshot: bool = False) -> KnowledgeDelta:
    return KnowledgeDelta(t_s, changes, snapshot=snapshot)
