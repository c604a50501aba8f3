"""Behavior scheduling agent: owns the robot as one resource.

It dispatches the planned task behaviors in order, and decides whether an observation may have
the robot (Algorithm 4). Two admission rules, chosen by `Admission`:

- `paper`, Algorithm 4 as written: grant when the observation's cost (travel to it plus its own
  work) is below the task behavior's residual time, `limit - elapsed`; never preempt. This lets
  the task behavior overrun, because the robot still has to drive from wherever the observation
  left it to the behavior's goal.
- `deadline-safe` (the default): the residual time also pays for the way back and a margin,

      elapsed + travel to the observation + the observation's own work
              + travel from there to the behavior's goal + safety margin <= limit,

  and while a suspended behavior waits, the scheduler watches the clock and preempts the
  observation as soon as the way back to the goal would no longer fit.

Travel times are computed by this agent from the static map, not taken from the requester.

An observation granted because a task step waited for it (or the robot was idle) serves that
step; when a new plan replaces the step, the observation is asked to yield after the place it is
looking at, so that the new plan does not wait for a tour it no longer needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from activeobs.agents.map_services import MapServices
from activeobs.domain.behaviors import TaskStep
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent, TravelWatch
from activeobs.runtime.messages import (
    Envelope,
    SchedulePreempt,
    ScheduleRelease,
    ScheduleReply,
    ScheduleRequest,
    StepCommand,
    StepState,
    StepStatus,
    TaskSequence,
)
from activeobs.runtime.skill_client import PoseWatch
from activeobs.schemes.base import Admission
from activeobs.world.pose import Pose2D


@dataclass(frozen=True)
class AdmissionCheck:
    """The deadline-safe test of one request, kept for the trace and for tests."""

    granted: bool
    reason: str
    required_s: float = 0.0
    limit_s: float | None = None


def admit_as_in_paper(
    *, elapsed_s: float, travel_to_s: float, work_s: float, max_duration_s: float | None
) -> AdmissionCheck:
    """Algorithm 4 as written: the observation's cost below the residual time, limit - elapsed."""
    cost = travel_to_s + work_s
    if max_duration_s is None:
        return AdmissionCheck(True, "the task behavior has no time limit", cost, None)
    residual = max_duration_s - elapsed_s
    verdict = "<" if cost < residual else ">="
    reason = (
        f"cost {travel_to_s:.1f} there + {work_s:.1f} work = {cost:.1f} {verdict} residual "
        f"{max_duration_s:.1f} - {elapsed_s:.1f} elapsed = {residual:.1f} s"
    )
    return AdmissionCheck(cost < residual, reason, elapsed_s + cost, max_duration_s)


def admit(
    *,
    elapsed_s: float,
    travel_to_s: float,
    work_s: float,
    rejoin_s: float,
    margin_s: float,
    max_duration_s: float | None,
) -> AdmissionCheck:
    """Deadline-safe Algorithm 4: does the observation fit the task behavior's time limit?"""
    required = elapsed_s + travel_to_s + work_s + rejoin_s + margin_s
    if max_duration_s is None:
        return AdmissionCheck(True, "the task behavior has no time limit", required, None)
    if required <= max_duration_s:
        return AdmissionCheck(
            True,
            f"fits: {elapsed_s:.1f} elapsed + {travel_to_s:.1f} there + {work_s:.1f} work + "
            f"{rejoin_s:.1f} back + {margin_s:.1f} margin = {required:.1f} "
            f"<= {max_duration_s:.1f} s",
            required,
            max_duration_s,
        )
    return AdmissionCheck(
        False,
        f"would overrun: {elapsed_s:.1f} elapsed + {travel_to_s:.1f} there + {work_s:.1f} work + "
        f"{rejoin_s:.1f} back + {margin_s:.1f} margin = {required:.1f} > {max_duration_s:.1f} s",
        required,
        max_duration_s,
    )


@dataclass
class _Running:
    step: TaskStep
    state: StepState
    started_at_s: float | None = None
    reported: bool = False  # the task execution agent has answered the dispatch


@dataclass
class _Grant:
    request: ScheduleRequest
    envelope: Envelope
    check: AdmissionCheck
    confirmed: bool = False
    serves: str | None = None  # the waiting step it was granted for; None: it suspended one


class SchedulerAgent(Agent):
    def __init__(
        self,
        estimator: MapServices,
        *,
        navigations: frozenset[str],
        safety_margin_s: float,
        admission: Admission = Admission.DEADLINE_SAFE,
        name: str = "scheduler",
    ) -> None:
        super().__init__(name)
        self._estimator = estimator
        self._navigations = navigations  # the behaviors an observation may suspend
        self._margin_s = safety_margin_s
        self._admission = admission
        self._denied: dict[str, str] = {}
        self._queue: list[TaskStep] = []
        self._current: _Running | None = None
        self._grant: _Grant | None = None  # the observation that has, or is about to get, the robot
        self._robot = PoseWatch(self)
        self._finished = False

    def on_start(self) -> None:
        self.on_payload(topics.PLAN_SEQUENCE, TaskSequence, self._on_sequence)
        self.on_payload(topics.STEP_STATUS, StepStatus, self._on_status)
        self.subscribe(topics.SCHEDULE_REQUEST, self._on_request)
        self.on_payload(topics.SCHEDULE_RELEASE, ScheduleRelease, self._on_release)
        self._robot.start()

    def waiting_for(self) -> str:
        parts = []
        if self._current is not None:
            step = self._current.step
            parts.append(f"{step.behavior} {step.step_id} is {self._current.state}")
        if self._grant is not None:
            parts.append(f"{self._grant.request.obs_id} has the robot")
        if self._queue:
            parts.append(f"{len(self._queue)} steps queued")
        if not parts:
            return "no plan to dispatch"
        return "; ".join(parts)

    # --- task behaviors -----------------------------------------------------------------------

    def _on_sequence(self, seq: TaskSequence) -> None:
        self._queue = list(seq.steps)
        current = self._current
        if current is not None and current.state is StepState.WAITING:
            self._command("withdraw", current.step, f"replaced by plan {seq.plan_id}")
            self._current = None
        grant = self._grant
        if grant is not None and grant.serves is not None:
            # It was granted for a step this plan replaced: done with the place it is at, the
            # robot goes back to the plan, which asks again if it still needs the observation.
            reason = f"plan {seq.plan_id} replaced {grant.serves}"
            self.decide(f"yield {grant.request.kind} {grant.request.obs_id}", reason)
            self.publish(
                topics.schedule_preempt(grant.request.requester),
                SchedulePreempt(grant.request.request_id, reason, True, self.now_s()),
            )
            grant.serves = None
        self._dispatch_next()

    def _dispatch_next(self) -> None:
        if self._current is not None or self._grant is not None or not self._queue:
            return
        step = self._queue.pop(0)
        self._current = _Running(step, StepState.WAITING)
        self._command("dispatch", step, "next in the plan")

    def _command(self, op: str, step: TaskStep, reason: str) -> None:
        self.publish(topics.task_command(step.behavior), StepCommand(op, step, reason))

    def _on_status(self, status: StepStatus) -> None:
        current = self._current
        if current is None or current.step.step_id != status.step.step_id:
            return
        current.reported = True
        if status.state is StepState.STARTED:
            current.state = StepState.STARTED
            current.started_at_s = status.t_s
        elif status.state is StepState.SUSPENDED:
            current.state = StepState.SUSPENDED
            grant = self._grant
            if grant is not None and not grant.confirmed:
                self._confirm(grant)
        elif status.state is StepState.RESUMED:
            current.state = StepState.STARTED
        elif status.state is StepState.WAITING:
            current.state = StepState.WAITING
        elif status.state is StepState.SUCCEEDED:
            self._current = None
            self._dispatch_next()
        elif status.state is StepState.FAILED:
            # The rest of this plan assumed the step would succeed: wait for a new plan.
            self._current = None
            self._queue = []
        elif status.state is StepState.WITHDRAWN:
            pass

    # --- observations -------------------------------------------------------------------------

    def _on_request(self, envelope: Envelope) -> None:
        request = envelope.payload
        if not isinstance(request, ScheduleRequest):
            raise TypeError(f"expected ScheduleRequest on {envelope.topic}, got {request!r}")
        if self._grant is not None:
            self._reply(envelope, request, False, "the robot is busy with another observation")
            return
        current = self._current
        if current is not None and not current.reported:
            self._reply(envelope, request, False, f"{current.step.behavior} is being dispatched")
            return
        if current is None or current.state is StepState.WAITING:
            reason = (
                "the robot is idle"
                if current is None
                else f"{current.step.behavior} {current.step.step_id} waits for knowledge"
            )
            check = AdmissionCheck(True, reason)
            serves = "the idle robot" if current is None else current.step.step_id
            self._grant = _Grant(request, envelope, check, confirmed=True, serves=serves)
            self._reply(envelope, request, True, reason)
            return
        step = current.step
        if step.behavior not in self._navigations or current.state is not StepState.STARTED:
            self._reply(envelope, request, False, f"{step.behavior} cannot be suspended")
            return
        check = self._check(request, current)
        if not check.granted:
            self._reply(envelope, request, False, check.reason)
            return
        self._grant = _Grant(request, envelope, check)
        self._command("suspend", step, f"observation {request.obs_id}: {check.reason}")

    def _check(self, request: ScheduleRequest, current: _Running) -> AdmissionCheck:
        now = self.now_s()
        assert current.started_at_s is not None
        travel_to = request.travel_s
        if request.end_pose is not None and self._pose is not None:
            travel_to = self._estimator.travel_s(self._pose, request.end_pose)
        if self._admission is Admission.PAPER:
            return admit_as_in_paper(
                elapsed_s=now - current.started_at_s,
                travel_to_s=travel_to,
                work_s=request.work_s,
                max_duration_s=current.step.max_duration_s,
            )
        end = request.end_pose if request.end_pose is not None else self._pose
        rejoin = 0.0
        if end is not None and current.step.target_place is not None:
            rejoin = self._estimator.travel_s(
                end, self._estimator.access_pose(current.step.target_place)
            )
        return admit(
            elapsed_s=now - current.started_at_s,
            travel_to_s=travel_to,
            work_s=request.work_s,
            rejoin_s=rejoin,
            margin_s=self._margin_s,
            max_duration_s=current.step.max_duration_s,
        )

    def _confirm(self, grant: _Grant) -> None:
        grant.confirmed = True
        self._reply(grant.envelope, grant.request, True, grant.check.reason)

    def _reply(
        self, envelope: Envelope, request: ScheduleRequest, granted: bool, reason: str
    ) -> None:
        verdict = "granted" if granted else "denied"
        # A request denied again for the same reason is traced once, not every retry.
        if granted or self._denied.get(request.obs_id) != reason:
            self.decide(f"{verdict} {request.kind} {request.obs_id}", reason)
        if granted:
            self._denied.pop(request.obs_id, None)
        else:
            self._denied[request.obs_id] = reason
        self.bus.reply(
            envelope,
            ScheduleReply(request.request_id, granted, reason, self.now_s()),
            sender=self.name,
        )

    def _on_release(self, release: ScheduleRelease) -> None:
        grant = self._grant
        if grant is None or grant.request.request_id != release.request_id:
            return
        self._grant = None
        current = self._current
        if current is not None and current.state is StepState.SUSPENDED:
            self._command("resume", current.step, f"observation {grant.request.obs_id} done")
        self._dispatch_next()

    # --- deadline watch -----------------------------------------------------------------------

    @property
    def _pose(self) -> Pose2D | None:
        return self._robot.pose

    def next_tick_s(self) -> float | None:
        # The deadline watch runs only while an observation holds a suspended behavior.
        # What on_tick checks, but the robot's pose: held-back robot news must leave it alone.
        return None if self._watched() is not None else math.inf

    def tick_watch(self) -> TravelWatch | None:
        # on_tick's test, with the robot's pose left to whoever holds it: no preempt is due
        # while now + the way back + half the margin stays before the deadline.
        watched = self._watched()
        if watched is None:
            return None
        current = watched[1]
        assert current.started_at_s is not None and current.step.max_duration_s is not None
        assert current.step.target_place is not None
        deadline_s = current.started_at_s + current.step.max_duration_s
        return TravelWatch(
            self._estimator.access_pose(current.step.target_place),
            deadline_s - self._margin_s / 2.0,
        )

    def _watched(self) -> tuple[_Grant, _Running] | None:
        """The confirmed grant and the suspended step whose deadline the watch keeps, if any
        (none under the paper's admission: Algorithm 4 as written never preempts)."""
        grant, current = self._grant, self._current
        if (
            self._admission is Admission.PAPER
            or grant is None
            or not grant.confirmed
            or current is None
            or current.state is not StepState.SUSPENDED
            or current.started_at_s is None
            or current.step.max_duration_s is None
            or current.step.target_place is None
        ):
            return None
        return grant, current

    def on_tick(self, now_s: float) -> None:
        watched = self._watched()
        if watched is None or self._pose is None:
            return
        grant, current = watched
        # Checked by _watched; mypy does not carry the narrowing through the tuple.
        assert current.started_at_s is not None and current.step.max_duration_s is not None
        assert current.step.target_place is not None
        back_s = self._estimator.travel_s(
            self._pose, self._estimator.access_pose(current.step.target_place)
        )
        deadline_s = current.started_at_s + current.step.max_duration_s
        if now_s + back_s + self._margin_s / 2.0 >= deadline_s:
            self.decide(
                f"preempt {grant.request.kind} {grant.request.obs_id}",
                f"{current.step.behavior} {current.step.step_id} needs {back_s:.1f} s to its goal "
                f"and has {deadline_s - now_s:.1f} s left",
            )
            self.publish(
                topics.schedule_preempt(grant.request.requester),
                SchedulePreempt(grant.request.request_id, "the deadline", False, now_s),
            )
