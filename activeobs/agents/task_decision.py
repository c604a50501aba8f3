"""Task decision agent: plans the task behavior sequence from knowledge and goals.

It builds a planning state from its replica of the knowledge base and the robot's own facts
(kept by applying the PDDL effects of the steps that succeeded), has the domain plan it
(PDDL, unified-planning), and publishes the sequence. It replans only when knowledge changes
something the remaining plan depends on (a precondition no longer believed, a missing object
found, a goal seen done or undone) or a task behavior fails, and at most once per instant:
changes that arrive together are planned for together.

It also decides when to give a task up, each time with a reason that ends up in the run's
outcome: an object that repeated searches did not find, a task whose behaviors keep failing, a
destination that stays full or cannot be reached. An object that must be found first is asked
for again each time it is lost again, a bounded number of times. A held object whose task was
given up, or whose destination is full, is put down where there is room.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping, Sequence

from activeobs.agents.knowledge_view import KnowledgeView
from activeobs.domain.behaviors import TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import Domain, PlanningState
from activeobs.domain.specs import Observable
from activeobs.knowledge.decay import DecayModel
from activeobs.planning.cache import PlanMemo
from activeobs.planning.engines import TaskPlanner
from activeobs.planning.result import PlanStatus
from activeobs.robot.skills import FailureKind, NavigateGoal
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent, Ignore
from activeobs.runtime.messages import (
    BridgedFeedback,
    BridgedResult,
    GivenUp,
    KnowledgeDelta,
    ObservationNeed,
    ObservationOutcome,
    RunFinished,
    StepState,
    StepStatus,
    TaskDone,
    TaskSequence,
)
from activeobs.schemes.base import ObservationScheme
from activeobs.world.pose import Pose2D

Travel = Callable[[Sequence[tuple[str, str]], Pose2D], Sequence[float]]
"""Travel times between named locations (the domain's `here` is the pose given)."""

MAX_TASK_FAILURES = 3  # failed behaviors of one task (after their own retries) before giving up
MAX_ASKS = 4  # times an object that must be found first is asked for, lost again, asked again
# A step suspended for an observation, or resumed after it, changes nothing of the plan. The
# handler returns on this rule, and says it to the runtime: a host elsewhere is not called.
PAUSES = Ignore(topics.STEP_STATUS, "state", (str(StepState.SUSPENDED), str(StepState.RESUMED)))


class TaskDecisionAgent(Agent):
    def __init__(
        self,
        domain: Domain,
        planner: TaskPlanner,
        scheme: ObservationScheme,
        decay: DecayModel,
        travel: Travel,
        *,
        tasks: tuple[Fact, ...],
        locators: Mapping[str, Observable],
        start_pose: Pose2D,
        planner_timeout_s: float = 10.0,
        memo: PlanMemo | None = None,
        name: str = "task_decision",
    ) -> None:
        super().__init__(name)
        self._domain = domain
        self._memo = memo
        self._scheme = scheme
        self._planner = planner
        self._view = KnowledgeView(decay, locators)
        self._locators = locators
        # What the robot carries is in its facts that a behavior can undo (holding(b)); a fact
        # no behavior undoes (delivered(m, p)) is something it achieved and left behind.
        self._undoable = frozenset(
            e.predicate
            for spec in domain.task_specs.values()
            for e in spec.effects
            if not e.positive
        )
        self._travel = travel
        self._timeout_s = planner_timeout_s
        self._tasks: dict[str, Fact] = {domain.task_object(g): g for g in tasks}
        self._goal_of = dict(self._tasks)  # every task's goal, given up or not
        # Every object a goal is about names its task: the patient of a delivery too.
        self._task_of_object: dict[str, str] = {}
        for task, goal in self._tasks.items():
            for obj in domain.goal_objects(goal):
                self._task_of_object.setdefault(obj, task)
        self._delivered: list[str] = []
        self._given_up: dict[str, GivenUp] = {}
        self._failures: Counter[str] = Counter()
        self._full: Counter[str] = Counter()  # destinations a behavior found full
        # Tasks whose goal knowledge says holds already (an object seen on its destination),
        # without the robot achieving it: not planned for while the belief lasts.
        self._seen_done: set[str] = set()
        self._self: set[Fact] = set(domain.initial_robot_facts())  # the robot's own facts
        self._at: str = domain.here
        self._pose = start_pose
        self._running: StepStatus | None = None
        self._remaining: tuple[TaskStep, ...] = ()
        self._replan_reasons: list[str] = []
        self._plans = 0
        self._finished = False
        self._holding_back = False
        # Objects asked for while the plan is held, until they are found again; and how often.
        self._asked: set[str] = set()
        self._asks: Counter[str] = Counter()
        self.planning_times_s: list[float] = []

    def on_start(self) -> None:
        self.on_payload(topics.KNOWLEDGE_DELTA, KnowledgeDelta, self._on_knowledge)
        self.on_payload(topics.STEP_STATUS, StepStatus, self._on_status)
        self.on_payload(topics.OBSERVATION_EXHAUSTED, ObservationOutcome, self._on_exhausted)
        self.on_payload(topics.ROBOT_FEEDBACK, BridgedFeedback, self._on_feedback)
        self.on_payload(topics.ROBOT_RESULT, BridgedResult, self._on_result)

    def waiting_for(self) -> str:
        if self._finished:
            return ""
        parts = [f"tasks left: {', '.join(sorted(self._tasks)) or 'none'}"]
        held = self._with_robot(self._self)
        if held:
            parts.append(f"holding {', '.join(sorted(held))}")
        if self._holding_back:
            parts.append(f"plan held until found: {', '.join(sorted(self._asked)) or 'nothing'}")
        return "; ".join(parts)

    # --- what the plan depends on -------------------------------------------------------------

    def _with_robot(self, facts: set[Fact]) -> set[str]:
        """What the robot holds: objects its own facts mention, those a behavior can undo."""
        return {
            a for f in facts if f.predicate in self._undoable for a in f.args if a in self._locators
        }

    def _on_knowledge(self, delta: KnowledgeDelta) -> None:
        self._view.apply(delta)
        # Found again: a later loss is a new loss, and is asked for again.
        self._asked = {obj for obj in self._asked if self._view.place_of(obj) is None}
        held = self._with_robot(self._self)
        for task, goal in self._tasks.items():
            seen = task not in held and self._view.believed(goal)
            if seen and task not in self._seen_done:
                self._seen_done.add(task)
                self._replan_reasons.append(f"{goal} seen to hold already")
            elif not seen and task in self._seen_done:
                self._seen_done.discard(task)
                self._replan_reasons.append(f"{goal} no longer holds")
        if delta.snapshot and self._plans == 0:
            self._replan_reasons.append("initial plan")
            return
        running = self._running
        steps = list(self._remaining)
        if running is not None and running.state is StepState.WAITING:
            steps.insert(0, running.step)
        for step in steps:
            for fact in step.preconditions:
                if not self._view.believed(fact):
                    self._replan_reasons.append(f"{fact} no longer believed")
            for obj in step.missing:
                place = self._view.place_of(obj)
                if place is not None:
                    self._replan_reasons.append(f"{obj} found at {place}")

    def ignored_deliveries(self) -> tuple[Ignore, ...]:
        return (PAUSES,)

    def _on_status(self, status: StepStatus) -> None:
        if PAUSES.ignores(status):
            return
        step = status.step
        if status.state in (StepState.WAITING, StepState.STARTED):
            self._running = status
            self._remaining = tuple(s for s in self._remaining if s.step_id != step.step_id)
        elif status.state is StepState.SUCCEEDED:
            self._running = None
            self._apply_success(step)
            if self._nothing_left():
                self._finish()
            elif not self._remaining:
                # The plan is done and tasks are left (deferred ones, for instance).
                self._replan_reasons.append(f"plan done after {step.step_id}; tasks left")
        elif status.state is StepState.FAILED:
            self._running = None
            self._at = self._domain.here
            self._after_failure(step, status)
        elif (
            status.state is StepState.WITHDRAWN
            and self._running is not None
            and self._running.step.step_id == step.step_id
        ):
            self._running = None

    def _nothing_left(self) -> bool:
        return not set(self._tasks) - self._seen_done and not self._with_robot(self._self)

    def _projected(self, step: TaskStep, facts: set[Fact], at: str) -> tuple[set[Fact], str]:
        """The robot's own facts and place after `step` succeeds."""
        added, deleted = self._domain.effects(step)
        facts = (facts - set(deleted)) | {f for f in added if f.predicate not in self._observed}
        if self._domain.is_navigation(step.behavior) and step.target_place is not None:
            at = step.target_place
        return facts, at

    @property
    def _observed(self) -> Mapping[str, Observable]:
        return self._domain.observables

    def _apply_success(self, step: TaskStep) -> None:
        added, deleted = self._domain.effects(step)
        self._self, self._at = self._projected(step, self._self, self._at)
        for task, goal in list(self._tasks.items()):
            if goal in added:
                del self._tasks[task]
                self._delivered.append(task)
                self.publish(topics.TASK_DONE, TaskDone(task, goal, step.step_id, self.now_s()))
        for fact in deleted:
            locator = self._observed.get(fact.predicate)
            if locator is not None:
                self._full.pop(locator.place_of(fact), None)  # the robot just freed a slot

    def _after_failure(self, step: TaskStep, status: StepStatus) -> None:
        """Replan, or give the task up when trying again cannot help or has not helped."""
        self._replan_reasons.append(f"{step.behavior} {step.step_id} failed: {status.reason}")
        task = self._task_of(step)
        if task is None or task not in self._tasks:
            return
        failure = status.failure
        if failure == FailureKind.UNREACHABLE:
            where = step.target_place or "its place"
            self._give_up(task, f"{where} cannot be reached ({status.reason})")
            return
        if failure == FailureKind.FULL and step.target_place is not None:
            # Tried again later, when other tasks may have freed a slot; given up if it stays.
            self._full[step.target_place] += 1
            if self._full[step.target_place] >= MAX_TASK_FAILURES:
                self._give_up(task, f"{step.target_place} is full ({status.reason})")
            return
        if failure in ("", FailureKind.ABSENT):
            # A canceled behavior (its precondition went), or evidence about the object: the
            # knowledge changed, which is no fault of the task's. The search decides.
            return
        self._failures[task] += 1
        if self._failures[task] >= MAX_TASK_FAILURES:
            self._give_up(task, f"{self._failures[task]} failed behaviors; last: {status.reason}")

    def _task_of(self, step: TaskStep) -> str | None:
        """The task a step serves: of its own objects, or the next step's for a trip."""
        for candidate in (step, *self._remaining):
            for arg in (*candidate.args, *candidate.missing):
                if arg in self._task_of_object:
                    return self._task_of_object[arg]
        return None

    def _on_exhausted(self, outcome: ObservationOutcome) -> None:
        obj = self._observed[outcome.target.predicate].object_of(outcome.target)
        task = self._task_of_object.get(obj)
        if task is not None and obj not in self._with_robot(self._self):
            self._give_up(task, f"not found: {outcome.reason or 'every candidate place searched'}")

    def _give_up(self, task: str, reason: str) -> None:
        if task not in self._tasks or task in self._given_up:
            return
        del self._tasks[task]
        self._given_up[task] = GivenUp(task, reason, self.now_s())
        self.decide(f"give up {task}", reason)
        self._replan_reasons.append(f"{task} given up")

    def _on_feedback(self, msg: BridgedFeedback) -> None:
        self._pose = msg.feedback.pose
        if not isinstance(msg.goal, NavigateGoal) or msg.goal.place is None:
            self._at = self._domain.here  # an observation moved the robot off the plan's places

    def _on_result(self, msg: BridgedResult) -> None:
        self._pose = msg.result.pose

    # --- planning -----------------------------------------------------------------------------

    def warm_up(self) -> None:
        self._planner.warm_up()

    def wants_idle(self) -> bool:
        return not self._finished and bool(self._replan_reasons)

    def on_idle(self, now_s: float) -> None:
        if self._finished or not self._replan_reasons:
            return
        reasons = list(dict.fromkeys(self._replan_reasons))
        self._replan_reasons.clear()
        if self._nothing_left():
            self._finish()
            return
        if self._plans and not self._scheme.replans_while_object_missing:
            held = self._with_robot(self._self)
            missing = [
                obj
                for task, goal in self._tasks.items()
                for obj in self._domain.goal_objects(goal)
                if obj not in held and obj in self._locators and self._view.place_of(obj) is None
            ]
            if missing:
                # Hold the plan: the search for the missing object goes first. Ask for it, in
                # case no failed behavior did (a scan elsewhere may have shown it gone).
                self._replan_reasons.extend(reasons)
                if not self._holding_back:
                    self._holding_back = True
                    self.decide("hold the plan", f"{', '.join(missing)} must be found first")
                self._ask_for(list(dict.fromkeys(missing)), now_s)
                return
        self._holding_back = False
        self._plan("; ".join(reasons))

    def _ask_for(self, missing: list[str], now_s: float) -> None:
        for obj in missing:
            task = self._task_of_object.get(obj, obj)
            if obj in self._asked or task in self._given_up:
                continue
            self._asks[obj] += 1
            if self._asks[obj] > MAX_ASKS:
                self._give_up(task, f"{obj} lost again after being found {MAX_ASKS} times")
                continue
            self._asked.add(obj)
            hold = TaskStep(
                f"hold-{self._plans}-{obj}-{self._asks[obj]}", "hold", (), missing=(obj,)
            )
            self.publish(topics.OBSERVATION_NEED, ObservationNeed(hold, None, obj, False, now_s))

    def _state(self) -> PlanningState:
        """The state the next plan starts from: after the running step, if it will finish."""
        facts, at = set(self._self), self._at
        running = self._running
        if running is not None and running.state is not StepState.WAITING:
            facts, at = self._projected(running.step, facts, at)
            added, _ = self._domain.effects(running.step)
            believed_after = set(added)
        else:
            believed_after = set()
        held = self._with_robot(facts)
        open_tasks = {t: g for t, g in self._tasks.items() if t not in self._seen_done or t in held}
        # Deliveries to a full destination wait while other tasks remain.
        waiting = {
            t
            for t, g in open_tasks.items()
            if self._full[self._destination(g) or ""] and t not in held
        }
        if len(waiting) < len(open_tasks):
            open_tasks = {t: g for t, g in open_tasks.items() if t not in waiting}
        goals: list[Fact] = []
        unlocated: list[str] = []
        for task, goal in open_tasks.items():
            if goal in believed_after:
                continue  # the running step makes it true
            if task in held and self._full[self._destination(goal) or ""]:
                continue  # put down elsewhere first, below
            goals.append(goal)
            for obj in self._domain.goal_objects(goal):
                if obj in held or obj not in self._locators:
                    continue
                locator = self._locators[obj]
                placed = [f for f in believed_after if f.predicate == locator.predicate]
                place = self._view.place_of(obj)
                if any(locator.object_of(f) == obj for f in placed):
                    continue  # the running step puts it there
                if place is None:
                    unlocated.append(obj)
                else:
                    facts.add(locator.fact(obj, place))
        for obj in held:
            if obj not in open_tasks or self._full[self._destination(open_tasks[obj]) or ""]:
                # Given up, or its destination is full: put it down where there is room, and
                # come back for it (from there) once the other tasks are done.
                park = self._park_place(obj)
                if park is not None:
                    goals.append(self._locators[obj].fact(obj, park))
        facts |= {f for f in believed_after if f.predicate in self._observed}
        return PlanningState(at, tuple(facts), tuple(goals), tuple(unlocated))

    def _destination(self, goal: Fact) -> str | None:
        locator = self._observed.get(goal.predicate)
        return None if locator is None else locator.place_of(goal)

    def _park_place(self, obj: str) -> str | None:
        """Where a held object goes when it cannot go to its destination: the nearest other
        place of the destination's type (where the robot can put things down, as it was going
        to) that was not found full."""
        goal = self._goal_of.get(self._task_of_object.get(obj, obj))
        destination = self._destination(goal) if goal is not None else None
        kind = self._domain.place_type(destination) if destination is not None else None
        tiers = self._domain.search_places(obj, None)
        places = [
            p
            for tier in tiers
            for p in tier
            if not self._full[p]
            and p != destination
            and (kind is None or self._domain.place_type(p) == kind)
        ]
        if not places:
            return None
        pairs = [(self._domain.here, p) for p in places]
        times = self._travel(pairs, self._pose)
        return min(zip(places, times, strict=True), key=lambda pt: (pt[1], pt[0]))[0]

    def _plan(self, reason: str) -> None:
        state = self._state()
        self._plans += 1
        plan_id = f"p{self._plans}"
        pose = self._pose

        def travel(pairs: Sequence[tuple[str, str]]) -> Sequence[float]:
            return self._travel(pairs, pose)

        outcome = self._domain.plan(
            state,
            travel,
            self._planner,
            timeout_s=self._timeout_s,
            plan_id=plan_id,
            memo=self._memo,
        )
        result, steps = outcome.result, outcome.steps
        self.planning_times_s.append(result.planning_time_s)
        if result.status is not PlanStatus.SOLVED:
            for task in list(self._tasks):
                self._give_up(task, f"planning failed ({result.status}): {result.message}")
            self._finish()
            return
        self._remaining = steps
        self.decide(
            f"plan {plan_id}: {len(steps)} steps",
            f"{reason}; planned by {result.engine}",
        )
        self.publish(topics.PLAN_SEQUENCE, TaskSequence(plan_id, self.now_s(), steps, reason))
        if not steps and self._nothing_left():
            self._finish()

    def _finish(self) -> None:
        if self._finished:
            return
        self._finished = True
        seen = sorted(set(self._tasks) & self._seen_done)
        done = len(self._delivered) + len(seen)
        total = done + len(self._given_up)
        if not self._given_up:
            reason = f"all {done} tasks done"
        else:
            gave_up = "; ".join(f"{g.task}: {g.reason}" for g in self._given_up.values())
            reason = f"{done} of {total} tasks done; given up: {gave_up}"
        if seen:
            reason += f" ({', '.join(seen)} seen done already, not by the robot)"
        self.publish(
            topics.RUN_FINISHED,
            RunFinished(
                self.now_s(),
                not self._given_up,
                tuple(self._delivered),
                reason,
                tuple(self._given_up.values()),
            ),
        )
