"""The world simulator: a `RobotSkills` backend running in virtual time.

A world of places, objects that lie on them and people who stand at them, movers who carry
objects around or walk, a camera that reads markers, and a robot with navigate, scan, pick and
place skills; everything is configured by the scenario, whatever its domain.

Time moves only through `advance`. Everything that happens inside an interval (a mover taking an
object, a skill ending) happens at its exact time; at equal times mover events come first, so a
pick ending at the moment a mover takes the object fails. Results and feedback are queued for
`poll` and also returned by `advance`.

Goals run one at a time. A navigation can be suspended, the robot stopping where it is; other
goals may then run, and `resume` replans from wherever the robot is to the original goal.

One seed drives everything, through independent streams for movers, sensing noise, duration
jitter and injected faults (`activeobs.sim.streams`), so the same seed and the same goals give
the same event log.
"""

from __future__ import annotations

import math
from typing import Any

import msgspec

from activeobs.robot.skills import (
    FailureKind,
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    ScanGoal,
    ScanReport,
    SkillError,
    SkillEvent,
    SkillFeedback,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario.schema import Scenario
from activeobs.sim.body import RobotBody
from activeobs.sim.event_log import EventLog
from activeobs.sim.execution import GoalRecord, Run
from activeobs.sim.ground_truth import GroundTruth
from activeobs.sim.movers import MoverSchedule
from activeobs.sim.objects import ObjectLedger
from activeobs.sim.sensing import MarkerSensor
from activeobs.sim.streams import RandomStreams
from activeobs.world.floorplan import FloorPlan
from activeobs.world.motion import MotionModel
from activeobs.world.paths import NoPathError, PathPlanner
from activeobs.world.pose import Pose2D, heading
from activeobs.world.visibility import CameraModel

AT_PLACE_TOLERANCE_M = 0.25


def _pose_record(pose: Pose2D) -> list[float]:
    return [pose.x_m, pose.y_m, pose.yaw_rad]


class WorldSim:
    """Implements `activeobs.robot.skills.RobotSkills` for a scenario, in virtual time."""

    def __init__(self, scenario: Scenario) -> None:
        self._scenario = scenario
        self._destinations, self._mover_places = _task_places(scenario)
        self._floorplan = FloorPlan.from_scenario(scenario)
        self._planner = PathPlanner(self._floorplan, scenario.robot.radius_m)
        self._motion = MotionModel.from_scenario(scenario.robot)
        self._camera = CameraModel.from_scenario(scenario.camera)
        self.reset()

    # -- run control --------------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> None:
        """Start a new run at t = 0 (seed None: the scenario's seed)."""
        scenario = self._scenario
        self._seed = scenario.seed if seed is None else seed
        streams = RandomStreams.from_seed(self._seed)
        self._now_s = 0.0
        self._ledger = ObjectLedger(
            self._floorplan, scenario.objects, scenario.robot.carry_capacity
        )
        self._delivered: set[str] = set()  # objects the robot put on their destination
        self._body = RobotBody(self._floorplan.start_pose)
        self._movers = MoverSchedule(
            scenario.movers, self._mover_places.__getitem__, streams.movers, self._is_spared
        )
        self._sensor = MarkerSensor(
            self._floorplan,
            self._camera,
            scenario.camera.miss_probability,
            scenario.camera.false_positive_rate,
            streams.sensing,
        )
        self._duration_rng = streams.durations
        self._fault_rng = streams.faults
        self._goals: dict[str, GoalRecord] = {}
        self._active: GoalRecord | None = None
        self._goal_count = 0
        self._outbox: list[SkillEvent] = []
        self._since_advance: list[SkillEvent] = []
        self._log = EventLog()
        self._log.append(
            "reset",
            0.0,
            seed=self._seed,
            scenario=scenario.name,
            pose=_pose_record(self._body.pose),
            objects=self._ledger.snapshot(),
        )
        self.advance(0.0)  # mover events at t = 0 happen before the run

    @property
    def now_s(self) -> float:
        return self._now_s

    @property
    def seed(self) -> int:
        return self._seed

    @property
    def scenario(self) -> Scenario:
        return self._scenario

    @property
    def floorplan(self) -> FloorPlan:
        """The static map (no object positions): fine to share with agents."""
        return self._floorplan

    @property
    def planner(self) -> PathPlanner:
        return self._planner

    @property
    def ground_truth(self) -> GroundTruth:
        """The true state of the run, for evaluation only; valid until the next reset."""
        return GroundTruth(self._ledger, self._body)

    def next_event_s(self) -> float | None:
        """Time of the next mover event or skill completion, if any."""
        times = [t for t in (self._movers.next_time_s(), self._active_end_s()) if t is not None]
        return min(times) if times else None

    def step(self, dt_s: float) -> list[SkillEvent]:
        return self.advance(self._now_s + dt_s)

    def advance(self, until_s: float) -> list[SkillEvent]:
        """Run to `until_s`; return every event emitted since the previous `advance`.

        That includes results emitted by `send_goal` or `cancel` in between, then the events of
        this interval in time order, then one feedback for the goal still active at `until_s`.
        """
        if not until_s >= self._now_s:
            raise ValueError(f"virtual time cannot go back: {until_s} < {self._now_s}")
        while True:
            mover_s = self._movers.next_time_s()
            goal_s = self._active_end_s()
            times = [t for t in (mover_s, goal_s) if t is not None]
            if not times or min(times) > until_s:
                break
            t_s = min(times)
            self._move_to(t_s)
            if mover_s == t_s:
                self._log.add(self._movers.fire(self._ledger))
            elif self._active is not None:
                self._complete(self._active)
        self._move_to(until_s)
        if self._active is not None:
            goal = self._active
            self._emit(
                SkillFeedback(
                    goal.goal_id,
                    until_s,
                    self._body.pose,
                    until_s - goal.started_s,
                    goal.distance_m + self._body.partial_m,
                )
            )
        events, self._since_advance = self._since_advance, []
        return events

    # -- RobotSkills --------------------------------------------------------------------------

    def send_goal(self, goal: SkillGoal) -> str:
        if self._active is not None:
            raise SkillError(f"goal {self._active.goal_id} is active; one goal at a time")
        self._validate(goal)
        self._goal_count += 1
        record = GoalRecord(f"g{self._goal_count}", goal, SkillState.ACTIVE, self._now_s)
        self._goals[record.goal_id] = record
        self._active = record
        self._log.append(
            "goal_start", self._now_s, goal_id=record.goal_id, goal=msgspec.to_builtins(goal)
        )
        self._start(record)
        return record.goal_id

    def cancel(self, goal_id: str) -> None:
        record = self._goal(goal_id)
        if record.state.is_terminal:
            raise SkillError(f"goal {goal_id} already ended: {record.state}")
        self._finish(record, SkillState.CANCELED, "canceled")

    def suspend(self, goal_id: str) -> None:
        record = self._goal(goal_id)
        if not isinstance(record.goal, NavigateGoal):
            raise SkillError(f"only navigation can be suspended; {goal_id} is {record.goal}")
        if record.state is not SkillState.ACTIVE:
            raise SkillError(f"goal {goal_id} is {record.state}, not active")
        self._stop_motion(record)
        record.run = None
        record.state = SkillState.SUSPENDED
        self._active = None
        self._log.append(
            "goal_suspend",
            self._now_s,
            goal_id=goal_id,
            pose=_pose_record(self._body.pose),
            distance_m=record.distance_m,
        )

    def resume(self, goal_id: str) -> None:
        record = self._goal(goal_id)
        if record.state is not SkillState.SUSPENDED:
            raise SkillError(f"goal {goal_id} is {record.state}, not suspended")
        if self._active is not None:
            raise SkillError(f"goal {self._active.goal_id} is active; one goal at a time")
        record.state = SkillState.ACTIVE
        self._active = record
        self._log.append(
            "goal_resume", self._now_s, goal_id=goal_id, pose=_pose_record(self._body.pose)
        )
        self._begin_navigation(record)

    def state(self, goal_id: str) -> SkillState:
        return self._goal(goal_id).state

    def poll(self) -> list[SkillEvent]:
        events, self._outbox = self._outbox, []
        return events

    def pose(self) -> Pose2D:
        return self._body.pose

    # -- event log ----------------------------------------------------------------------------

    def event_log(self) -> list[dict[str, Any]]:
        return self._log.records()

    def event_log_jsonl(self) -> str:
        return self._log.to_jsonl()

    # -- goals --------------------------------------------------------------------------------

    def _goal(self, goal_id: str) -> GoalRecord:
        try:
            return self._goals[goal_id]
        except KeyError:
            raise SkillError(f"unknown goal id {goal_id!r}") from None

    def _validate(self, goal: SkillGoal) -> None:
        places = self._floorplan.places
        named: list[str] = []
        if isinstance(goal, NavigateGoal):
            if (goal.place is None) == (goal.pose is None):
                raise SkillError("a NavigateGoal needs exactly one of place and pose")
            named = [goal.place] if goal.place is not None else []
        elif isinstance(goal, ScanGoal):
            named = [goal.place] if goal.place is not None else []
        elif isinstance(goal, PickGoal):
            if goal.object not in self._ledger.marker_ids:
                raise SkillError(f"unknown object {goal.object!r}")
            named = [goal.place]
        else:
            for who in (goal.object, goal.recipient):
                if who is not None and who not in self._ledger.marker_ids:
                    raise SkillError(f"unknown object or person {who!r}")
            named = [goal.place]
        for name in named:
            if name not in places:
                raise SkillError(f"unknown place {name!r} (known: {', '.join(places)})")

    def _start(self, record: GoalRecord) -> None:
        goal = record.goal
        if isinstance(goal, NavigateGoal):
            if goal.place is not None:
                record.target = self._floorplan.place(goal.place).access_pose
            else:
                record.target = goal.pose
            self._begin_navigation(record)
        elif isinstance(goal, ScanGoal):
            turn = None
            if goal.place is not None:
                look_at = self._floorplan.place(goal.place).look_at_xy
                turn = self._motion.turn(self._body.pose, heading(self._body.pose.xy(), look_at))
            primitives = () if turn is None else (turn,)
            record.run = Run(self._now_s, primitives, self._jitter(goal.nominal_s))
        elif isinstance(goal, PickGoal):
            problem = self._not_at(goal.place)
            failure = FailureKind.NOT_AT_PLACE
            if problem is None and self._ledger.full_handed:
                problem = f"already carrying {', '.join(self._ledger.held)}"
                failure = FailureKind.INVALID
            if problem is not None:
                self._finish(record, SkillState.FAILED, problem, failure=failure)
                return
            record.object_found = self._ledger.place_of(goal.object) == goal.place
            absent_s = self._scenario.simulation.absent_attempt_s
            nominal_s = goal.nominal_s if record.object_found else absent_s
            record.run = Run(self._now_s, (), self._jitter(nominal_s))
        else:
            problem = self._not_at(goal.place)
            failure = FailureKind.NOT_AT_PLACE
            if problem is None and self._ledger.which_held(goal.object) is None:
                problem = f"not carrying {goal.object or 'exactly one object'}"
                failure = FailureKind.INVALID
            if problem is not None:
                self._finish(record, SkillState.FAILED, problem, failure=failure)
                return
            record.run = Run(self._now_s, (), self._jitter(goal.nominal_s))

    def _begin_navigation(self, record: GoalRecord) -> None:
        target = record.target
        assert target is not None, "a navigation goal always has a target"
        try:
            path = self._planner.plan(self._body.pose.xy(), target.xy())
        except NoPathError as exc:
            self._finish(record, SkillState.FAILED, exc.reason, failure=FailureKind.UNREACHABLE)
            return
        primitives = self._motion.primitives(self._body.pose, path, target.yaw_rad)
        record.run = Run(self._now_s, primitives, 0.0)
        record.abort_at_s = None
        # A robot already there has no way to abort along: no fault, and no draw for one.
        moves = record.run.end_s > self._now_s
        if moves and self._fault(self._scenario.faults.navigation_abort):
            # Somewhere along the way, never at the very start or end.
            fraction = 0.1 + 0.8 * float(self._fault_rng.random())
            record.abort_at_s = self._now_s + fraction * (record.run.end_s - self._now_s)

    def _complete(self, record: GoalRecord) -> None:
        """The active goal's run has just ended (now == its end time)."""
        goal = record.goal
        if isinstance(goal, NavigateGoal):
            if record.abort_at_s is not None:
                self._finish(
                    record, SkillState.FAILED, "navigation aborted", failure=FailureKind.FAULT
                )
            else:
                self._finish(record, SkillState.SUCCEEDED, "arrived")
        elif isinstance(goal, ScanGoal):
            outcome = self._sensor.scan(self._body.pose, self._now_s, self._ledger)
            self._log.append(
                "scan",
                self._now_s,
                goal_id=record.goal_id,
                pose=_pose_record(outcome.report.pose),
                sightings=msgspec.to_builtins(outcome.report.sightings),
                places_covered=list(outcome.report.places_covered),
                missed=msgspec.to_builtins(outcome.missed),
                spurious=msgspec.to_builtins(outcome.spurious),
            )
            self._finish(record, SkillState.SUCCEEDED, "scanned", outcome.report)
        elif isinstance(goal, PickGoal):
            self._complete_pick(record, goal)
        elif goal.recipient is not None:
            self._complete_hand_over(record, goal, goal.recipient)
        else:
            self._complete_place(record, goal)

    def _complete_pick(self, record: GoalRecord, goal: PickGoal) -> None:
        if not record.object_found:
            reason = f"{goal.object} is not at {goal.place}"
            self._finish(record, SkillState.FAILED, reason, failure=FailureKind.ABSENT)
        elif self._ledger.place_of(goal.object) != goal.place:
            reason = f"{goal.object} was taken from {goal.place} during the pick"
            self._finish(record, SkillState.FAILED, reason, failure=FailureKind.ABSENT)
        elif self._fault(self._scenario.faults.grasp_failure):
            self._finish(record, SkillState.FAILED, "grasp failed", failure=FailureKind.FAULT)
        else:
            slot = self._ledger.slot_of(goal.object)
            self._ledger.pick(goal.object)
            self._log.append(
                "object_picked", self._now_s, object=goal.object, place=goal.place, slot=slot
            )
            self._finish(record, SkillState.SUCCEEDED, f"holding {goal.object}")

    def _complete_place(self, record: GoalRecord, goal: PlaceGoal) -> None:
        slot = self._ledger.free_slot(goal.place)
        if slot is None:
            reason = f"{goal.place} has no free slot"
            self._finish(record, SkillState.FAILED, reason, failure=FailureKind.FULL)
            return
        if self._fault(self._scenario.faults.place_failure):
            self._finish(record, SkillState.FAILED, "place failed", failure=FailureKind.FAULT)
            return
        obj = self._ledger.which_held(goal.object)
        assert obj is not None, "checked when the place started"
        self._ledger.put(obj, goal.place)
        if goal.place in self._destinations.get(obj, ()):
            self._delivered.add(obj)
        self._log.append("object_placed", self._now_s, object=obj, place=goal.place, slot=slot)
        self._finish(record, SkillState.SUCCEEDED, f"placed {obj} at {goal.place}")

    def _complete_hand_over(self, record: GoalRecord, goal: PlaceGoal, recipient: str) -> None:
        if self._ledger.place_of(recipient) != goal.place:
            reason = f"{recipient} is not at {goal.place}"
            self._finish(record, SkillState.FAILED, reason, failure=FailureKind.ABSENT)
            return
        if self._fault(self._scenario.faults.place_failure):
            self._finish(record, SkillState.FAILED, "hand-over failed", failure=FailureKind.FAULT)
            return
        obj = self._ledger.which_held(goal.object)
        assert obj is not None, "checked when the hand-over started"
        self._ledger.hand_over(obj, recipient)
        self._log.append("object_handed", self._now_s, object=obj, to=recipient, place=goal.place)
        self._finish(record, SkillState.SUCCEEDED, f"handed {obj} to {recipient}")

    def _finish(
        self,
        record: GoalRecord,
        state: SkillState,
        reason: str,
        scan: ScanReport | None = None,
        *,
        failure: FailureKind | None = None,
    ) -> None:
        if record.run is not None:
            self._stop_motion(record)
            record.run = None
        record.state = state
        if self._active is record:
            self._active = None
        elapsed_s = self._now_s - record.started_s
        pose = self._body.pose
        self._emit(
            SkillResult(
                record.goal_id,
                self._now_s,
                state,
                reason,
                pose,
                elapsed_s,
                record.distance_m,
                scan,
                failure,
            )
        )
        self._log.append(
            "goal_end",
            self._now_s,
            goal_id=record.goal_id,
            state=str(state),
            reason=reason,
            pose=_pose_record(pose),
            elapsed_s=elapsed_s,
            distance_m=record.distance_m,
        )

    # -- time and motion ----------------------------------------------------------------------

    def _active_end_s(self) -> float | None:
        if self._active is None or self._active.run is None:
            return None
        if self._active.abort_at_s is not None:
            return min(self._active.abort_at_s, self._active.run.end_s)
        return self._active.run.end_s

    def robot_busy(self) -> bool:
        """A goal is running (a suspended navigation alone is not)."""
        return self._active is not None

    def _fault(self, rate: float) -> bool:
        """Whether an injected fault happens now; no draw when faults are off."""
        return rate > 0.0 and float(self._fault_rng.random()) < rate

    def _is_spared(self, obj: str) -> bool:
        """Movers leave a delivered object alone, if the scenario says so."""
        return self._scenario.movers.spare_delivered and obj in self._delivered

    def _move_to(self, t_s: float) -> None:
        """Bring the robot to time `t_s` along the active goal's motion."""
        record, body = self._active, self._body
        if record is not None and record.run is not None:
            run = record.run
            while run.done < len(run.primitives) and run.ends_s[run.done] <= t_s:
                primitive = run.primitives[run.done]
                body.pose, body.t_s, body.partial_m = primitive.end, run.ends_s[run.done], 0.0
                body.committed_m += primitive.distance_m
                record.distance_m += primitive.distance_m
                if not primitive.is_turn:
                    body.mark()
                run.done += 1
            if run.done < len(run.primitives):
                primitive = run.primitives[run.done]
                elapsed_s = t_s - run.starts_s[run.done]
                body.pose = primitive.pose_at(elapsed_s)
                body.partial_m = primitive.distance_at(elapsed_s)
        body.t_s = t_s
        self._now_s = t_s

    def _stop_motion(self, record: GoalRecord) -> None:
        """Commit the motion in progress: the robot stays where it is now."""
        body = self._body
        body.committed_m += body.partial_m
        record.distance_m += body.partial_m
        body.partial_m = 0.0
        body.mark()

    def _jitter(self, nominal_s: float) -> float:
        j = self._scenario.simulation.jitter_fraction
        if j == 0.0:
            return nominal_s  # no jitter, no draw
        return nominal_s * (1.0 - j + 2.0 * j * float(self._duration_rng.random()))

    def _not_at(self, place: str) -> str | None:
        """Why the robot is not at `place` (too far from its access pose), or None."""
        access = self._floorplan.place(place).access_pose
        distance_m = math.dist(self._body.pose.xy(), access.xy())
        if distance_m <= AT_PLACE_TOLERANCE_M:
            return None
        return (
            f"not at place {place}: {distance_m:.2f} m from its access pose "
            f"(tolerance {AT_PLACE_TOLERANCE_M} m)"
        )

    def _emit(self, event: SkillEvent) -> None:
        self._outbox.append(event)
        self._since_advance.append(event)


def _task_places(
    scenario: Scenario,
) -> tuple[dict[str, tuple[str, ...]], dict[str, tuple[str, ...]]]:
    """Where the tasks take each object (a goal naming one object and one place), and where
    movers may put each object: places of the types objects of its type start at."""
    places = set(scenario.place_names())
    objects = {o.name: o for o in scenario.objects}
    destinations: dict[str, tuple[str, ...]] = {}
    for text in scenario.tasks:
        args = [a.strip() for a in text[text.index("(") + 1 : text.rindex(")")].split(",")]
        named_objects = [a for a in args if a in objects]
        named_places = [a for a in args if a in places]
        if len(named_objects) == 1 and named_places:
            destinations[named_objects[0]] = tuple(named_places)
    place_type = {p.name: p.type for p in scenario.world.places}
    start_types: dict[str, set[str]] = {}
    for obj in scenario.objects:
        start_types.setdefault(obj.type, set()).add(place_type[obj.at])
    movable = {
        name: tuple(p for p in scenario.place_names() if place_type[p] in start_types[obj.type])
        for name, obj in objects.items()
    }
    return destinations, movable
