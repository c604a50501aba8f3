"""Observation execution agents, one per observation kind (search, verify).

Each holds the observations assigned to it and decides *when* to run them: right away when a
task behavior waits for the result (blocking), or, if the scheme is opportunistic, while the robot
drives a task route and a detour to a viewpoint of the target place is cheap. It asks the
scheduler for the robot, drives to the viewpoint, scans, reports every marker seen and every place
covered to knowledge management, and releases the robot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from activeobs.agents.knowledge_view import KnowledgeView
from activeobs.agents.map_services import MapServices
from activeobs.domain.behaviors import ObservationGoal, ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domain.specs import Observable
from activeobs.knowledge.decay import DecayModel
from activeobs.robot.skills import NavigateGoal, ScanGoal, SkillResult, SkillState
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent, Ignore
from activeobs.runtime.messages import (
    BehaviorEvent,
    Envelope,
    KnowledgeDelta,
    KnowledgeUpdate,
    ObservationAssignment,
    ObservationOutcome,
    ObservationResult,
    ObservationWithdrawal,
    SchedulePreempt,
    ScheduleRelease,
    ScheduleReply,
    ScheduleRequest,
    StepState,
    StepStatus,
)
from activeobs.runtime.skill_client import PoseWatch, SkillClient
from activeobs.schemes.base import ObservationScheme
from activeobs.world.pose import Pose2D

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.intp]
_Tiers = tuple[tuple[tuple[str, Fact], ...], ...]

AT_VIEWPOINT_M = 0.05
# Scans of one verify that did not cover its place: after the first, the robot drives to the
# viewpoint itself (not near it), then tries the next viewpoints; past this many it gives up.
MAX_UNCOVERED = 4
EXACT_PER_PLACE = 4


_QUIET_WHEN_UNASSIGNED = frozenset(
    (topics.STEP_STATUS, topics.KNOWLEDGE_DELTA, topics.TRACE_BEHAVIOR)
)


@dataclass(frozen=True)
class _Viewpoints:
    """Viewpoints of several places, side by side."""

    places: tuple[str, ...]
    poses: tuple[Pose2D, ...]
    xy: npt.NDArray[np.float64]
    work_s: npt.NDArray[np.float64]


@dataclass(frozen=True)
class Opportunity:
    """A candidate observation during a task route, with its cost."""

    obs_id: str
    place: str
    viewpoint: Pose2D
    travel_s: float
    work_s: float
    detour_s: float


@dataclass
class _Run:
    goal: ObservationGoal
    request_id: str
    behavior_id: str
    places: list[str]
    blocking: bool
    first_viewpoint: Pose2D | None
    skill_id: str | None = None
    place: str | None = None
    scanned: list[str] = field(default_factory=list)
    started_at_s: float = 0.0
    stopping: str = ""  # set when preempted or withdrawn: finish at the next skill result
    yielding: str = ""  # set when asked to yield: finish after the place being observed


class ObservationExecAgent(Agent):
    def __init__(
        self,
        kind: ObservationKind,
        scheme: ObservationScheme,
        decay: DecayModel,
        services: MapServices,
        *,
        observables: Mapping[str, Observable],
        locators: Mapping[str, Observable],
        navigations: frozenset[str],
        threshold: float,
        max_detour_s: float,
        limit_s: float | None,
        scan_s: float,
        trigger_period_s: float = 1.0,
        retry_after_s: float = 2.0,
    ) -> None:
        super().__init__(f"observation_exec.{kind}")
        self.kind = kind
        self._scheme = scheme
        self._view = KnowledgeView(decay, locators)
        self._observables = observables
        self._navigations = navigations
        self._scan_s = scan_s
        self._map = services
        self._threshold = threshold
        self._max_detour_s = max_detour_s
        self._viewpoint_cache: dict[tuple[str, ...], _Viewpoints] = {}
        # Per search: its goal, and each tier's places with the fact each would refute.
        self._tier_cache: dict[str, tuple[ObservationGoal, _Tiers]] = {}
        self._uncovered: dict[tuple[str, str], int] = {}  # (obs_id, place) -> scans that missed
        self._limit_s = limit_s
        self._period_s = trigger_period_s
        self._retry_after_s = retry_after_s
        self._skills = SkillClient(self)
        self._pending: dict[str, ObservationGoal] = {}
        self._scanned: dict[str, set[str]] = {}
        self._robot = PoseWatch(self)
        self._nav: TaskStep | None = None  # the task navigation now driving, if any
        self._waiting: set[str] = set()  # task steps waiting for knowledge
        self._request: ScheduleRequest | None = None
        self._planned: tuple[ObservationGoal, list[str], Pose2D | None] | None = None
        self._run: _Run | None = None
        self._runs = 0
        self._requests = 0
        self._next_eval_s = 0.0
        self._retry_at_s: dict[str, float] = {}
        self._others_running: set[str] = set()
        self._running_steps: set[str] = set()  # task steps that have the robot
        # Task behaviors and this agent's own runs: _on_behavior returns at once.
        self._ignored = (
            Ignore(topics.TRACE_BEHAVIOR, "category", ("observation",), keep=True),
            Ignore(topics.TRACE_BEHAVIOR, "name", (str(self.kind),)),
        )

    def on_start(self) -> None:
        self._skills.start()
        self._robot.start()
        self.on_payload(topics.observation_assign(self.kind), ObservationAssignment, self._assign)
        self.on_payload(
            topics.observation_withdraw(self.kind), ObservationWithdrawal, self._withdraw
        )
        self.on_payload(topics.KNOWLEDGE_DELTA, KnowledgeDelta, self._view.apply)
        self.on_payload(topics.STEP_STATUS, StepStatus, self._on_step)
        self.on_payload(topics.schedule_preempt(self.name), SchedulePreempt, self._on_preempt)
        self.on_payload(topics.TRACE_BEHAVIOR, BehaviorEvent, self._on_behavior)

    def waiting_for(self) -> str:
        if self._run is not None:
            return f"{self._run.goal.obs_id} running at {self._run.place}"
        if self._request is not None:
            return f"a reply to {self._request.request_id}"
        if not self._pending:
            return ""
        pending = ", ".join(sorted(self._pending))
        if self._pose is None:
            return f"{pending} pending; the robot's pose is unknown"
        blocking = [g.obs_id for g in self._pending.values() if self._is_blocking(g)]
        if blocking:
            return f"{pending} pending; {', '.join(blocking)} would block, but is not asked for"
        return f"{pending} pending, waiting for a route to observe them on the way"

    # --- bookkeeping --------------------------------------------------------------------------

    def _assign(self, msg: ObservationAssignment) -> None:
        self._pending[msg.goal.obs_id] = msg.goal
        self._scanned.setdefault(msg.goal.obs_id, set())

    def _withdraw(self, msg: ObservationWithdrawal) -> None:
        self._pending.pop(msg.obs_id, None)
        self._retry_at_s.pop(msg.obs_id, None)
        run = self._run
        if run is not None and run.goal.obs_id == msg.obs_id and not run.stopping:
            run.stopping = f"withdrawn: {msg.reason}"
            if run.skill_id is not None:
                self._skills.control(run.skill_id, "cancel")
            else:
                self._finish(ObservationResult.ABORTED, run.stopping)

    def _on_step(self, status: StepStatus) -> None:
        step = status.step
        if status.state is StepState.WAITING:
            self._waiting.add(step.step_id)
        else:
            self._waiting.discard(step.step_id)
        if status.state in (StepState.STARTED, StepState.SUSPENDED, StepState.RESUMED):
            self._running_steps.add(step.step_id)
        else:
            self._running_steps.discard(step.step_id)
        if step.behavior in self._navigations:
            if status.state in (StepState.STARTED, StepState.RESUMED):
                self._nav = step
            elif status.state is not StepState.SUSPENDED:
                self._nav = None

    def ignored_deliveries(self) -> tuple[Ignore, ...]:
        return self._ignored

    def quiet_subscriptions(self) -> frozenset[str]:
        # With nothing pending, running or asked for, these only update what the agent knows
        # (no publishing; wants_idle stays False, no tick is due) until an assignment comes.
        if self._pending or self._run is not None or self._request is not None:
            return frozenset()
        return _QUIET_WHEN_UNASSIGNED

    def _on_behavior(self, event: BehaviorEvent) -> None:
        # While another observation agent has the robot, asking would only be denied.
        if any(rule.ignores(event) for rule in self._ignored):
            return
        if event.event == "start":
            self._others_running.add(event.behavior_id)
        else:
            self._others_running.discard(event.behavior_id)

    @property
    def _pose(self) -> Pose2D | None:
        return self._robot.pose

    # --- when to observe ----------------------------------------------------------------------

    def _candidates(self, goal: ObservationGoal) -> list[str]:
        if goal.kind is ObservationKind.VERIFY:
            return list(goal.places)
        scanned = self._scanned.get(goal.obs_id, set())
        now = self.now_s()
        trusted = self._scheme.uses_negative_knowledge and goal.trust_negatives
        for tier in self._tiers(goal):
            places = [
                place
                for place, fact in tier
                if place not in scanned
                and not (trusted and self._view.known_absent(fact, now, self._threshold))
            ]
            if places:
                return places
        return []

    def _tiers(self, goal: ObservationGoal) -> _Tiers:
        """The search's places, tier by tier, each with its fact (built once per goal)."""
        cached = self._tier_cache.get(goal.obs_id)
        if cached is not None and cached[0] is goal:
            return cached[1]
        if len(self._tier_cache) > 256:
            self._tier_cache.clear()
        observable = self._observables[goal.target.predicate]
        obj = observable.object_of(goal.target)
        tiers = tuple(
            tuple((place, observable.fact(obj, place)) for place in tier)
            for tier in (goal.places, goal.fallback)
        )
        self._tier_cache[goal.obs_id] = (goal, tiers)
        return tiers

    def wants_idle(self) -> bool:
        # What on_idle checks before acting, but only state that messages change, never the
        # robot's pose or the time: held-back robot news must leave this hint alone, and a
        # goal waiting for its retry time must still be looked at once it is due.
        if not self._pending or self._run is not None or self._request is not None:
            return False
        if self._others_running:
            return False
        if self._scheme.opportunistic and self._nav is not None:
            return True
        return any(self._is_blocking(g) for g in self._pending.values())

    def next_idle_s(self) -> float | None:
        # With nothing that would block, on_idle only looks for a detour, once per period.
        if any(self._is_blocking(g) for g in self._pending.values()):
            return None
        return self._next_eval_s

    def on_idle(self, now_s: float) -> None:
        if (
            self._run is not None
            or self._request is not None
            or self._pose is None
            or self._others_running
        ):
            return
        ready = [
            g for g in self._pending.values() if self._retry_at_s.get(g.obs_id, -math.inf) <= now_s
        ]
        # What a waiting step needs goes first; then what was asked for while nothing runs.
        waited = [g for g in ready if g.for_step is not None and g.for_step in self._waiting]
        for goal in waited or [g for g in ready if self._is_blocking(g)]:
            self._request_blocking(goal)
            return
        if not self._scheme.opportunistic or self._nav is None or now_s < self._next_eval_s:
            return
        self._next_eval_s = now_s + self._period_s
        best = self.best_opportunity(now_s)
        if best is not None:
            goal = self._pending[best.obs_id]
            self._send_request(
                goal, [best.place], best.viewpoint, best.travel_s, best.work_s, False
            )

    def _is_blocking(self, goal: ObservationGoal) -> bool:
        """A task step waits for this observation, or it was asked for while nothing runs."""
        if goal.for_step is not None and goal.for_step in self._waiting:
            return True
        return goal.blocking and not self._running_steps

    def best_opportunity(self, now_s: float) -> Opportunity | None:
        """The cheapest detour from the current route to observe a pending target."""
        nav, pose = self._nav, self._pose
        if nav is None or pose is None or nav.target_place is None:
            return None
        goal_pose = self._map.access_pose(nav.target_place)
        direct_s = self._map.travel_s(pose, goal_pose)
        # Straight-line bounds first, then exact path queries in order of the bound, stopping
        # as soon as no remaining candidate can beat the best found.
        speed_mps = self._map.max_speed_mps
        here = np.array([pose.x_m, pose.y_m])
        there = np.array([goal_pose.x_m, goal_pose.y_m])
        kept: list[tuple[str, _Viewpoints, IntArray]] = []
        lowers: list[FloatArray] = []
        for goal in self._pending.values():
            if self._retry_at_s.get(goal.obs_id, -math.inf) > now_s:
                continue
            candidates = self._viewpoint_arrays(tuple(self._candidates(goal)))
            if candidates is None:
                continue
            # Straight-line bounds of every viewpoint at once (never above the exact times).
            lower_to = np.hypot(*(candidates.xy - here).T) / speed_mps
            lower = (
                lower_to
                + candidates.work_s
                + np.hypot(*(candidates.xy - there).T) / speed_mps
                - direct_s
            )
            keep = lower <= self._max_detour_s
            if self._limit_s is not None:
                keep &= lower_to + candidates.work_s <= self._limit_s
            index = np.flatnonzero(keep)
            if index.size:
                kept.append((goal.obs_id, candidates, index))
                lowers.append(lower[index])
        if not kept:
            return None
        # In order of the bound, ties in the order found (a stable sort).
        all_lower = np.concatenate(lowers)
        owner = np.repeat(np.arange(len(kept)), [len(i) for _, _, i in kept])
        position = np.concatenate([np.arange(len(i)) for _, _, i in kept])
        best: Opportunity | None = None
        tried: dict[str, int] = {}
        for k in np.argsort(all_lower, kind="stable"):
            lower_k = float(all_lower[k])
            if best is not None and lower_k >= best.detour_s:
                break
            obs_id, candidates, index = kept[owner[k]]
            i = int(index[position[k]])
            place = candidates.places[i]
            # Viewpoints of one place are close together: the best few bounds decide.
            tried[place] = tried.get(place, 0) + 1
            if tried[place] > EXACT_PER_PLACE:
                continue
            vp, work_s = candidates.poses[i], float(candidates.work_s[i])
            travel_s = self._map.travel_s(pose, vp)
            if self._limit_s is not None and travel_s + work_s > self._limit_s:
                continue
            detour_s = travel_s + work_s + self._map.travel_s(vp, goal_pose) - direct_s
            if detour_s <= self._max_detour_s and (best is None or detour_s < best.detour_s):
                best = Opportunity(obs_id, place, vp, travel_s, work_s, detour_s)
        return best

    def _viewpoint_arrays(self, places: tuple[str, ...]) -> _Viewpoints | None:
        """The viewpoints of `places` as arrays, with each one's turn and scan time. Cached:
        the map is static, and the candidates of a search shrink one place at a time."""
        if not places:
            return None
        found = self._viewpoint_cache.get(places)
        if found is None:
            if len(self._viewpoint_cache) > 256:
                self._viewpoint_cache.clear()
            pairs = [(p, vp) for p in places for vp in self._map.viewpoints(p)]
            found = _Viewpoints(
                places=tuple(p for p, _ in pairs),
                poses=tuple(vp for _, vp in pairs),
                xy=np.array([(vp.x_m, vp.y_m) for _, vp in pairs], dtype=float).reshape(-1, 2),
                work_s=np.array([self._map.scan_work_s(vp, p) for p, vp in pairs], dtype=float),
            )
            self._viewpoint_cache[places] = found
        return found

    def _request_blocking(self, goal: ObservationGoal) -> None:
        places = self._candidates(goal)
        if not places:
            self._outcome(goal, ObservationResult.NOT_FOUND, "no candidate place left", ())
            self._pending.pop(goal.obs_id, None)
            return
        pose = self._pose
        assert pose is not None
        vp, travel_s = self._nearest_viewpoint(pose, places[0])
        work_s = self._map.scan_work_s(vp, places[0]) if vp is not None else 0.0
        self._send_request(goal, places, vp, travel_s, work_s, True)

    def _nearest_viewpoint(
        self, pose: Pose2D, place: str, *, skip: int = 0
    ) -> tuple[Pose2D | None, float]:
        """The viewpoint of `place` nearest to `pose` by travel time, or with `skip`, the one
        that many places further down that order, round again past the last (None when there
        is none)."""
        views = self._map.viewpoints(place)
        if skip == 0:
            best: tuple[Pose2D | None, float] = (None, math.inf)
            for vp in views:
                if self._map.lower_bound_s(pose, vp) >= best[1]:
                    continue
                travel_s = self._map.travel_s(pose, vp)
                if travel_s < best[1]:
                    best = (vp, travel_s)
            return best
        ordered = [
            (t, i)
            for t, i in sorted((self._map.travel_s(pose, vp), i) for i, vp in enumerate(views))
            if math.isfinite(t)
        ]
        if not ordered:
            return None, math.inf
        travel_s, index = ordered[skip % len(ordered)]
        return views[index], travel_s

    def _send_request(
        self,
        goal: ObservationGoal,
        places: list[str],
        viewpoint: Pose2D | None,
        travel_s: float,
        work_s: float,
        blocking: bool,
    ) -> None:
        self._requests += 1
        request = ScheduleRequest(
            f"{self.name}/{self._requests}",
            self.name,
            goal.obs_id,
            self.kind,
            travel_s,
            work_s,
            viewpoint,
            blocking,
            self.now_s(),
        )
        self._request = request
        self._planned = (goal, places, viewpoint)
        self.bus.request(topics.SCHEDULE_REQUEST, request, sender=self.name, on_reply=self._reply)

    def _reply(self, envelope: Envelope) -> None:
        reply = envelope.payload
        if not isinstance(reply, ScheduleReply):
            raise TypeError(f"expected ScheduleReply, got {type(reply).__name__}")
        request, planned = self._request, self._planned
        self._request, self._planned = None, None
        if request is None or planned is None or reply.request_id != request.request_id:
            return
        goal, places, viewpoint = planned
        if not reply.granted:
            self._retry_at_s[goal.obs_id] = self.now_s() + self._retry_after_s
            return
        if goal.obs_id not in self._pending:  # withdrawn while we asked
            self.publish(topics.SCHEDULE_RELEASE, ScheduleRelease(request.request_id, self.now_s()))
            return
        self._runs += 1
        self._run = _Run(
            goal,
            request.request_id,
            f"{goal.obs_id}.{self._runs}",
            places,
            request.blocking,
            viewpoint,
            started_at_s=self.now_s(),
        )
        self._event("start", f"{'blocking' if request.blocking else 'on the way'}: {reply.reason}")
        self._next_place()

    # --- doing it -----------------------------------------------------------------------------

    def _next_place(self) -> None:
        run = self._run
        assert run is not None
        if not run.places:
            result = (
                ObservationResult.NOT_FOUND
                if run.goal.kind is ObservationKind.SEARCH and not self._candidates(run.goal)
                else ObservationResult.PARTIAL
            )
            self._finish(result, "candidates scanned")
            return
        place = run.places.pop(0)
        run.place = place
        pose = self._pose
        assert pose is not None
        viewpoint = run.first_viewpoint
        run.first_viewpoint = None
        uncovered = self._uncovered.get((run.goal.obs_id, place), 0)
        if viewpoint is None or uncovered >= 2:
            viewpoint, _ = self._nearest_viewpoint(pose, place, skip=max(0, uncovered - 1))
        if viewpoint is None:
            self._scanned.setdefault(run.goal.obs_id, set()).add(place)
            self._next_place()
            return
        if pose.distance_to(viewpoint) <= (AT_VIEWPOINT_M if uncovered == 0 else 1e-9):
            self._scan(place)
        else:
            run.skill_id = self._skills.send(NavigateGoal(pose=viewpoint), self._on_nav_done)

    def _on_nav_done(self, result: SkillResult) -> None:
        run = self._run
        if run is None:
            return
        run.skill_id = None
        if run.stopping:
            self._finish(ObservationResult.ABORTED, run.stopping)
            return
        assert run.place is not None
        if result.state is not SkillState.SUCCEEDED:
            self._scanned.setdefault(run.goal.obs_id, set()).add(run.place)
            self._next_place()
            return
        self._scan(run.place)

    def _scan(self, place: str) -> None:
        run = self._run
        assert run is not None
        scan = ScanGoal(place=place, nominal_s=self._scan_s)
        run.skill_id = self._skills.send(scan, self._on_scan_done)

    def _on_scan_done(self, result: SkillResult) -> None:
        run = self._run
        if run is None:
            return
        run.skill_id = None
        scan = result.scan
        if scan is None or result.state is not SkillState.SUCCEEDED:
            # A scan we canceled ourselves (preempted, withdrawn) did not fail: say why it ended.
            self._finish(ObservationResult.ABORTED, run.stopping or f"scan failed: {result.reason}")
            return
        self.publish(
            topics.KNOWLEDGE_UPDATE,
            KnowledgeUpdate(scan.t_s, f"{run.goal.kind} {run.goal.obs_id}", scan=scan),
        )
        goal = run.goal
        observable = self._observables[goal.target.predicate]
        obj = observable.object_of(goal.target)
        assert run.place is not None
        run.scanned.append(run.place)
        covered = set(scan.places_covered) | {run.place}
        self._scanned.setdefault(goal.obs_id, set()).update(covered)
        seen_at = [s.place for s in scan.sightings if s.object == obj]
        if goal.kind is ObservationKind.VERIFY:
            place = observable.place_of(goal.target)
            if place in seen_at:
                self._finish(ObservationResult.CONFIRMED, f"{obj} seen at {place}")
            elif place in scan.places_covered:
                where = f", seen at {seen_at[0]}" if seen_at else ""
                self._finish(ObservationResult.REFUTED, f"{obj} not at {place}{where}")
            else:
                key = (goal.obs_id, place)
                self._uncovered[key] = self._uncovered.get(key, 0) + 1
                if self._uncovered[key] >= MAX_UNCOVERED:
                    reason = f"{place} not covered by {MAX_UNCOVERED} scans from its viewpoints"
                    self._finish(ObservationResult.UNOBSERVABLE, reason)
                else:
                    self._finish(ObservationResult.ABORTED, f"{place} not covered by the scan")
            return
        if seen_at:
            self._finish(ObservationResult.FOUND, f"{obj} seen at {seen_at[0]}", seen_at[0])
        elif run.stopping:
            self._finish(ObservationResult.ABORTED, run.stopping)
        elif run.yielding:
            self._finish(ObservationResult.PARTIAL, f"{obj} not at {run.place}; {run.yielding}")
        elif run.blocking:
            run.places = [p for p in run.places if p in self._candidates(goal)]
            self._next_place()
        else:
            self._finish(ObservationResult.PARTIAL, f"{obj} not at {run.place}")

    # --- its own time limit ---------------------------------------------------------------------

    def next_tick_s(self) -> float | None:
        # on_tick acts only once the running observation reaches its time limit.
        deadline = self.wake_at_s()
        return math.inf if deadline is None else deadline

    def wake_at_s(self) -> float | None:
        run = self._run
        if run is None or self._limit_s is None or run.stopping:
            return None
        return run.started_at_s + self._limit_s

    def on_tick(self, now_s: float) -> None:
        deadline = self.wake_at_s()
        run = self._run
        if run is None or deadline is None or now_s < deadline:
            return
        run.stopping = f"reached its time limit of {self._limit_s:g} s"
        if run.skill_id is not None:
            self._skills.control(run.skill_id, "cancel")
        else:
            self._finish(ObservationResult.ABORTED, run.stopping)

    def _on_preempt(self, preempt: SchedulePreempt) -> None:
        run = self._run
        if run is None or run.request_id != preempt.request_id or run.stopping:
            return
        if preempt.soft:
            run.yielding = f"yielded to the plan: {preempt.reason}"
            return
        run.stopping = "preempted by the scheduler to keep the task behavior's deadline"
        if run.skill_id is not None:
            self._skills.control(run.skill_id, "cancel")

    def _finish(self, result: ObservationResult, reason: str, found_at: str | None = None) -> None:
        run = self._run
        assert run is not None
        goal = run.goal
        self._event("fail" if result is ObservationResult.ABORTED else "end", reason)
        self._run = None
        if result in (
            ObservationResult.CONFIRMED,
            ObservationResult.REFUTED,
            ObservationResult.FOUND,
            ObservationResult.NOT_FOUND,
            ObservationResult.UNOBSERVABLE,
        ):
            self._pending.pop(goal.obs_id, None)
        self.publish(topics.SCHEDULE_RELEASE, ScheduleRelease(run.request_id, self.now_s()))
        self._outcome(goal, result, reason, tuple(run.scanned), found_at)

    def _outcome(
        self,
        goal: ObservationGoal,
        result: ObservationResult,
        reason: str,
        scanned: tuple[str, ...],
        found_at: str | None = None,
    ) -> None:
        self.publish(
            topics.OBSERVATION_OUTCOME,
            ObservationOutcome(
                goal.obs_id, goal.kind, goal.target, result, self.now_s(), scanned, found_at, reason
            ),
        )

    def _event(self, event: str, reason: str) -> None:
        run = self._run
        assert run is not None
        self.publish(
            topics.TRACE_BEHAVIOR,
            BehaviorEvent(
                run.behavior_id,
                "observation",
                str(self.kind),
                (str(run.goal.target), *run.goal.places),
                event,
                self.now_s(),
                reason,
                self._limit_s,
            ),
        )
