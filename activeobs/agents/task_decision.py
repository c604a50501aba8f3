"""Task decision agent: plans the task behavior sequence from knowledge and goals.

It builds a planning problem from its replica of the knowledge base, solves it through a
`TaskPlanner` (PDDL, unified-planning), and publishes the sequence. It replans only when knowledge
changes something the remaining plan depends on (a precondition no longer believed, a missing
object found) or a task behavior fails, and at most once per instant: changes that arrive
together are planned for together.

It also decides when to give a task up, each time with a reason that ends up in the run's
outcome: an object that repeated searches did not find, a task whose behaviors keep failing, a
destination that is full or cannot be reached. An object that must be found first is asked for
again each time it is lost again, a bounded number of times.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable

from activeobs.agents.knowledge_view import KnowledgeView
from activeobs.domain.behaviors import TaskStep
from activeobs.domains.library import LibraryDomain, PlanningState
from activeobs.knowledge.decay import DecayModel
from activeobs.planning.cache import PlanMemo
from activeobs.planning.engines import TaskPlanner
from activeobs.planning.result import PlanStatus
from activeobs.robot.skills import FailureKind, NavigateGoal
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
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
    TaskSequence,
)
from activeobs.schemes.base import ObservationScheme
from activeobs.world.pose import Pose2D

TravelCost = Callable[[str, str, Pose2D], float]

MAX_TASK_FAILURES = 3  # failed behaviors of one task (after their own retries) before giving up
MAX_ASKS = 4  # times an object that must be found first is asked for, lost again, asked again
NAVIGATIONS = frozenset({"goto_shelf", "goto_table"})


class TaskDecisionAgent(Agent):
    def __init__(
        self,
        domain: LibraryDomain,
        planner: TaskPlanner,
        scheme: ObservationScheme,
        decay: DecayModel,
        travel_cost_s: TravelCost,
        *,
        tasks: tuple[tuple[str, str], ...],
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
        self._view = KnowledgeView(decay)
        self._travel = travel_cost_s
        self._timeout_s = planner_timeout_s
        self._goals: dict[str, str] = dict(tasks)
        self._delivered: list[str] = []
        self._given_up: dict[str, GivenUp] = {}
        self._failures: Counter[str] = Counter()
        self._full: Counter[str] = Counter()  # destinations a place behavior found full
        # Tasks whose goal knowledge says holds already (the object seen on its destination),
        # without the robot delivering it: not planned for while the belief lasts.
        self._seen_done: set[str] = set()
        self._holding: str | None = None
        self._at: str = "here"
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
        parts = [f"tasks left: {', '.join(sorted(self._goals)) or 'none'}"]
        if self._holding is not None:
            parts.append(f"holding {self._holding}")
        if self._holding_back:
            parts.append(f"plan held until found: {', '.join(sorted(self._asked)) or 'nothing'}")
        return "; ".join(parts)

    # --- what the plan depends on -------------------------------------------------------------

    def _on_knowledge(self, delta: KnowledgeDelta) -> None:
        self._view.apply(delta)
        # Found again: a later loss is a new loss, and is asked for again.
        self._asked = {obj for obj in self._asked if self._view.place_of(obj) is None}
        for task, destination in self._goals.items():
            seen = task != self._holding and self._view.place_of(task) == destination
            if seen and task not in self._seen_done:
                self._seen_done.add(task)
                self._replan_reasons.append(f"{task} seen on its destination {destination}")
            elif not seen and task in self._seen_done:
                self._seen_done.discard(task)
                self._replan_reasons.append(f"{task} no longer on its destination {destination}")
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
                    self._replan_reasons.append(f"{obj} found on {place}")

    def _on_status(self, status: StepStatus) -> None:
        step = status.step
        if status.state in (StepState.WAITING, StepState.STARTED):
            self._running = status
            self._remaining = tuple(s for s in self._remaining if s.step_id != step.step_id)
        elif status.state is StepState.SUCCEEDED:
            self._running = None
            self._apply_success(step)
            if not set(self._goals) - self._seen_done and self._holding is None:
                self._finish()
            elif not self._remaining:
                # The plan is done and tasks are left (deferred ones, for instance).
                self._replan_reasons.append(f"plan done after {step.step_id}; tasks left")
        elif status.state is StepState.FAILED:
            self._running = None
            self._at = "here"
            self._after_failure(step, status)
        elif (
            status.state is StepState.WITHDRAWN
            and self._running is not None
            and self._running.step.step_id == step.step_id
        ):
            self._running = None

    def _apply_success(self, step: TaskStep) -> None:
        if step.behavior in NAVIGATIONS and step.target_place is not None:
            self._at = step.target_place
        elif step.behavior == "fetch":
            self._holding = step.args[0]
            self._full.pop(step.args[1], None)  # the robot just freed a slot there
        elif step.behavior == "place":
            book = step.args[0]
            self._holding = None
            if self._goals.get(book) == step.args[1]:
                del self._goals[book]
                self._delivered.append(book)

    def _after_failure(self, step: TaskStep, status: StepStatus) -> None:
        """Replan, or give the task up when trying again cannot help or has not helped."""
        self._replan_reasons.append(f"{step.behavior} {step.step_id} failed: {status.reason}")
        task = self._task_of(step)
        if task is None or task not in self._goals:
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
        """The task (goal object) a step serves: its own object, or the next step's for a trip."""
        steps = (step, *self._remaining)
        for candidate in steps:
            for arg in (*candidate.args, *candidate.missing):
                if arg in self._goals:
                    return arg
        return None

    def _on_exhausted(self, outcome: ObservationOutcome) -> None:
        book = outcome.target.args[0]
        if book != self._holding:
            self._give_up(book, f"not found: {outcome.reason or 'every candidate place searched'}")

    def _give_up(self, task: str, reason: str) -> None:
        if task not in self._goals or task in self._given_up:
            return
        del self._goals[task]
        self._given_up[task] = GivenUp(task, reason, self.now_s())
        self.decide(f"give up {task}", reason)
        self._replan_reasons.append(f"{task} given up")
        if task == self._holding:
            # Put it back where it can go rather than carry it to the end of the run.
            self._replan_reasons.append(f"{task} is held and has no destination")

    def _on_feedback(self, msg: BridgedFeedback) -> None:
        self._pose = msg.feedback.pose
        if not isinstance(msg.goal, NavigateGoal) or msg.goal.place is None:
            self._at = "here"  # an observation moved the robot off the plan's places

    def _on_result(self, msg: BridgedResult) -> None:
        self._pose = msg.result.pose

    # --- planning -----------------------------------------------------------------------------

    def wants_idle(self) -> bool:
        return not self._finished and bool(self._replan_reasons)

    def on_idle(self, now_s: float) -> None:
        if self._finished or not self._replan_reasons:
            return
        reasons = list(dict.fromkeys(self._replan_reasons))
        self._replan_reasons.clear()
        if not set(self._goals) - self._seen_done and self._holding is None:
            self._finish()
            return
        if self._plans and not self._scheme.replans_while_object_missing:
            missing = [
                b for b in self._goals if b != self._holding and self._view.place_of(b) is None
            ]
            if missing:
                # Hold the plan: the search for the missing object goes first. Ask for it, in
                # case no failed behavior did (a scan elsewhere may have shown it gone).
                self._replan_reasons.extend(reasons)
                if not self._holding_back:
                    self._holding_back = True
                    self.decide("hold the plan", f"{', '.join(missing)} must be found first")
                self._ask_for(missing, now_s)
                return
        self._holding_back = False
        self._plan("; ".join(reasons))

    def _ask_for(self, missing: list[str], now_s: float) -> None:
        for book in missing:
            if book in self._asked or book in self._given_up:
                continue
            self._asks[book] += 1
            if self._asks[book] > MAX_ASKS:
                self._give_up(book, f"lost again after being found {MAX_ASKS} times")
                continue
            self._asked.add(book)
            hold = TaskStep(
                f"hold-{self._plans}-{book}-{self._asks[book]}", "hold", (book,), missing=(book,)
            )
            self.publish(topics.OBSERVATION_NEED, ObservationNeed(hold, None, book, False, now_s))

    def _state(self) -> PlanningState:
        """The state the next plan starts from: after the running step, if it will finish."""
        at, holding = self._at, self._holding
        running = self._running
        if running is not None and running.state is not StepState.WAITING:
            step = running.step
            if step.behavior in NAVIGATIONS and step.target_place is not None:
                at = step.target_place
            elif step.behavior == "fetch":
                holding = step.args[0]
            elif step.behavior == "place":
                holding = None
        placed: dict[str, str] = {}
        unlocated: list[str] = []
        # Deliveries to a full destination wait while other tasks remain.
        open_goals = {
            b: t for b, t in self._goals.items() if b not in self._seen_done or b == holding
        }
        waiting = {b for b, t in open_goals.items() if self._full[t] and b != holding}
        if len(waiting) < len(open_goals):
            open_goals = {b: t for b, t in open_goals.items() if b not in waiting}
        for book in open_goals:
            if book == holding:
                continue
            place = self._view.place_of(book)
            if place is None:
                unlocated.append(book)
            else:
                placed[book] = place
        goals = {b: t for b, t in open_goals.items() if not self._delivered_pending(b, running)}
        if holding is not None and (holding not in goals or self._full[goals[holding]]):
            # Given up, or its destination is full: put it down where there is room, and come
            # back for it (from there) once the other tasks are done.
            goals[holding] = self._put_back_place(holding)
        return PlanningState(
            robot_at=at,
            holding=holding,
            book_places=placed,
            goals=goals,
            unlocated=tuple(unlocated),
        )

    def _put_back_place(self, book: str) -> str:
        """Where a held object whose task was given up goes: the nearest free table."""
        pose = self._pose
        candidates = sorted(t for t in self._domain.tables if not self._full[t])
        if not candidates:
            candidates = sorted(self._domain.tables)
        return min(candidates, key=lambda t: (self._travel("here", t, pose), t))

    @staticmethod
    def _delivered_pending(book: str, running: StepStatus | None) -> bool:
        return (
            running is not None
            and running.state is not StepState.WAITING
            and running.step.behavior == "place"
            and running.step.args[0] == book
        )

    def _plan(self, reason: str) -> None:
        state = self._state()
        self._plans += 1
        plan_id = f"p{self._plans}"
        pose = self._pose

        def cost(a: str, b: str) -> float:
            return self._travel(a, b, pose)

        if self._memo is not None:
            result, steps = self._memo.plan(
                self._domain,
                state,
                cost,
                self._planner,
                timeout_s=self._timeout_s,
                plan_id=plan_id,
            )
        else:
            result, steps = self._domain.plan(
                state, cost, self._planner, timeout_s=self._timeout_s, plan_id=plan_id
            )
        self.planning_times_s.append(result.planning_time_s)
        if result.status is not PlanStatus.SOLVED:
            for task in list(self._goals):
                self._give_up(task, f"planning failed ({result.status}): {result.message}")
            self._finish()
            return
        self._remaining = steps
        self.decide(
            f"plan {plan_id}: {len(steps)} steps",
            f"{reason}; planned by {result.engine}",
        )
        self.publish(topics.PLAN_SEQUENCE, TaskSequence(plan_id, self.now_s(), steps, reason))
        if not steps and self._holding is None and not set(self._goals) - self._seen_done:
            self._finish()

    def _finish(self) -> None:
        if self._finished:
            return
        self._finished = True
        seen = sorted(set(self._goals) & self._seen_done)
        done = len(self._delivered) + len(seen)
        total = done + len(self._given_up)
        if not self._given_up:
            reason = f"all {done} tasks done"
        else:
            gave_up = "; ".join(f"{g.task}: {g.reason}" for g in self._given_up.values())
            reason = f"{done} of {total} tasks done; given up: {gave_up}"
        if seen:
            reason += f" ({', '.join(seen)} seen on its destination, not moved by the robot)"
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
