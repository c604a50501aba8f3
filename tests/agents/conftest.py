"""Fakes for agent unit tests: a clock we move by hand, a bus that records, a flat map."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import pytest

from activeobs.core.clock import VirtualClock
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import InProcessBus
from activeobs.runtime.messages import Envelope, Payload
from activeobs.world.pose import Pose2D


class FlatMap:
    """No obstacles, 1 m/s, no turning: travel time is the straight-line distance."""

    def __init__(self, places: dict[str, Pose2D], viewpoints: dict[str, tuple[Pose2D, ...]]):
        self.places = places
        self.views = viewpoints
        self.scan_s = 8.0

    def travel_s(self, start: Pose2D, goal: Pose2D) -> float:
        return start.distance_to(goal)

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


@pytest.fixture
def harness() -> Callable[[Agent], Harness]:
    def make(agent: Agent) -> Harness:
        clock = VirtualClock()
        bus = InProcessBus(clock)
        h = Harness(clock, bus, agent)
        bus.subscribe("**", h.sent.append, subscriber="recorder")
        agent.attach(bus, clock)
        agent.start()
        h.settle()
        return h

    return make
