"""Decision and scheduling latency per step, with 100 and 10,000 facts in the knowledge base.

One agent at a time on an in-process bus; each figure is the wall time for the agent to handle
one message and publish what follows from it (median and p99 over repeats):
- knowledge: a scan report (10 sightings, one covered place) applied and broadcast;
- knowledge tick: the per-step check for beliefs whose confidence crossed the threshold;
- observation decision: Algorithm 1 over a 12-step sequence, with a replica of the whole base;
- task decision: the check whether a knowledge change touches the remaining plan (no replan);
- scheduler: the deadline-safe admission of an observation request (with its path queries);
- observation execution: the search for the cheapest detour on the default map.

    python benchmarks/bench_agents.py
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from activeobs.agents.knowledge import KnowledgeAgent
from activeobs.agents.map_services import FloorPlanServices
from activeobs.agents.observation_decision import ObservationDecisionAgent
from activeobs.agents.observation_exec import ObservationExecAgent
from activeobs.agents.scheduler import SchedulerAgent
from activeobs.core.clock import VirtualClock
from activeobs.domain.behaviors import ObservationGoal, ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.knowledge.base import KnowledgeBase, Source
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.robot.skills import MarkerSighting, NavigateGoal, ScanReport, SkillFeedback
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import InProcessBus
from activeobs.runtime.messages import (
    BridgedFeedback,
    KnowledgeUpdate,
    ObservationAssignment,
    ScheduleRequest,
    StepState,
    StepStatus,
    TaskSequence,
)
from activeobs.scenario import load_scenario
from activeobs.schemes.active import ActiveScheme
from activeobs.world.pose import Pose2D

DECAY = ExponentialDecay({"on": 600.0}, 600.0)
BOOKS_PER_PLACE = 10


def stats_ms(samples: list[float]) -> str:
    ordered = sorted(samples)
    p99 = ordered[min(len(ordered) - 1, int(0.99 * len(ordered)))]
    return f"median {statistics.median(ordered) * 1e3:8.3f} ms   p99 {p99 * 1e3:8.3f} ms"


def filled_kb(n_facts: int) -> KnowledgeBase:
    kb = KnowledgeBase(DECAY)
    for i in range(n_facts):
        kb.tell(
            Fact("on", (f"b{i}", f"p{i // BOOKS_PER_PLACE}")),
            t_s=-float(i % 900),
            source=Source.PRIOR,
            confidence=0.9,
        )
    return kb


def attach(agent: Agent) -> tuple[InProcessBus, VirtualClock]:
    clock = VirtualClock()
    bus = InProcessBus(clock)
    agent.attach(bus, clock)
    agent.start()
    bus.dispatch()
    return bus, clock


def timed(repeats: int, action: Callable[[int], None]) -> list[float]:
    samples = []
    for i in range(repeats):
        t0 = time.perf_counter()
        action(i)
        samples.append(time.perf_counter() - t0)
    return samples


def bench_knowledge(n: int) -> tuple[list[float], list[float]]:
    agent = KnowledgeAgent(filled_kb(n), threshold=0.6, watched_objects=("b0", "b1", "b2"))
    bus, clock = attach(agent)

    def scan(i: int) -> None:
        place = f"p{i % (n // BOOKS_PER_PLACE)}"
        first = (i % (n // BOOKS_PER_PLACE)) * BOOKS_PER_PLACE
        sightings = tuple(MarkerSighting(k, f"b{k}", place) for k in range(first, first + 9))
        # One book seen here that was believed elsewhere: a retraction as well.
        sightings += (MarkerSighting(i, f"b{(first + 57) % n}", place),)
        report = ScanReport(clock.now_s(), Pose2D(0.0, 0.0), sightings, (place,))
        bus.publish(
            topics.KNOWLEDGE_UPDATE,
            KnowledgeUpdate(clock.now_s(), "scan", scan=report),
            sender="bench",
        )
        bus.dispatch()

    scans = timed(300, scan)

    def tick(i: int) -> None:
        clock.advance_to(clock.now_s() + 0.5)
        agent.tick(clock.now_s())
        bus.dispatch()

    ticks = timed(2000, tick)
    return scans, ticks


def sequence(n_steps: int) -> tuple[TaskStep, ...]:
    steps = []
    for k in range(n_steps // 2):
        fact = Fact("on", (f"b{k}", f"p{k}"))
        steps.append(
            TaskStep(
                f"p1.{2 * k}",
                "goto_shelf",
                ("here", f"p{k}"),
                (fact,),
                target_place=f"p{k}",
                max_duration_s=70.0,
            )
        )
        steps.append(
            TaskStep(f"p1.{2 * k + 1}", "fetch", (f"b{k}", f"p{k}"), (fact,), max_duration_s=60.0)
        )
    return tuple(steps)


def bench_observation_decision(n: int) -> list[float]:
    kb_agent = KnowledgeAgent(filled_kb(n), threshold=0.6, watched_objects=())
    agent = ObservationDecisionAgent(
        ActiveScheme(), DECAY, threshold=0.6, search_order=tuple(f"p{i}" for i in range(6))
    )
    clock = VirtualClock()
    bus = InProcessBus(clock)
    for a in (kb_agent, agent):
        a.attach(bus, clock)
    for a in (kb_agent, agent):
        a.start()
    bus.dispatch()  # the replica receives the whole base
    seq = sequence(12)

    def decide(i: int) -> None:
        bus.publish(topics.PLAN_SEQUENCE, TaskSequence(f"p{i}", 0.0, seq, "bench"), sender="bench")
        bus.dispatch()

    return timed(300, decide)


def bench_scheduler(services: FloorPlanServices) -> list[float]:
    agent = SchedulerAgent(services, safety_margin_s=5.0)
    bus, _ = attach(agent)
    step = TaskStep(
        "p1.0",
        "goto_table",
        ("shelf_1", "table_4"),
        (),
        max_duration_s=70.0,
        target_place="table_4",
    )
    bus.publish(topics.PLAN_SEQUENCE, TaskSequence("p1", 0.0, (step,), "bench"), sender="b")
    bus.publish(topics.STEP_STATUS, StepStatus(step, StepState.STARTED, 0.0), sender="b")
    bus.dispatch()
    views = services.viewpoints("shelf_2")

    def admit(i: int) -> None:
        pose = Pose2D(1.5 + 0.001 * i, 3.0 + 0.002 * i, 1.57)
        fb = SkillFeedback("g", 0.0, pose, 0.0, 0.0)
        bus.publish(
            topics.ROBOT_FEEDBACK, BridgedFeedback(fb, NavigateGoal(place="table_4")), sender="b"
        )
        # Asks for far more than fits, so that every request is evaluated and denied.
        req = ScheduleRequest(
            f"r{i}",
            "bench",
            "v",
            ObservationKind.VERIFY,
            0.0,
            500.0,
            views[i % len(views)],
            False,
            0.0,
        )
        bus.request(topics.SCHEDULE_REQUEST, req, sender="bench", on_reply=lambda e: None)
        bus.dispatch()

    return timed(500, admit)


def bench_opportunity(services: FloorPlanServices) -> list[float]:
    agent = ObservationExecAgent(
        ObservationKind.SEARCH,
        ActiveScheme(),
        DECAY,
        services,
        threshold=0.6,
        max_detour_s=30.0,
        limit_s=None,
    )
    bus, _ = attach(agent)
    goal = ObservationGoal(
        "s1",
        ObservationKind.SEARCH,
        Fact("on", ("book_2", "?")),
        ("shelf_6", "shelf_5", "shelf_4", "shelf_3", "shelf_2", "shelf_1"),
    )
    bus.publish(topics.observation_assign("search"), ObservationAssignment(goal), sender="b")
    step = TaskStep(
        "p1.0",
        "goto_table",
        ("shelf_1", "table_4"),
        (),
        max_duration_s=70.0,
        target_place="table_4",
    )
    bus.publish(topics.STEP_STATUS, StepStatus(step, StepState.STARTED, 0.0), sender="b")
    bus.dispatch()

    def evaluate(i: int) -> None:
        pose = Pose2D(1.3 + 0.002 * i, 2.6 + 0.01 * (i % 400), 1.2)
        fb = SkillFeedback("g", 0.0, pose, 0.0, 0.0)
        bus.publish(
            topics.ROBOT_FEEDBACK, BridgedFeedback(fb, NavigateGoal(place="table_4")), sender="b"
        )
        bus.dispatch()
        agent.best_opportunity(0.0)

    return timed(400, evaluate)


def main() -> None:
    scenario = load_scenario("library")
    services = FloorPlanServices.from_scenario(scenario)
    print("agent latency per step (wall time to handle one message)")
    for n in (100, 10_000):
        scans, ticks = bench_knowledge(n)
        print(f"  {n:>6} facts  knowledge: scan report     {stats_ms(scans)}")
        print(f"  {n:>6} facts  knowledge: stale check     {stats_ms(ticks)}")
        decide = bench_observation_decision(n)
        print(f"  {n:>6} facts  observation decision (A1)  {stats_ms(decide)}")
    print(f"  scheduler: deadline-safe admission      {stats_ms(bench_scheduler(services))}")
    print(f"  observation exec: cheapest detour      {stats_ms(bench_opportunity(services))}")


if __name__ == "__main__":
    main()
