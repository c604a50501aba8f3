"""One run: a scenario, a scheme and a seed, with the simulator behind the skill interface.

`run_scenario` wires the six agents of the paper's architecture (plus the robot bridge) onto an
in-process bus, steps virtual time until the tasks are done, and returns the trace and metrics.
The scenario names its domain and its simulator; nothing here knows either.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING

from activeobs.core.clock import VirtualClock, WallClock
from activeobs.core.errors import ActiveObsError
from activeobs.domain.behaviors import ObservationKind
from activeobs.domain.facts import Fact
from activeobs.domain.interface import Domain
from activeobs.domain.specs import Observable
from activeobs.experiments.metrics import METRIC_MESSAGE_TYPES, RunMetrics, compute_metrics
from activeobs.knowledge.base import KnowledgeBase, Source
from activeobs.knowledge.decay import ExponentialDecay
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

# The agents, the map, the planner and the simulator are imported where they are built: a
# process that hosts one agent imports what that agent needs (no planner for the knowledge
# agent, no map for the navigation agents).
if TYPE_CHECKING:
    from activeobs.agents.map_services import FloorPlanServices
    from activeobs.agents.task_decision import TaskDecisionAgent
    from activeobs.planning.cache import PlanMemo
    from activeobs.planning.engines import TaskPlanner
    from activeobs.sim.backend import SimBackend
    from activeobs.world.floorplan import FloorPlan

CRASHES = (AgentHookError, DeliveryError, LivelockError, StuckRuntimeError, RemoteAgentError)


class RunContext:
    """What the runs of one scenario share within a process: the simulator (reset for each
    run, as a Gymnasium environment), the map's viewpoints and paths (the simulator's own path
    planner when the agents' map is built after it), the parsed domain, and a planner whose
    memo spares identical planning calls.

    Each part is built on first use, so a process that hosts one agent builds only what that
    agent needs; parts given to the constructor are used as they are.
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        planner_name: str | None = None,
        services: FloorPlanServices | None = None,
        domain: Domain | None = None,
        planner: TaskPlanner | None = None,
    ) -> None:
        self.scenario = scenario
        self._planner_name = planner_name or scenario.planner
        self._services = services
        self._domain = domain
        self._planner = planner
        self._memo: PlanMemo | None = None
        self._simulator: SimBackend | None = None
        self._floorplan: FloorPlan | None = None

    @classmethod
    def for_scenario(cls, scenario: Scenario, *, planner: str | None = None) -> RunContext:
        """`planner`: a planner name; default: the scenario's."""
        return cls(scenario, planner_name=planner)

    def simulator(self) -> SimBackend:
        """The scenario's simulator, built on the first call; the caller resets it."""
        if self._simulator is None:
            from activeobs.sim.registry import make

            self._simulator = make(self.scenario.simulator, self.scenario)
        return self._simulator

    @property
    def services(self) -> FloorPlanServices:
        if self._services is None:
            from activeobs.agents.map_services import FloorPlanServices

            # The built-in simulator plans on the same map with the same robot radius: one
            # path planner (and one cache) for both, half the set-up of a large map. (A process
            # that hosts one agent has no simulator, and does not import it.)
            paths = None
            if self._simulator is not None:
                from activeobs.sim.world_sim import WorldSim

                if isinstance(self._simulator, WorldSim):
                    paths = self._simulator.planner
            self._services = FloorPlanServices.from_scenario(self.scenario, planner=paths)
        return self._services

    @property
    def floorplan(self) -> FloorPlan:
        """The map's places and walls alone: no path planner, no viewpoints (the services')."""
        if self._floorplan is None:
            if self._services is not None:
                self._floorplan = self._services.floorplan
            else:
                from activeobs.world.floorplan import FloorPlan

                self._floorplan = FloorPlan.from_scenario(self.scenario)
        return self._floorplan

    @property
    def domain(self) -> Domain:
        if self._domain is None:
            from activeobs.domains.registry import make_domain

            self._domain = make_domain(self.scenario)
        return self._domain

    def locators(self) -> Mapping[str, Observable]:
        """Object -> the observable predicate that locates it."""
        domain = self.domain
        found = {o.name: domain.locator_of(o.name) for o in self.scenario.objects}
        return {name: loc for name, loc in found.items() if loc is not None}

    def decay(self) -> ExponentialDecay:
        """The scenario's half-lives; the robot's own facts (not observed) never go stale."""
        knowledge = self.scenario.knowledge
        half_lives: dict[str, float] = {
            p: math.inf for p in self.domain_predicates() if p not in self.domain.observables
        }
        half_lives.update(knowledge.half_life_s)
        return ExponentialDecay(half_lives, knowledge.default_half_life_s)

    def domain_predicates(self) -> tuple[str, ...]:
        from activeobs.domains.registry import load_definition

        return tuple(load_definition(self.scenario.domain).predicates)

    @property
    def planner(self) -> TaskPlanner:
        if self._planner is None:
            from activeobs.planning.engines import make_planner

            self._planner = make_planner(self._planner_name)
        return self._planner

    @property
    def memo(self) -> PlanMemo:
        if self._memo is None:
            from activeobs.planning.cache import PlanMemo

            self._memo = PlanMemo()
        return self._memo


@dataclass(frozen=True)
class RunArtifacts:
    outcome: RunOutcome
    metrics: RunMetrics
    trace: bytes
    sim_log: str
    trajectory: tuple[tuple[float, float, float], ...]
    planning_times_s: tuple[float, ...]


def initial_knowledge(
    scenario: Scenario,
    scheme: ObservationScheme,
    context: RunContext,
    true_places: Mapping[str, str | None],
) -> KnowledgeBase:
    """What the robot believes at t = 0: its own facts, and the scenario's prior knowledge (or,
    for a scheme that reads ground truth, where every object truly is)."""
    domain = context.domain
    locators = context.locators()
    kb = KnowledgeBase(context.decay(), {o.predicate: 1 for o in locators.values()})
    for fact in domain.initial_robot_facts():
        kb.tell(fact, t_s=0.0, source=Source.INFERRED, reason="the robot's own state")
    if scheme.reads_ground_truth:
        for obj, place in sorted(true_places.items()):
            if place is not None and obj in locators:
                kb.tell(
                    locators[obj].fact(obj, place),
                    t_s=0.0,
                    source=Source.INFERRED,
                    reason="ground truth (oracle)",
                )
        return kb
    # Oldest first, so that a newer prior fact about the same object wins.
    for prior in sorted(scenario.knowledge.prior, key=lambda p: -p.age_s):
        kb.tell(
            Fact.parse(prior.fact),
            t_s=0.0 - prior.age_s,  # 0.0 - 0.0 is 0.0, where -0.0 would print as "-0.0"
            source=Source.PRIOR,
            confidence=prior.confidence,
            reason="prior knowledge",
        )
    return kb


class AgentBuilder:
    """Builds the agents of one run, all of them or one by name.

    `knowledge` and `robot` are called only when the knowledge agent or the robot bridge is
    built: they may need the simulator (the oracle's knowledge comes from its ground truth).
    Which task execution agents there are comes from the domain: one per task behavior.
    """

    def __init__(
        self,
        scenario: Scenario,
        scheme: ObservationScheme,
        context: RunContext,
        *,
        knowledge: Callable[[], KnowledgeBase],
        robot: Callable[[], SkillServer],
    ) -> None:
        self._scenario = scenario
        self._scheme = scheme
        self._context = context
        self._knowledge = knowledge
        self._robot = robot
        self.task_decision: TaskDecisionAgent | None = None  # once built: its planning times
        factories: dict[str, Callable[[], Agent]] = {
            "robot": robot,
            "knowledge": self._knowledge_agent,
            "task_decision": self._task_decision,
            "observation_decision": self._observation_decision,
            "scheduler": self._scheduler,
        }
        for kind in (ObservationKind.SEARCH, ObservationKind.VERIFY):
            factories[f"observation_exec.{kind}"] = partial(self._observation_exec, kind)
        from activeobs.domains.registry import load_definition

        # The behavior names come from the domain's files alone: listing agents plans nothing.
        for behavior in load_definition(scenario.domain).behaviors.task_behaviors:
            factories[f"task_exec.{behavior}"] = partial(self._task_exec, behavior)
        self._factories = factories

    def names(self) -> tuple[str, ...]:
        """Every agent of the run, the robot bridge first, in the order the runtime runs them."""
        return tuple(self._factories)

    def build(self, name: str) -> Agent:
        factory = self._factories.get(name)
        if factory is None:
            raise ActiveObsError(f"no agent named {name!r}; agents: {', '.join(self.names())}")
        return factory()

    def build_all(self) -> list[Agent]:
        return [self.build(name) for name in self.names()]

    def _watched(self) -> tuple[str, ...]:
        domain = self._context.domain
        goals = [Fact.parse(t) for t in self._scenario.tasks]
        return tuple(dict.fromkeys(o for g in goals for o in domain.goal_objects(g)))

    def _knowledge_agent(self) -> Agent:
        from activeobs.agents.knowledge import KnowledgeAgent

        camera = self._scenario.camera
        return KnowledgeAgent(
            self._knowledge(),
            threshold=self._scenario.knowledge.threshold,
            locators=self._context.locators(),
            watched_objects=self._watched(),
            sighting_confidence=1.0 - camera.false_positive_rate,
            absence_confidence=1.0 - camera.miss_probability,
        )

    def _task_decision(self) -> Agent:
        from activeobs.agents.task_decision import TaskDecisionAgent

        services = self._context.services
        domain = self._context.domain
        here = domain.here
        self.task_decision = TaskDecisionAgent(
            domain,
            self._context.planner,
            self._scheme,
            self._context.decay(),
            partial(services.place_travel_s, here_name=here),
            tasks=tuple(Fact.parse(t) for t in self._scenario.tasks),
            locators=self._context.locators(),
            start_pose=services.floorplan.start_pose,
            memo=self._context.memo,
        )
        return self.task_decision

    def _observation_decision(self) -> Agent:
        from activeobs.agents.observation_decision import ObservationDecisionAgent

        return ObservationDecisionAgent(
            self._context.domain,
            self._scheme,
            self._context.decay(),
            threshold=self._scenario.knowledge.threshold,
            locators=self._context.locators(),
        )

    def _scheduler(self) -> Agent:
        from activeobs.agents.scheduler import SchedulerAgent

        scheduling = self._scenario.scheduling
        return SchedulerAgent(
            self._context.services,
            navigations=self._context.domain.navigations(),
            safety_margin_s=scheduling.safety_margin_s,
            admission=self._scheme.admission or Admission(scheduling.admission),
        )

    def _observation_exec(self, kind: ObservationKind) -> Agent:
        from activeobs.agents.observation_exec import ObservationExecAgent

        scenario, scheme, domain = self._scenario, self._scheme, self._context.domain
        spec = domain.observation_specs[kind]
        detour_s = scheme.max_detour_s
        return ObservationExecAgent(
            kind,
            scheme,
            self._context.decay(),
            self._context.services.with_scan_s(spec.nominal_duration_s),
            observables=domain.observables,
            locators=self._context.locators(),
            navigations=domain.navigations(),
            threshold=scenario.knowledge.threshold,
            max_detour_s=scenario.scheduling.max_detour_s if detour_s is None else detour_s,
            limit_s=spec.max_duration_s,
            scan_s=spec.nominal_duration_s,
        )

    def _task_exec(self, behavior: str) -> Agent:
        from activeobs.agents.task_exec import TaskExecAgent

        domain = self._context.domain
        spec = domain.task_specs[behavior]
        # The scheme's precondition gate applies right before a behavior done at its place
        # that relies on something observable there (the robot stands in front of it).
        observes_before = not spec.is_navigation and bool(spec.observable)
        return TaskExecAgent(
            behavior,
            domain,
            self._scheme,
            self._context.decay(),
            locators=self._context.locators(),
            threshold=self._scenario.knowledge.threshold,
            observes_before=observes_before,
            # Where the places are, not the paths: a process with this agent alone builds no
            # path planner.
            places=None if spec.is_navigation else self._context.floorplan,
        )


def run_scenario(
    scenario: Scenario,
    scheme: str | ObservationScheme,
    *,
    seed: int | None = None,
    context: RunContext | None = None,
    max_time_s: float = 7200.0,
    trace_feedback: bool = True,
    host: Callable[[list[Agent]], list[Agent]] | None = None,
    remote: Callable[[str], Agent | None] | None = None,
    wall_clock_speedup: float | None = None,
    record_crash: bool = True,
) -> RunArtifacts:
    """Run one scheme on one scenario. Pass a `context` to share set-up between runs.

    `host` may replace agents by stand-ins for agents hosted elsewhere
    (`activeobs.runtime.remote`); the robot bridge stays with the simulator. `remote(name)`
    may give such a stand-in before the agent is built: then it is not built here.
    `wall_clock_speedup` runs on wall time instead of virtual time, as with a real robot (the
    simulator then moves `speedup` times faster than real time); such runs are not
    reproducible to the byte. An agent that raises ends the run as CRASHED with the error in
    its reason, unless `record_crash` is False: then the error propagates.
    """
    chosen = get_scheme(scheme) if isinstance(scheme, str) else scheme
    run_seed = scenario.seed if seed is None else seed
    context = context or RunContext.for_scenario(scenario)
    if context.scenario is scenario or context.scenario == scenario:
        sim = context.simulator()
    else:  # a context shared with a variant of the scenario: its simulator is another's
        from activeobs.sim.registry import make

        sim = make(scenario.simulator, scenario)
    sim.reset(seed=run_seed)

    clock: VirtualClock | WallClock = (
        VirtualClock() if wall_clock_speedup is None else WallClock(wall_clock_speedup)
    )
    bus = InProcessBus(clock)
    recorder = TraceRecorder(include_feedback=trace_feedback)
    bus.subscribe("**", recorder, subscriber="trace")
    builder = AgentBuilder(
        scenario,
        chosen,
        context,
        knowledge=lambda: initial_knowledge(
            scenario, chosen, context, sim.ground_truth.object_places()
        ),
        robot=lambda: SkillServer(sim),
    )
    agents = []
    for name in builder.names():
        stand_in = remote(name) if remote is not None else None
        agents.append(builder.build(name) if stand_in is None else stand_in)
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
    records = recorder.records(METRIC_MESSAGE_TYPES)
    recorder.close(outcome.end_s, outcome.outcome.value)  # the trace is whole: say so, last
    metrics = compute_metrics(
        records,
        scheme=chosen.name,
        seed=run_seed,
        path_length_m=sim.ground_truth.odometry_m(),
        end_s=outcome.end_s,
        messages=outcome.messages,
        tasks=tuple(Fact.parse(t) for t in scenario.tasks),
        outcome=outcome.outcome,
        reason=outcome.reason,
        final_places=sim.ground_truth.object_places(),
    )
    trajectory = tuple((s[0], s[1], s[2]) for s in sim.ground_truth.trajectory())
    decision = builder.task_decision  # None when it runs elsewhere
    return RunArtifacts(
        outcome,
        metrics,
        recorder.to_bytes(),
        sim.event_log_jsonl(),
        trajectory,
        tuple(decision.planning_times_s) if decision is not None else (),
    )
