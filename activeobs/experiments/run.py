"""One run: a scenario, a scheme and a seed, with the simulator behind the skill interface.

`run_scenario` wires the six agents of the paper's architecture (plus the robot bridge) onto an
in-process bus, steps virtual time until the tasks are done, and returns the trace and metrics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from activeobs.agents.knowledge import KnowledgeAgent
from activeobs.agents.map_services import FloorPlanServices
from activeobs.agents.observation_decision import ObservationDecisionAgent
from activeobs.agents.observation_exec import ObservationExecAgent
from activeobs.agents.scheduler import SchedulerAgent
from activeobs.agents.task_decision import TaskDecisionAgent
from activeobs.agents.task_exec import TaskExecAgent
from activeobs.core.clock import VirtualClock, WallClock
from activeobs.domain.behaviors import ObservationKind
from activeobs.domain.facts import Fact
from activeobs.domains.library import LibraryDomain
from activeobs.experiments.metrics import RunMetrics, compute_metrics
from activeobs.knowledge.base import KnowledgeBase, Source
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.planning.cache import PlanMemo
from activeobs.planning.engines import TaskPlanner, make_planner
from activeobs.runtime.agent import Agent
from activeobs.runtime.bus import DeliveryError, InProcessBus, LivelockError
from activeobs.runtime.outcome import Outcome
from activeobs.runtime.remote import RemoteAgentError
from activeobs.runtime.runner import AgentHookError, RunOutcome, Runtime, StuckRuntimeError
from activeobs.runtime.skill_server import SkillServer
from activeobs.runtime.trace import TraceRecorder
from activeobs.scenario.schema import Scenario
from activeobs.schemes.base import Admission, ObservationScheme
from activeobs.schemes.registry import get_scheme
from activeobs.sim.registry import make

TASK_BEHAVIORS = ("goto_shelf", "goto_table", "fetch", "place")
CRASHES = (AgentHookError, DeliveryError, LivelockError, StuckRuntimeError, RemoteAgentError)


@dataclass(frozen=True)
class RunContext:
    """What the runs of one scenario share within a process: the map's viewpoints and paths,
    the parsed domain, and a planner whose memo spares identical planning calls."""

    services: FloorPlanServices
    domain: LibraryDomain
    planner: TaskPlanner
    memo: PlanMemo = field(default_factory=PlanMemo)

    @classmethod
    def for_scenario(cls, scenario: Scenario, *, planner: str = "fast-downward") -> RunContext:
        return cls(
            FloorPlanServices.from_scenario(scenario),
            LibraryDomain.from_scenario(scenario),
            make_planner(planner),
        )


@dataclass(frozen=True)
class RunArtifacts:
    outcome: RunOutcome
    metrics: RunMetrics
    trace: bytes
    sim_log: str
    trajectory: tuple[tuple[float, float, float], ...]
    planning_times_s: tuple[float, ...]


def initial_knowledge(
    scenario: Scenario, scheme: ObservationScheme, true_places: dict[str, str | None]
) -> KnowledgeBase:
    decay = ExponentialDecay.from_scenario(scenario.knowledge)
    kb = KnowledgeBase(decay)
    if scheme.reads_ground_truth:
        for book, place in sorted(true_places.items()):
            if place is not None:
                kb.tell(
                    Fact("on", (book, place)),
                    t_s=0.0,
                    source=Source.INFERRED,
                    reason="ground truth (oracle)",
                )
        return kb
    for prior in scenario.knowledge.prior:
        kb.tell(
            Fact("on", (prior.book, prior.place)),
            t_s=-prior.age_s,
            source=Source.PRIOR,
            confidence=prior.confidence,
            reason="prior knowledge",
        )
    return kb


def build_agents(
    scenario: Scenario,
    scheme: ObservationScheme,
    context: RunContext,
    kb: KnowledgeBase,
    robot: SkillServer,
) -> list[Agent]:
    threshold = scenario.knowledge.threshold
    decay = ExponentialDecay.from_scenario(scenario.knowledge)
    services = context.services
    camera = scenario.camera
    tasks = tuple((t.book, t.to) for t in scenario.tasks)
    agents: list[Agent] = [
        robot,
        KnowledgeAgent(
            kb,
            threshold=threshold,
            watched_objects=tuple(dict.fromkeys(t.book for t in scenario.tasks)),
            sighting_confidence=1.0 - camera.false_positive_rate,
            absence_confidence=1.0 - camera.miss_probability,
        ),
        TaskDecisionAgent(
            context.domain,
            context.planner,
            scheme,
            decay,
            services.place_travel_s,
            tasks=tasks,
            start_pose=services.floorplan.start_pose,
            memo=context.memo,
        ),
        ObservationDecisionAgent(
            scheme,
            decay,
            threshold=threshold,
            search_order=scenario.effective_search_order(),
            search_fallback=scenario.search_fallback(),
        ),
        SchedulerAgent(
            services,
            safety_margin_s=scenario.scheduling.safety_margin_s,
            admission=scheme.admission or Admission(scenario.scheduling.admission),
        ),
    ]
    limits = {
        ObservationKind.VERIFY: scenario.limits.verify_s,
        ObservationKind.SEARCH: scenario.limits.search_s,
    }
    for kind in (ObservationKind.SEARCH, ObservationKind.VERIFY):
        agents.append(
            ObservationExecAgent(
                kind,
                scheme,
                decay,
                services,
                threshold=threshold,
                max_detour_s=(
                    scenario.scheduling.max_detour_s
                    if scheme.max_detour_s is None
                    else scheme.max_detour_s
                ),
                limit_s=limits[kind],
            )
        )
    for behavior in TASK_BEHAVIORS:
        agents.append(
            TaskExecAgent(
                behavior, scheme, decay, threshold=threshold, observes_before=behavior == "fetch"
            )
        )
    return agents


def run_scenario(
    scenario: Scenario,
    scheme: str | ObservationScheme,
    *,
    seed: int | None = None,
    context: RunContext | None = None,
    max_time_s: float = 7200.0,
    trace_feedback: bool = True,
    host: Callable[[list[Agent]], list[Agent]] | None = None,
    wall_clock_speedup: float | None = None,
    record_crash: bool = True,
) -> RunArtifacts:
    """Run one scheme on one scenario. Pass a `context` to share set-up between runs.

    `host` may replace agents by stand-ins for agents hosted elsewhere
    (`activeobs.runtime.remote`); the robot bridge stays with the simulator.
    `wall_clock_speedup` runs on wall time instead of virtual time, as with a real robot (the
    simulator then moves `speedup` times faster than real time); such runs are not
    reproducible to the byte. An agent that raises ends the run as CRASHED with the error in
    its reason, unless `record_crash` is False: then the error propagates.
    """
    chosen = get_scheme(scheme) if isinstance(scheme, str) else scheme
    run_seed = scenario.seed if seed is None else seed
    context = context or RunContext.for_scenario(scenario)
    sim = make("library", scenario)
    sim.reset(seed=run_seed)
    kb = initial_knowledge(scenario, chosen, sim.ground_truth.book_places())
    clock: VirtualClock | WallClock = (
        VirtualClock() if wall_clock_speedup is None else WallClock(wall_clock_speedup)
    )
    bus = InProcessBus(clock)
    recorder = TraceRecorder(include_feedback=trace_feedback)
    bus.subscribe("**", recorder, subscriber="trace")
    agents = build_agents(scenario, chosen, context, kb, SkillServer(sim))
    local = agents
    if host is not None:
        agents = host(agents)
    runtime = Runtime(
        clock=clock,
        bus=bus,
        agents=agents,
        world=sim,
        tick_s=scenario.scheduling.tick_s,
        max_time_s=max_time_s,
        stall_after_s=scenario.scheduling.stall_after_s,
    )
    try:
        outcome = runtime.run()
    except CRASHES as exc:
        if not record_crash:
            raise
        # A bug, not a result: recorded with what was traced up to it, so that a batch of
        # runs goes on and the crash is counted and can be read.
        outcome = RunOutcome(None, clock.now_s(), bus.delivered, f"crashed: {exc}", Outcome.CRASHED)
    records = recorder.records()
    metrics = compute_metrics(
        records,
        scheme=chosen.name,
        seed=run_seed,
        path_length_m=sim.ground_truth.odometry_m(),
        end_s=outcome.end_s,
        messages=outcome.messages,
        tasks=tuple((t.book, t.to) for t in scenario.tasks),
        outcome=outcome.outcome,
        reason=outcome.reason,
        final_places=sim.ground_truth.book_places(),
    )
    trajectory = tuple((s[0], s[1], s[2]) for s in sim.ground_truth.trajectory())
    decision = next(a for a in local if isinstance(a, TaskDecisionAgent))
    return RunArtifacts(
        outcome,
        metrics,
        recorder.to_bytes(),
        sim.event_log_jsonl(),
        trajectory,
        tuple(decision.planning_times_s),
    )
