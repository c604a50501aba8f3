"""Task execution agents, one per task behavior of the domain (such as go to a place, pick an
object up, put it down).

Each watches its step's preconditions against knowledge: when one is missing (or, as the scheme
says, stale) it asks for an observation decision and waits; when scheduled and satisfied it
drives the robot; it reports effects to knowledge management and its state to everyone.

A failed skill is read by its typed reason: only "absent" is evidence about where an object is
(negative knowledge and a search); a robot that is not at the step's place drives there and
tries again; a transient fault is retried a bounded number of times; anything else fails the
step with its reason, for the task decision agent to replan or give up.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

from activeobs.agents.knowledge_view import KnowledgeView
from activeobs.domain.behaviors import TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.interface import Domain
from activeobs.domain.specs import Observable
from activeobs.knowledge.decay import DecayModel
from activeobs.robot.skills import (
    FailureKind,
    NavigateGoal,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.messages import (
    BehaviorEvent,
    KnowledgeDelta,
    KnowledgeUpdate,
    ObservationNeed,
    ObservationOutcome,
    ObservationResult,
    SkillStateUpdate,
    StepCommand,
    StepState,
    StepStatus,
)
from activeobs.runtime.skill_client import PoseWatch, SkillClient
from activeobs.schemes.base import ObservationScheme, PreconditionGate

if TYPE_CHECKING:
    from activeobs.agents.map_services import PlacePoses

MAX_FAULT_RETRIES = 2  # a transient skill fault is tried this many more times
MAX_REPOSITIONS = 2  # driving back to the step's place before trying again
AT_PLACE_M = 0.2  # closer than this to a place's access pose, the robot is at the place


_QUIET_WHEN_IDLE = frozenset((topics.KNOWLEDGE_DELTA, topics.OBSERVATION_OUTCOME))


@dataclass
class _Active:
    step: TaskStep
    dispatched_at_s: float
    goal_id: str | None = None
    suspended: bool = False
    asked: bool = False  # an observation need was sent for the current wait
    repositioning: bool = False  # the goal now running drives to the step's place first
    approaching: bool = False  # driving to the step's place before the step starts
    started_at_s: float = 0.0
    fault_retries: int = 0
    repositions: int = 0


class TaskExecAgent(Agent):
    """Executes one behavior kind. `observes_before` says whether the scheme's precondition
    gate applies right before this behavior (it does for picking an object up, where the robot
    stands in front of its place; a navigation only refuses to start toward a missing fact)."""

    def __init__(
        self,
        behavior: str,
        domain: Domain,
        scheme: ObservationScheme,
        decay: DecayModel,
        *,
        locators: Mapping[str, Observable],
        threshold: float,
        observes_before: bool,
        places: PlacePoses | None = None,
    ) -> None:
        super().__init__(f"task_exec.{behavior}")
        self.behavior = behavior
        self._domain = domain
        self._navigation = domain.is_navigation(behavior)
        self._scheme = scheme
        self._view = KnowledgeView(decay, locators)
        self._threshold = threshold
        self._observes_before = observes_before
        self._skills = SkillClient(self)
        self._active: _Active | None = None
        self._unverifiable: set[Fact] = set()  # facts no scan could verify: acted on as believed
        # Where places are, to drive to the step's place first when an observation left the
        # robot elsewhere; without it, the skill's "not at place" failure does the same later.
        self._places = places if not self._navigation else None
        self._robot = PoseWatch(self, feedback=False)

    def on_start(self) -> None:
        self._skills.start()
        if self._places is not None:
            self._robot.start()
        self.on_payload(topics.task_command(self.behavior), StepCommand, self._on_command)
        self.on_payload(topics.KNOWLEDGE_DELTA, KnowledgeDelta, self._on_knowledge)
        self.on_payload(topics.OBSERVATION_OUTCOME, ObservationOutcome, self._on_outcome)

    def waiting_for(self) -> str:
        active = self._active
        if active is None:
            return ""
        step = f"{active.step.behavior} {active.step.step_id}"
        if active.goal_id is None:
            _, _, _, reason = self._blocking_precondition(active.step)
            asked = " (observation asked for)" if active.asked else ""
            return f"{step} waits: {reason}{asked}" if reason else f"{step} waits to start"
        state = "suspended" if active.suspended else "running"
        return f"{step} {state}, robot goal {active.goal_id}"

    # --- commands from the scheduler ----------------------------------------------------------

    def _on_command(self, command: StepCommand) -> None:
        if command.op == "dispatch":
            self._active = _Active(command.step, self.now_s())
            self._try_start()
            return
        active = self._active
        if active is None or active.step.step_id != command.step.step_id:
            return
        if command.op == "withdraw":
            if active.goal_id is not None:
                self._skills.control(active.goal_id, "cancel")
            self._active = None
            self._status(active.step, StepState.WITHDRAWN, command.reason)
        elif command.op == "suspend" and active.goal_id is not None:
            self._skills.control(active.goal_id, "suspend")
        elif command.op == "resume" and active.goal_id is not None:
            self._skills.control(active.goal_id, "resume")

    # --- preconditions ------------------------------------------------------------------------

    def quiet_subscriptions(self) -> frozenset[str]:
        # With no step in hand, knowledge and outcomes are only noted (see the handlers).
        return _QUIET_WHEN_IDLE if self._active is None else frozenset()

    def _on_outcome(self, outcome: ObservationOutcome) -> None:
        """A verify that no scan could do: the step goes ahead on the belief (its own result
        then says whether the belief held)."""
        if outcome.result is not ObservationResult.UNOBSERVABLE:
            return
        self._unverifiable.add(outcome.target)
        active = self._active
        if active is not None and active.goal_id is None:
            self._try_start()

    def _on_knowledge(self, delta: KnowledgeDelta) -> None:
        self._view.apply(delta)
        active = self._active
        if active is None:
            return
        if active.goal_id is None:
            self._try_start()
        else:
            # A navigation toward a fact that no longer holds is pointless: stop it, even while
            # an observation has suspended it.
            lost = [f for f in active.step.preconditions if not self._view.believed(f)]
            if lost and self._navigation:
                self._skills.control(active.goal_id, "cancel")
                active.goal_id = None
                self._active = None
                reason = f"precondition {lost[0]} no longer holds"
                self._event(active.step, "cancel", reason)
                self._status(active.step, StepState.FAILED, reason)

    def _blocking_precondition(self, step: TaskStep) -> tuple[Fact | None, str | None, bool, str]:
        """What keeps the step from starting: (fact, missing object, verify now, reason)."""
        for obj in step.missing:
            return None, obj, False, f"the place of {obj} is unknown"
        now = self.now_s()
        gate = self._scheme.gate if self._observes_before else PreconditionGate.MISSING
        for fact in step.preconditions:
            belief = self._view.belief(fact)
            if belief is None:
                obj = self._domain.observables[fact.predicate].object_of(fact)
                return fact, obj, False, f"{fact} is not known"
            if fact in self._unverifiable:
                continue
            if gate is PreconditionGate.CONFIDENT:
                conf = self._view.confidence(fact, now)
                if conf < self._threshold:
                    return (
                        fact,
                        None,
                        False,
                        f"{fact} has confidence {conf:.3f} < {self._threshold}",
                    )
            elif gate is PreconditionGate.VERIFY:
                active = self._active
                assert active is not None
                if belief.observed_at_s < active.dispatched_at_s:
                    return fact, None, True, f"{fact} must be verified before {step.behavior}"
        return None, None, False, ""

    def _try_start(self) -> None:
        active = self._active
        assert active is not None
        fact, missing, verify_now, reason = self._blocking_precondition(active.step)
        if reason:
            if not active.asked:
                active.asked = True
                self._status(active.step, StepState.WAITING, reason)
                self.publish(
                    topics.OBSERVATION_NEED,
                    ObservationNeed(active.step, fact, missing, verify_now, self.now_s()),
                )
            return
        self._status(active.step, StepState.STARTED, "")
        away_m = self._away_from_place(active.step)
        if away_m is not None:
            # Driving there is a behavior of its own, so the step's time limit counts from
            # where the step can start.
            active.approaching = True
            self._approach_event(active.step, "start", f"{away_m:.2f} m from its place")
            active.goal_id = self._skills.send(
                NavigateGoal(place=active.step.target_place), self._on_result
            )
            return
        self._begin(active)

    def _begin(self, active: _Active) -> None:
        active.started_at_s = self.now_s()
        self._send_skill(active)
        self._event(active.step, "start", "preconditions hold")

    def _away_from_place(self, step: TaskStep) -> float | None:
        pose = self._robot.pose
        if self._places is None or pose is None or step.target_place is None:
            return None
        away_m = pose.distance_to(self._places.access_pose(step.target_place))
        return away_m if away_m > AT_PLACE_M else None

    def _approach_event(self, step: TaskStep, event: str, reason: str) -> None:
        self.publish(
            topics.TRACE_BEHAVIOR,
            BehaviorEvent(
                f"{step.step_id}.approach",
                "task",
                "approach",
                (step.target_place or "",),
                event,
                self.now_s(),
                reason,
                None,
            ),
        )

    def _send_skill(self, active: _Active) -> None:
        active.repositioning = False
        active.goal_id = self._skills.send(
            self._goal(active.step), self._on_result, self._on_skill_state
        )

    def _reposition(self, active: _Active, why: str) -> None:
        """Drive to the step's place, then run its skill again."""
        active.repositions += 1
        active.repositioning = True
        self._event(active.step, "retry", f"{why}: driving to {active.step.target_place} first")
        active.goal_id = self._skills.send(
            NavigateGoal(place=active.step.target_place), self._on_result
        )

    def _goal(self, step: TaskStep) -> SkillGoal:
        return self._domain.skill_goal(step)

    # --- robot --------------------------------------------------------------------------------

    def _on_skill_state(self, update: SkillStateUpdate) -> None:
        active = self._active
        if active is None or active.goal_id != update.goal_id:
            return
        if update.state is SkillState.SUSPENDED and not active.suspended:
            active.suspended = True
            self._event(active.step, "suspend", "an observation has the robot")
            self._status(active.step, StepState.SUSPENDED, "")
        elif update.state is SkillState.ACTIVE and active.suspended:
            active.suspended = False
            self._event(active.step, "resume", "")
            self._status(active.step, StepState.RESUMED, "")

    def _on_result(self, result: SkillResult) -> None:
        active = self._active
        if active is None or active.goal_id != result.goal_id:
            return
        step = active.step
        if active.approaching:
            active.approaching = False
            if result.state is SkillState.SUCCEEDED:
                self._approach_event(step, "end", "")
                self._begin(active)
                return
            self._approach_event(step, "fail", result.reason)
            self._active = None
            reason = f"could not drive to {step.target_place}: {result.reason}"
            failure = result.failure if result.state is SkillState.FAILED else None
            self._status(step, StepState.FAILED, reason, failure)
            return
        if active.repositioning:
            self._after_reposition(active, result)
            return
        if result.state is SkillState.SUCCEEDED:
            self._active = None
            self._report_effects(step, result)
            self._event(step, "end", "")
            self._status(step, StepState.SUCCEEDED, "")
        elif result.state is SkillState.FAILED:
            failure = result.failure or FailureKind.INVALID
            if (
                failure is FailureKind.NOT_AT_PLACE
                and step.target_place is not None
                and active.repositions < MAX_REPOSITIONS
            ):
                self._reposition(active, result.reason)
                return
            if (
                failure.transient
                and active.fault_retries < MAX_FAULT_RETRIES
                and self._retry_fits(active)
            ):
                active.fault_retries += 1
                self._event(step, "retry", f"{result.reason}; trying again")
                self._send_skill(active)
                return
            self._active = None
            if failure is FailureKind.ABSENT:
                self._report_absent(step, result)
            self._event(step, "fail", result.reason)
            self._status(step, StepState.FAILED, result.reason, failure)
        else:
            self._active = None
            self._event(step, "fail", f"canceled: {result.reason}")
            self._status(step, StepState.FAILED, f"canceled: {result.reason}")

    def _retry_fits(self, active: _Active) -> bool:
        """Another try ends within the step's time limit; if not, the step fails and the task
        decision plans a new one, with a limit of its own."""
        limit = active.step.max_duration_s
        if limit is None:
            return True
        return self.now_s() - active.started_at_s + active.step.estimate_s <= limit

    def _after_reposition(self, active: _Active, result: SkillResult) -> None:
        if result.state is SkillState.SUCCEEDED:
            self._send_skill(active)
            return
        failure = result.failure or FailureKind.INVALID
        if failure.transient and active.fault_retries < MAX_FAULT_RETRIES:
            active.fault_retries += 1
            self._reposition(active, result.reason)
            return
        self._active = None
        reason = f"could not drive to {active.step.target_place}: {result.reason}"
        self._event(active.step, "fail", reason)
        if result.state is SkillState.FAILED:
            self._status(active.step, StepState.FAILED, reason, failure)
        else:
            self._status(active.step, StepState.FAILED, f"canceled: {result.reason}")

    def _report_absent(self, step: TaskStep, result: SkillResult) -> None:
        """The object the step needed was not there: the reactive trigger for a search."""
        for fact in step.preconditions:
            self.publish(
                topics.KNOWLEDGE_UPDATE,
                KnowledgeUpdate(
                    result.t_s, f"{step.behavior} failed: {result.reason}", denied=(fact,)
                ),
            )
            self.publish(
                topics.OBSERVATION_NEED,
                ObservationNeed(step, fact, self._object(fact), False, self.now_s()),
            )

    def _object(self, fact: Fact) -> str:
        return self._domain.observables[fact.predicate].object_of(fact)

    def _report_effects(self, step: TaskStep, result: SkillResult) -> None:
        """k' = k ∪ alpha(xi): the step's PDDL effects become knowledge."""
        added, deleted = self._domain.effects(step)
        if not added and not deleted:
            return
        reason = f"{step.behavior}({', '.join(step.args)}) done"
        self.publish(
            topics.KNOWLEDGE_UPDATE,
            KnowledgeUpdate(result.t_s, reason, asserted=added, retracted=deleted),
        )

    # --- reporting ----------------------------------------------------------------------------

    def _status(
        self,
        step: TaskStep,
        state: StepState,
        reason: str,
        failure: FailureKind | None = None,
    ) -> None:
        self.publish(
            topics.STEP_STATUS,
            StepStatus(step, state, self.now_s(), reason, "" if failure is None else str(failure)),
        )

    def _event(self, step: TaskStep, event: str, reason: str) -> None:
        self.publish(
            topics.TRACE_BEHAVIOR,
            BehaviorEvent(
                step.step_id,
                "task",
                step.behavior,
                step.args,
                event,
                self.now_s(),
                reason,
                step.max_duration_s,
            ),
        )
