"""`check_backend`: a simulator backend keeps the contract the runtime and the agents rely on.

Each check starts from `reset(seed)` and drives the backend through `RobotSkills` and
`SimBackend` only, reading results from `poll()` as the robot bridge does. The checks, each a
line of the `ContractError` when it fails:

- reset: time is 0, nothing runs, `poll()` holds nothing of an earlier run, the robot is at the
  floor plan's start pose and holds nothing, and the ground truth knows every scenario object,
  each on a place of the scenario or held;
- reproducible: a fixed script of goals (go to an object's place, scan, pick it, take it to
  another place and put it down, then wait) gives the same event log, byte for byte, and the
  same results, when run twice after `reset(seed)` on one backend and once on a second backend
  from the same factory;
- time: `step(dt)` and `advance(t)` move time to where they say, `advance` to an earlier time
  does not move it back, `next_event_s()` is never in the past, events come in time order and
  none from the future;
- one goal at a time: a second goal while one is active is refused with `SkillError`, and so is
  suspending anything but a navigation;
- suspend and resume: a navigation suspended mid-way stops the robot where it is (it stays put
  while other goals run), and once resumed arrives at its place, with exactly one result;
- cancel: an active or a suspended navigation canceled ends CANCELED with one result, the robot
  stays where it stopped, and the backend takes a new goal;
- ground truth: after every result, the robot's pose is the ground truth's and the result's, a
  navigation that succeeded ends at its place's access pose, a successful pick holds the object
  and a successful place puts it where it says, and odometry never decreases.

The script reads the scenario (and its injected faults) as given; the suspend, resume and cancel
checks switch its faults off, so that a navigation that aborts on purpose is not a failure.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from typing import NamedTuple

import msgspec

from activeobs.core.errors import ActiveObsError, ContractError, ContractProblem
from activeobs.plugins.report import Report
from activeobs.robot.skills import (
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    ScanGoal,
    SkillError,
    SkillEvent,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario.schema import Faults, Scenario
from activeobs.sim.backend import SimBackend
from activeobs.world.pose import Pose2D

BackendFactory = Callable[[Scenario], SimBackend]

ARRIVAL_TOLERANCE_M = 0.25  # how far from its access pose a robot that arrived may stand
POSE_TOLERANCE_M = 1e-6
TICK_S = 1.0  # the longest step taken between events
MAX_GOAL_S = 3600.0  # virtual time a goal of the script may take
SCAN_S = 2.0
HANDLE_S = 3.0  # nominal time of the script's pick and place
WAIT_S = 30.0  # the script's last wait (movers, feedback)


def check_backend(
    factory: BackendFactory | str,
    scenario: Scenario,
    *,
    seed: int | None = None,
    name: str | None = None,
) -> None:
    """Check that the backends `factory` builds keep the simulator contract on `scenario`;
    raise `ContractError` listing every broken item, warn (`ContractWarning`) for what is legal
    but suspicious.

    `factory`: `Scenario -> SimBackend` (a class such as `WorldSim`), or the name of a
    registered simulator. `seed`: the seed of every reset (default: the scenario's). `name`:
    what messages call the backend (default: the simulator's name or the factory's)."""
    if isinstance(factory, str):
        from activeobs.sim.registry import DEFAULT_REGISTRY

        label = name or f"simulator {factory!r}"
        try:
            build: BackendFactory = DEFAULT_REGISTRY.get(factory)
        except ActiveObsError as exc:
            raise ContractError(label, [ContractProblem("registry", str(exc))]) from None
    else:
        build = factory
        label = name or f"simulator {getattr(factory, '__qualname__', repr(factory))}"
    run_seed = scenario.seed if seed is None else seed
    report = Report(label)
    quiet = scenario.model_copy(update={"faults": Faults()})
    backend = _make(build, scenario, report)
    calm = _make(build, quiet, report)
    report.raise_if_any()
    assert backend is not None and calm is not None
    with report.guard("reset", f"reset(seed={run_seed})"):
        _check_reset(backend, scenario, run_seed, report)
    with report.guard("reproducible", "the script of goals"):
        _check_reproducible(backend, build, scenario, run_seed, report)
    with report.guard("time", "stepping time"):
        _check_time(backend, run_seed, report)
    with report.guard("suspend", "suspending and resuming a navigation"):
        _check_suspend(calm, run_seed, report)
    with report.guard("cancel", "canceling a navigation"):
        _check_cancel(calm, run_seed, report)
    report.raise_if_any()


def _make(build: BackendFactory, scenario: Scenario, report: Report) -> SimBackend | None:
    try:
        return build(scenario)
    except Exception as exc:
        report.problem(
            "factory",
            f"expected a backend for scenario {scenario.name!r}; it raised "
            f"{type(exc).__name__}: {exc}",
        )
        return None


# -- driving ----------------------------------------------------------------------------------


class _Driver:
    """Runs goals to their results through `poll()`, checking time and ground truth as it goes."""

    def __init__(self, backend: SimBackend, report: Report, item: str) -> None:
        self.backend = backend
        self.report = report
        self.item = item
        self.events: list[SkillEvent] = []
        self._goals: dict[str, SkillGoal] = {}
        self._disordered = False
        self._past = False
        self._last_t_s = backend.now_s
        self._odometry_m = backend.ground_truth.odometry_m()

    def poll(self) -> list[SkillEvent]:
        now = self.backend.now_s
        events = self.backend.poll()
        for event in events:
            out_of_order = event.t_s < self._last_t_s - 1e-9 or event.t_s > now + 1e-9
            if out_of_order and not self._disordered:
                self._disordered = True  # once is enough to say so
                self.report.problem(
                    f"{self.item}: poll",
                    f"expected events in time order and none after now ({now} s); got one at "
                    f"{event.t_s} s after one at {self._last_t_s} s",
                )
            self._last_t_s = max(self._last_t_s, event.t_s)
        self.events += events
        return events

    def advance_by(self, dt_s: float) -> None:
        self.backend.advance(self.backend.now_s + dt_s)
        self.poll()

    def send(self, goal: SkillGoal) -> str:
        goal_id = self.backend.send_goal(goal)
        self._goals[goal_id] = goal
        self.poll()
        return goal_id

    def describe(self, goal_id: str) -> str:
        goal = self._goals.get(goal_id)
        if goal is None:
            return goal_id
        fields = ", ".join(f"{k}={v!r}" for k, v in msgspec.structs.asdict(goal).items() if v)
        return f"{goal_id} {type(goal).__name__}({fields})"

    def result_of(self, goal_id: str) -> list[SkillResult]:
        return [e for e in self.events if isinstance(e, SkillResult) and e.goal_id == goal_id]

    def finish(self, goal_id: str) -> SkillResult | None:
        """Advance until `goal_id` has a result: to each next event, at most `TICK_S` on."""
        backend = self.backend
        deadline_s = backend.now_s + MAX_GOAL_S
        stuck = 0
        while not self.result_of(goal_id):
            now = backend.now_s
            if now >= deadline_s:
                self.report.problem(
                    f"{self.item}: {self.describe(goal_id)}",
                    f"expected a result within {MAX_GOAL_S:.0f} s of virtual time",
                )
                return None
            target = now + TICK_S
            upcoming = backend.next_event_s()
            if upcoming is not None:
                if upcoming < now - 1e-9 and not self._past:
                    self._past = True  # once is enough to say so
                    self.report.problem(
                        f"{self.item}: next_event_s",
                        f"expected no event in the past; at {now} s it says {upcoming} s",
                    )
                elif upcoming < target and stuck < 3:
                    target = max(upcoming, now)
            stuck = stuck + 1 if target <= now else 0
            backend.advance(target)
            self.poll()
        result = self.result_of(goal_id)[0]
        self.check_truth(result)
        return result

    def run(self, goal: SkillGoal) -> SkillResult | None:
        return self.finish(self.send(goal))

    def check_truth(self, result: SkillResult) -> None:
        """The ground truth agrees with a result that has just come."""
        backend = self.backend
        item = f"{self.item}: ground_truth after {self.describe(result.goal_id)}"
        truth = backend.ground_truth
        pose, true_pose = backend.pose(), truth.robot_pose()
        if not _same_place(pose, true_pose, POSE_TOLERANCE_M):
            self.report.problem(
                item, f"expected pose() {_at(pose)} to be the true pose {_at(true_pose)}"
            )
        odometry_m = truth.odometry_m()
        if odometry_m < self._odometry_m - 1e-9:
            self.report.problem(
                item, f"expected odometry never to decrease; {self._odometry_m} -> {odometry_m}"
            )
        self._odometry_m = odometry_m
        if result.state is not SkillState.SUCCEEDED:
            return
        goal = self._goals.get(result.goal_id)
        places = truth.object_places()
        if isinstance(goal, NavigateGoal) and goal.place is not None:
            access = backend.floorplan.place(goal.place).access_pose
            if not _same_place(true_pose, access, ARRIVAL_TOLERANCE_M):
                self.report.problem(
                    item,
                    f"expected the robot at {goal.place}'s access pose {_at(access)} once "
                    f"arrived; it is at {_at(true_pose)}",
                )
        elif isinstance(goal, PickGoal):
            if goal.object not in truth.held() or places.get(goal.object) is not None:
                self.report.problem(
                    item,
                    f"expected {goal.object} held after a pick; held: {truth.held()}, its "
                    f"place: {places.get(goal.object)}",
                )
        elif (
            isinstance(goal, PlaceGoal)
            and goal.recipient is None
            and goal.object is not None
            and (places.get(goal.object) != goal.place or goal.object in truth.held())
        ):
            self.report.problem(
                item,
                f"expected {goal.object} on {goal.place} after placing it; its place: "
                f"{places.get(goal.object)}, held: {truth.held()}",
            )


def _at(pose: Pose2D) -> str:
    return f"({pose.x_m:.3f}, {pose.y_m:.3f})"


def _same_place(a: Pose2D, b: Pose2D, tolerance_m: float) -> bool:
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m) <= tolerance_m


def _driver(backend: SimBackend, seed: int, report: Report, item: str) -> _Driver:
    backend.reset(seed)
    return _Driver(backend, report, item)


# -- reset ------------------------------------------------------------------------------------


def _check_reset(backend: SimBackend, scenario: Scenario, seed: int, report: Report) -> None:
    item = f"reset(seed={seed})"
    # Leave something behind first: a goal under way and its feedback not polled.
    backend.reset(seed)
    place = sorted(backend.floorplan.places)[0]
    backend.send_goal(NavigateGoal(place=place))
    backend.step(TICK_S)
    backend.reset(seed)
    if backend.now_s != 0.0:
        report.problem(item, f"expected time 0.0, got {backend.now_s}")
    if backend.robot_busy():
        report.problem(item, "expected no goal running (the earlier run's ended with it)")
    leftover = backend.poll()
    if leftover:
        report.problem(item, f"expected poll() empty after a reset, got {len(leftover)} event(s)")
    start = backend.floorplan.start_pose
    if not _same_place(backend.pose(), start, POSE_TOLERANCE_M):
        report.problem(
            item, f"expected the robot at the start pose {_at(start)}, got {_at(backend.pose())}"
        )
    truth = backend.ground_truth
    if truth.held():
        report.problem(item, f"expected the robot to hold nothing, got {truth.held()}")
    if truth.odometry_m() != 0.0:
        report.problem(item, f"expected odometry 0.0, got {truth.odometry_m()}")
    places = truth.object_places()
    names = {o.name for o in scenario.objects}
    if set(places) != names:
        report.problem(
            f"{item}: ground_truth.object_places",
            f"expected every scenario object ({len(names)}), got "
            f"{len(places)}: missing {sorted(names - set(places))}, extra "
            f"{sorted(set(places) - names)}",
        )
    known = set(backend.floorplan.places)
    wrong = {o: p for o, p in places.items() if p is not None and p not in known}
    if wrong:
        report.problem(
            f"{item}: ground_truth.object_places",
            f"expected places of the scenario, got {wrong}",
        )


# -- reproducibility --------------------------------------------------------------------------


class _Episode(NamedTuple):
    log: str
    results: tuple[bytes, ...]


def _script(backend: SimBackend, seed: int, report: Report, item: str) -> _Episode:
    """The fixed script: go to an object's place, scan, pick it, carry it to another place,
    put it down, wait."""
    drive = _driver(backend, seed, report, item)
    places = sorted(backend.floorplan.places)
    lying = sorted((o, p) for o, p in backend.ground_truth.object_places().items() if p)
    results: list[SkillResult | None] = []
    if lying:
        obj, at = lying[0]
        other = next((p for p in places if p != at), at)
        goals: list[SkillGoal] = [
            NavigateGoal(place=at),
            ScanGoal(at, SCAN_S),
            PickGoal(obj, at, HANDLE_S),
            NavigateGoal(place=other),
            PlaceGoal(other, obj, None, HANDLE_S),
        ]
    else:
        goals = [NavigateGoal(place=places[0]), ScanGoal(places[0], SCAN_S)]
    for goal in goals:
        results.append(drive.run(goal))
    drive.advance_by(WAIT_S)
    encoded = tuple(msgspec.json.encode(r) for r in results)
    return _Episode(backend.event_log_jsonl(), encoded)


def _first_difference(a: str, b: str) -> str:
    lines_a, lines_b = a.splitlines(), b.splitlines()
    for index, (x, y) in enumerate(zip(lines_a, lines_b, strict=False)):
        if x != y:
            return f"line {index + 1} differs:\n      {x}\n    vs {y}"
    return f"one has {len(lines_a)} lines, the other {len(lines_b)}"


def _check_reproducible(
    backend: SimBackend, build: BackendFactory, scenario: Scenario, seed: int, report: Report
) -> None:
    first = _script(backend, seed, report, "script")
    if not first.log:
        report.warn("event_log_jsonl", "the event log is empty: nothing shows a run reproduces")
    again = _script(backend, seed, report, "script again")
    other = _make(build, scenario, report)
    runs = [("reset(seed) twice on one backend", again)]
    if other is not None:
        runs.append(("two backends from the factory", _script(other, seed, report, "script")))
    for what, run in runs:
        if run.log != first.log:
            report.problem(
                "event_log_jsonl",
                f"expected the same log, byte for byte, from {what} with seed {seed}; "
                f"{_first_difference(first.log, run.log)}",
            )
        elif run.results != first.results:
            report.problem("poll", f"expected the same results from {what} with seed {seed}")


# -- time -------------------------------------------------------------------------------------


def _check_time(backend: SimBackend, seed: int, report: Report) -> None:
    drive = _driver(backend, seed, report, "time")
    backend.step(0.5)
    if not math.isclose(backend.now_s, 0.5, abs_tol=1e-9):
        report.problem("step", f"expected step(0.5) from 0 to reach 0.5 s, got {backend.now_s}")
    backend.advance(2.0)
    if not math.isclose(backend.now_s, 2.0, abs_tol=1e-9):
        report.problem("advance", f"expected advance(2.0) to reach 2.0 s, got {backend.now_s}")
    with contextlib.suppress(ValueError, ActiveObsError):  # refusing is fine; going back is not
        backend.advance(1.0)
    if backend.now_s < 2.0:
        report.problem(
            "advance",
            f"expected time never to go back; advance(1.0) at 2.0 s set it to {backend.now_s}",
        )
    drive.poll()
    upcoming = backend.next_event_s()
    if upcoming is not None and upcoming < backend.now_s - 1e-9:
        report.problem(
            "next_event_s", f"expected none in the past, got {upcoming} s at {backend.now_s} s"
        )
    far = _farthest_place(backend)
    goal_id = drive.send(NavigateGoal(place=far))
    if backend.next_event_s() is None:
        report.warn(
            "next_event_s",
            "None while a navigation runs: the runtime then advances "
            "tick by tick and results come late",
        )
    drive.finish(goal_id)


# -- one goal at a time, suspend and resume -----------------------------------------------------


def _farthest_place(backend: SimBackend) -> str:
    start = backend.floorplan.start_pose
    places = backend.floorplan.places
    return max(sorted(places), key=lambda p: start.distance_to(places[p].access_pose))


def _under_way(drive: _Driver, goal_id: str) -> bool:
    """Advance until the robot has left its pose: True once moving, False if it ended first."""
    backend = drive.backend
    start = backend.pose()
    for _ in range(200):
        drive.advance_by(0.5)
        if drive.result_of(goal_id):
            return False
        if backend.now_s >= 1.0 and not _same_place(backend.pose(), start, 0.05):
            return True
    return False


def _check_suspend(backend: SimBackend, seed: int, report: Report) -> None:
    drive = _driver(backend, seed, report, "suspend")
    far = _farthest_place(backend)
    goal_id = drive.send(NavigateGoal(place=far))
    if backend.state(goal_id) is not SkillState.ACTIVE or not backend.robot_busy():
        report.problem("send_goal", "expected a goal ACTIVE and the robot busy once sent")
    if not _under_way(drive, goal_id):
        report.warn("suspend", f"the navigation to {far} ended before it could be suspended")
        return
    try:
        drive.send(ScanGoal(None, SCAN_S))
    except SkillError:
        pass
    else:
        report.problem("send_goal", "expected SkillError for a second goal (one goal at a time)")
        return
    backend.suspend(goal_id)
    if backend.state(goal_id) is not SkillState.SUSPENDED:
        report.problem("suspend", f"expected the goal SUSPENDED, got {backend.state(goal_id)}")
    if backend.robot_busy():
        report.problem("suspend", "expected the robot not busy while its navigation is suspended")
    stopped, odometry_m = backend.pose(), backend.ground_truth.odometry_m()
    drive.advance_by(5.0)
    if not _same_place(backend.pose(), stopped, POSE_TOLERANCE_M):
        report.problem(
            "suspend", f"expected the robot to stay at {_at(stopped)}, got {_at(backend.pose())}"
        )
    if backend.ground_truth.odometry_m() != odometry_m:
        report.problem("suspend", "expected no odometry while suspended")
    if drive.result_of(goal_id):
        report.problem("suspend", "expected no result for a suspended navigation")
    # Another goal while suspended, as an observation does.
    scan_id = drive.send(ScanGoal(None, SCAN_S))
    try:
        backend.suspend(scan_id)
    except SkillError:
        pass
    else:
        report.problem("suspend", "expected SkillError when suspending a scan (only navigation)")
    scan = drive.finish(scan_id)
    if scan is None or scan.state is not SkillState.SUCCEEDED:
        report.problem(
            "send_goal",
            f"expected a scan to succeed while a navigation is suspended, got "
            f"{None if scan is None else scan.state}",
        )
    resumed_s = backend.now_s
    backend.resume(goal_id)
    if backend.state(goal_id) is not SkillState.ACTIVE:
        report.problem("resume", f"expected the goal ACTIVE, got {backend.state(goal_id)}")
        return
    result = drive.finish(goal_id)
    if result is None:
        return
    if result.state is not SkillState.SUCCEEDED:
        report.problem(
            "resume",
            f"expected the resumed navigation to arrive, got {result.state}: {result.reason}",
        )
    elif result.t_s < resumed_s:
        report.problem("resume", f"expected its result after the resume, got {result.t_s} s")
    access = backend.floorplan.place(far).access_pose
    if not _same_place(result.pose, access, ARRIVAL_TOLERANCE_M):
        report.problem(
            "resume", f"expected to arrive at {far} ({_at(access)}), got {_at(result.pose)}"
        )
    drive.advance_by(5.0)
    if len(drive.result_of(goal_id)) != 1:
        report.problem("resume", f"expected one result, got {len(drive.result_of(goal_id))}")


def _check_cancel(backend: SimBackend, seed: int, report: Report) -> None:
    drive = _driver(backend, seed, report, "cancel")
    far = _farthest_place(backend)
    for suspended in (False, True):
        what = "a suspended navigation" if suspended else "an active navigation"
        goal_id = drive.send(NavigateGoal(place=far))
        if not _under_way(drive, goal_id):
            report.warn("cancel", f"the navigation to {far} ended before it could be canceled")
            return
        if suspended:
            backend.suspend(goal_id)
        backend.cancel(goal_id)
        stopped = backend.pose()
        drive.poll()
        if backend.state(goal_id) is not SkillState.CANCELED:
            report.problem("cancel", f"expected {what} CANCELED, got {backend.state(goal_id)}")
        if backend.robot_busy():
            report.problem("cancel", f"expected the robot not busy after canceling {what}")
        drive.advance_by(5.0)
        results = drive.result_of(goal_id)
        if [r.state for r in results] != [SkillState.CANCELED]:
            report.problem(
                "cancel",
                f"expected one CANCELED result for {what}, got {[str(r.state) for r in results]}",
            )
        if not _same_place(backend.pose(), stopped, POSE_TOLERANCE_M):
            report.problem(
                "cancel", f"expected the robot to stay at {_at(stopped)}, got {_at(backend.pose())}"
            )
    after = drive.run(ScanGoal(None, SCAN_S))
    if after is None or after.state is not SkillState.SUCCEEDED:
        report.problem("cancel", "expected the backend to run a new goal after a cancel")
