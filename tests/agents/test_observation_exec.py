"""Observation execution agents: when to ask for the robot, and running the observation."""

from __future__ import annotations

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from activeobs.agents.observation_exec import MAX_UNCOVERED, ObservationExecAgent
from activeobs.domain.behaviors import ObservationGoal, ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.robot.skills import (
    MarkerSighting,
    NavigateGoal,
    ScanGoal,
    ScanReport,
    SkillFeedback,
    SkillResult,
    SkillState,
)
from activeobs.runtime import topics
from activeobs.runtime.messages import (
    BehaviorEvent,
    BridgedFeedback,
    Envelope,
    KnowledgeUpdate,
    ObservationAssignment,
    ObservationOutcome,
    ObservationResult,
    ObservationWithdrawal,
    RobotPose,
    SchedulePreempt,
    ScheduleRelease,
    ScheduleReply,
    ScheduleRequest,
    SkillControl,
    SkillRequest,
    StepState,
    StepStatus,
)
from activeobs.schemes.active import ActiveScheme
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.baselines import ReactiveScheme
from activeobs.world.pose import Pose2D
from tests.agents.conftest import (
    FlatMap,
    Harness,
    change,
    delta,
    library,
    locators_of,
    make_harness,
    ward,
)
from tests.conftest import on

SEARCH, VERIFY = ObservationKind.SEARCH, ObservationKind.VERIFY
RESULT = ObservationResult

# The task route runs along y = 0 to shelf_a at x = 20. shelf_v is seen from just off the route,
# shelf_far from far away; shelf_b and shelf_c are near the start, away from the route.
PLACES = {
    "shelf_a": Pose2D(20.0, 0.0),
    "shelf_v": Pose2D(10.0, 2.0),
    "shelf_far": Pose2D(10.0, 40.0),
    "shelf_b": Pose2D(-1.0, 5.0),
    "shelf_c": Pose2D(-1.0, 10.0),
}
VIEW = {
    "shelf_v": Pose2D(10.0, 1.0),
    "shelf_far": Pose2D(10.0, 30.0),
    "shelf_b": Pose2D(0.0, 5.0),
    "shelf_c": Pose2D(0.0, 10.0),
}
NAV = TaskStep(
    "p1.0", "goto_shelf", ("here", "shelf_a"), max_duration_s=70.0, target_place="shelf_a"
)
WAITING_STEP = TaskStep("p1.4", "goto_shelf", (), missing=("book_3",))
VERIFY_V = ObservationGoal("verify-1", VERIFY, on("book_1", "shelf_v"), ("shelf_v",), "p1.5")
SEARCH_3 = ObservationGoal(
    "search-2", SEARCH, Fact("on", ("book_3", "?")), ("shelf_b", "shelf_c", "shelf_v"), "p1.4"
)
MARKERS = {"book_1": 1, "book_3": 3}
SCAN_S = 8.0  # the scan's nominal duration, which the robot is told


def make(
    kind: ObservationKind,
    scheme: ObservationScheme | None = None,
    *,
    limit_s: float | None = 15.0,
    max_detour_s: float = 10.0,
    path_factor: float = 1.0,
) -> Harness:
    views: dict[str, tuple[Pose2D, ...]] = {place: (pose,) for place, pose in VIEW.items()}
    services = FlatMap(PLACES, views, path_factor=path_factor)
    domain = library()
    agent = ObservationExecAgent(
        kind,
        scheme or ActiveScheme(),
        ExponentialDecay({"on": 600.0}, 600.0),
        services,
        observables=domain.observables,
        locators=locators_of(domain),
        navigations=domain.navigations(),
        threshold=0.6,
        max_detour_s=max_detour_s,
        limit_s=limit_s,
        scan_s=SCAN_S,
    )
    return make_harness(agent)


def assign(h: Harness, goal: ObservationGoal) -> None:
    topic = topics.observation_assign(goal.kind)
    h.send(topic, ObservationAssignment(goal), sender="observation_decision")


def at_pose(h: Harness, pose: Pose2D) -> None:
    feedback = SkillFeedback("task_exec.goto_shelf#1", h.clock.now_s(), pose, 0.0, 0.0)
    h.send(topics.ROBOT_FEEDBACK, BridgedFeedback(feedback, NavigateGoal(place="shelf_a")))


def step(h: Harness, task: TaskStep, state: StepState) -> None:
    h.send(topics.STEP_STATUS, StepStatus(task, state, h.clock.now_s()), sender="task_exec")


def asked(h: Harness) -> list[Envelope]:
    return h.envelopes(topics.SCHEDULE_REQUEST)


def request_of(envelope: Envelope) -> ScheduleRequest:
    assert isinstance(envelope.payload, ScheduleRequest)
    return envelope.payload


def answer(h: Harness, envelope: Envelope, granted: bool = True) -> None:
    request = request_of(envelope)
    reply = ScheduleReply(request.request_id, granted, "test", h.clock.now_s())
    h.reply(envelope, reply, sender="scheduler")


def outcomes(h: Harness) -> list[ObservationOutcome]:
    return [o for o in h.published(topics.OBSERVATION_OUTCOME) if isinstance(o, ObservationOutcome)]


def releases(h: Harness) -> list[str]:
    return [
        r.request_id for r in h.published(topics.SCHEDULE_RELEASE) if isinstance(r, ScheduleRelease)
    ]


def events(h: Harness) -> list[str]:
    return [e.event for e in h.published(topics.TRACE_BEHAVIOR) if isinstance(e, BehaviorEvent)]


def controls(h: Harness) -> list[tuple[str, str]]:
    return [
        (c.goal_id, c.op) for c in h.published(topics.ROBOT_CONTROL) if isinstance(c, SkillControl)
    ]


def last_goal(h: Harness) -> SkillRequest:
    return h.goals()[-1]


def arrive(h: Harness) -> None:
    """Play the robot: the navigation the agent sent reaches its pose."""
    goal = last_goal(h)
    assert isinstance(goal.goal, NavigateGoal) and goal.goal.pose is not None
    h.finish_goal(goal, SkillState.SUCCEEDED, goal.goal.pose)


def scanned(h: Harness, seen: dict[str, str], covered: tuple[str, ...]) -> None:
    """Play the robot: the scan the agent sent ends, having seen `seen` (book -> place)."""
    goal = last_goal(h)
    assert isinstance(goal.goal, ScanGoal)
    now = h.clock.now_s()
    poses = [g.goal.pose for g in h.goals() if isinstance(g.goal, NavigateGoal) and g.goal.pose]
    pose = poses[-1] if poses else Pose2D(0.0, 0.0)
    sightings = tuple(MarkerSighting(MARKERS[b], b, p) for b, p in seen.items())
    report = ScanReport(now, pose, sightings, covered)
    result = SkillResult(goal.goal_id, now, SkillState.SUCCEEDED, "", pose, 8.0, 0.0, report)
    h.finish_goal(goal, SkillState.SUCCEEDED, pose, result=result)


def on_the_way(h: Harness, goal: ObservationGoal, pose: Pose2D) -> None:
    """The robot drives the task route and is at `pose`; `goal` is pending."""
    assign(h, goal)
    step(h, NAV, StepState.STARTED)
    at_pose(h, pose)


def blocked(h: Harness, goal: ObservationGoal, pose: Pose2D) -> None:
    """A task step waits for `goal`; the robot stands at `pose`."""
    assign(h, goal)
    step(h, WAITING_STEP, StepState.WAITING)
    at_pose(h, pose)


# --- when to ask ------------------------------------------------------------------------------


def test_a_waiting_step_makes_a_blocking_request_to_the_nearest_viewpoint() -> None:
    h = make(SEARCH)
    blocked(h, SEARCH_3, Pose2D(0.0, 0.0))
    [envelope] = asked(h)
    request = request_of(envelope)
    assert (request.obs_id, request.kind, request.blocking) == ("search-2", SEARCH, True)
    assert request.requester == "observation_exec.search"
    assert request.end_pose == VIEW["shelf_b"]
    assert request.travel_s == 5.0 and request.work_s == 8.0


def test_nothing_is_asked_before_the_robot_pose_is_known() -> None:
    h = make(SEARCH)
    assign(h, SEARCH_3)
    step(h, WAITING_STEP, StepState.WAITING)
    assert asked(h) == []


def test_a_blocking_goal_is_run_when_no_task_behavior_has_the_robot() -> None:
    h = make(SEARCH)
    at_pose(h, Pose2D(0.0, 0.0))
    assign(
        h,
        ObservationGoal("search-7", SEARCH, Fact("on", ("book_3", "?")), ("shelf_b",), None, True),
    )
    assert [request_of(e).blocking for e in asked(h)] == [True]


def test_a_cheap_detour_is_asked_for_on_the_way() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    [envelope] = asked(h)
    request = request_of(envelope)
    assert not request.blocking
    assert request.end_pose == VIEW["shelf_v"]
    assert math.isclose(request.travel_s, math.sqrt(26.0))
    assert request.work_s == 8.0


def test_an_expensive_detour_is_not_asked_for() -> None:
    h = make(VERIFY, max_detour_s=5.0)  # the detour via shelf_v costs 8.1 s
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    assert asked(h) == []
    h2 = make(SEARCH, limit_s=None)
    on_the_way(
        h2,
        ObservationGoal("search-1", SEARCH, Fact("on", ("book_3", "?")), ("shelf_far",)),
        Pose2D(5.0, 0.0),
    )
    assert asked(h2) == []


def test_the_verify_time_limit_is_respected() -> None:
    # From x = 0 the verify takes 10.0 s there + 8 s scan = 18 s > 15 s, though the detour
    # (8.1 s) would fit; from x = 5 it takes 13.1 s.
    h = make(VERIFY, limit_s=15.0, max_detour_s=20.0)
    on_the_way(h, VERIFY_V, Pose2D(0.0, 0.0))
    assert asked(h) == []
    at_pose(h, Pose2D(5.0, 0.0))
    h.at(1.0)  # it looks again once per trigger period
    assert len(asked(h)) == 1


def test_detour_and_limit_are_judged_on_paths_not_straight_lines() -> None:
    # Paths 1.5 times the straight line. From x = 5 the straight-line bounds fit (detour 0.6 s,
    # verify 13.1 s), the paths do not: detour 8.2 s > 5 s; verify 7.6 + 8 = 15.6 s > 15 s.
    narrow = make(VERIFY, max_detour_s=5.0, limit_s=None, path_factor=1.5)
    on_the_way(narrow, VERIFY_V, Pose2D(5.0, 0.0))
    assert asked(narrow) == []
    short = make(VERIFY, max_detour_s=20.0, limit_s=15.0, path_factor=1.5)
    on_the_way(short, VERIFY_V, Pose2D(5.0, 0.0))
    assert asked(short) == []
    both = make(VERIFY, max_detour_s=20.0, limit_s=None, path_factor=1.5)
    on_the_way(both, VERIFY_V, Pose2D(5.0, 0.0))
    [envelope] = asked(both)
    assert math.isclose(request_of(envelope).travel_s, 1.5 * math.sqrt(26.0))


@settings(max_examples=80, deadline=None)
@given(
    x_m=st.floats(-5.0, 25.0),
    y_m=st.floats(-5.0, 5.0),
    path_factor=st.floats(1.0, 2.0),
    max_detour_s=st.floats(0.0, 20.0),
    limit_s=st.floats(5.0, 30.0),
)
def test_an_opportunity_is_asked_for_exactly_when_it_fits(
    x_m: float, y_m: float, path_factor: float, max_detour_s: float, limit_s: float
) -> None:
    pose = Pose2D(x_m, y_m)
    services = FlatMap(PLACES, {}, path_factor=path_factor)
    viewpoint = VIEW["shelf_v"]
    there_s = services.travel_s(pose, viewpoint)
    direct_s = services.travel_s(pose, PLACES["shelf_a"])
    detour_s = there_s + 8.0 + services.travel_s(viewpoint, PLACES["shelf_a"]) - direct_s
    # Away from the boundaries, where rounding could go either way.
    assume(abs(detour_s - max_detour_s) > 1e-6 and abs(there_s + 8.0 - limit_s) > 1e-6)
    h = make(VERIFY, max_detour_s=max_detour_s, limit_s=limit_s, path_factor=path_factor)
    on_the_way(h, VERIFY_V, pose)
    fits = detour_s <= max_detour_s and there_s + 8.0 <= limit_s
    assert len(asked(h)) == (1 if fits else 0)
    if fits:
        request = request_of(asked(h)[0])
        assert math.isclose(request.travel_s, there_s) and request.end_pose == viewpoint


def test_reactive_never_interrupts_a_route() -> None:
    h = make(VERIFY, ReactiveScheme())
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    at_pose(h, Pose2D(6.0, 0.0))
    h.at(2.0)
    assert asked(h) == []
    # It still runs what a waiting step needs.
    step(h, TaskStep("p1.5", "fetch", ("book_1", "shelf_v")), StepState.WAITING)
    assert [request_of(e).blocking for e in asked(h)] == [True]


def test_a_denied_request_backs_off_before_asking_again() -> None:
    h = make(SEARCH)
    blocked(h, SEARCH_3, Pose2D(0.0, 0.0))
    answer(h, asked(h)[0], granted=False)
    assert h.goals() == [] and events(h) == []
    h.at(1.0)
    assert len(asked(h)) == 1
    h.at(2.5)
    assert len(asked(h)) == 2


def test_it_does_not_ask_while_another_observation_agent_has_the_robot() -> None:
    h = make(SEARCH)
    other = BehaviorEvent("verify-9.1", "observation", "verify", ("x",), "start", 0.0, "", 15.0)
    h.send(topics.TRACE_BEHAVIOR, other, sender="observation_exec.verify")
    blocked(h, SEARCH_3, Pose2D(0.0, 0.0))
    assert asked(h) == []
    ended = BehaviorEvent("verify-9.1", "observation", "verify", ("x",), "end", 3.0, "", 15.0)
    h.send(topics.TRACE_BEHAVIOR, ended, sender="observation_exec.verify")
    assert len(asked(h)) == 1


def test_a_search_skips_places_known_to_be_empty_unless_the_scheme_ignores_that() -> None:
    absent = delta(0.0, change("denied", on("book_3", "shelf_b"), 0.0), snapshot=True)
    active = make(SEARCH)
    active.send(topics.KNOWLEDGE_DELTA, absent, sender="knowledge")
    blocked(active, SEARCH_3, Pose2D(0.0, 0.0))
    assert request_of(asked(active)[0]).end_pose == VIEW["shelf_c"]
    reactive = make(SEARCH, ReactiveScheme())
    reactive.send(topics.KNOWLEDGE_DELTA, absent, sender="knowledge")
    blocked(reactive, SEARCH_3, Pose2D(0.0, 0.0))
    assert request_of(asked(reactive)[0]).end_pose == VIEW["shelf_b"]


def test_a_search_with_no_candidate_left_is_not_found_without_the_robot() -> None:
    absent = delta(0.0, change("denied", on("book_3", "shelf_b"), 0.0), snapshot=True)
    h = make(SEARCH)
    h.send(topics.KNOWLEDGE_DELTA, absent, sender="knowledge")
    goal = ObservationGoal("search-3", SEARCH, Fact("on", ("book_3", "?")), ("shelf_b",), "p1.4")
    blocked(h, goal, Pose2D(0.0, 0.0))
    assert asked(h) == []
    [result] = outcomes(h)
    assert result.result is RESULT.NOT_FOUND and result.places_scanned == ()


# --- running it -------------------------------------------------------------------------------


def test_after_a_grant_it_drives_to_the_viewpoint_scans_and_confirms() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    envelope = asked(h)[0]
    answer(h, envelope)
    assert events(h) == ["start"]
    assert last_goal(h).goal == NavigateGoal(pose=VIEW["shelf_v"])
    h.at(6.0)
    arrive(h)
    assert last_goal(h).goal == ScanGoal(place="shelf_v", nominal_s=SCAN_S)
    h.at(14.0)
    scanned(h, {"book_1": "shelf_v"}, ("shelf_v",))
    [update] = [u for u in h.published(topics.KNOWLEDGE_UPDATE) if isinstance(u, KnowledgeUpdate)]
    assert update.scan is not None and update.scan.places_covered == ("shelf_v",)
    [result] = outcomes(h)
    assert (result.obs_id, result.result, result.places_scanned) == (
        "verify-1",
        RESULT.CONFIRMED,
        ("shelf_v",),
    )
    assert releases(h) == [request_of(envelope).request_id]
    assert events(h) == ["start", "end"]
    # Done: it does not ask again.
    at_pose(h, Pose2D(11.0, 0.0))
    h.at(16.0)
    assert len(asked(h)) == 1


def test_a_robot_already_at_the_viewpoint_scans_at_once() -> None:
    h = make(VERIFY)
    assign(h, VERIFY_V)
    step(h, TaskStep("p1.5", "fetch", ("book_1", "shelf_v")), StepState.WAITING)
    at_pose(h, VIEW["shelf_v"])
    answer(h, asked(h)[0])
    assert [g.goal for g in h.goals()] == [ScanGoal(place="shelf_v", nominal_s=SCAN_S)]


def test_a_verify_that_does_not_see_the_book_refutes_it() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    answer(h, asked(h)[0])
    arrive(h)
    scanned(h, {"book_1": "shelf_b"}, ("shelf_v", "shelf_b"))
    [result] = outcomes(h)
    assert result.result is RESULT.REFUTED
    assert "not at shelf_v" in result.reason and "seen at shelf_b" in result.reason


def test_a_verify_whose_scan_missed_the_place_is_aborted_and_kept() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    answer(h, asked(h)[0])
    arrive(h)
    scanned(h, {}, ())
    [result] = outcomes(h)
    assert result.result is RESULT.ABORTED
    assert events(h) == ["start", "fail"]
    at_pose(h, Pose2D(5.5, 0.0))
    h.at(1.0)
    assert len(asked(h)) == 2  # still pending: it tries again


def test_a_verify_missed_from_near_its_viewpoint_drives_onto_it_then_gives_up() -> None:
    # The robot stands 4 cm from the viewpoint: close enough to scan from where it is. The
    # scan misses the place (the viewpoint was only just good enough), so the next try drives
    # onto the viewpoint exactly; after MAX_UNCOVERED misses the fact is left unobservable and
    # the robot acts on its belief, rather than scanning forever (seen on a random layout).
    h = make(VERIFY)
    assign(h, VERIFY_V)
    fetch = TaskStep("p1.5", "fetch", ("book_1", "shelf_v"))
    step(h, fetch, StepState.WAITING)
    near = Pose2D(VIEW["shelf_v"].x_m, VIEW["shelf_v"].y_m - 0.04)
    at_pose(h, near)
    answer(h, asked(h)[0])
    assert isinstance(last_goal(h).goal, ScanGoal)  # scans from where it stands
    scanned(h, {}, ())
    assert outcomes(h)[-1].result is RESULT.ABORTED
    answer(h, asked(h)[-1])
    assert last_goal(h).goal == NavigateGoal(pose=VIEW["shelf_v"])  # onto the viewpoint
    for attempt in range(2, MAX_UNCOVERED + 1):
        if isinstance(last_goal(h).goal, NavigateGoal):
            arrive(h)
        scanned(h, {}, ())
        if attempt < MAX_UNCOVERED:
            assert outcomes(h)[-1].result is RESULT.ABORTED
            answer(h, asked(h)[-1])
    final = outcomes(h)[-1]
    assert final.result is RESULT.UNOBSERVABLE
    assert f"not covered by {MAX_UNCOVERED} scans" in final.reason
    requests = len(asked(h))
    h.at(h.clock.now_s() + 5.0)
    assert len(asked(h)) == requests  # no longer pending


def test_a_blocking_search_goes_on_until_it_finds_the_book() -> None:
    h = make(SEARCH, limit_s=None)
    blocked(h, SEARCH_3, Pose2D(0.0, 0.0))
    answer(h, asked(h)[0])
    arrive(h)
    scanned(h, {}, ("shelf_b",))
    assert outcomes(h) == []
    assert last_goal(h).goal == NavigateGoal(pose=VIEW["shelf_c"])
    arrive(h)
    scanned(h, {"book_3": "shelf_c"}, ("shelf_c",))
    [result] = outcomes(h)
    assert result.result is RESULT.FOUND
    assert result.found_at == "shelf_c"
    assert result.places_scanned == ("shelf_b", "shelf_c")
    assert len(releases(h)) == 1


def test_a_blocking_search_that_covered_every_candidate_reports_not_found() -> None:
    h = make(SEARCH, limit_s=None)
    blocked(h, SEARCH_3, Pose2D(0.0, 0.0))
    answer(h, asked(h)[0])
    arrive(h)
    # One scan from shelf_b's viewpoint covers shelf_b and shelf_c: shelf_c is not visited.
    scanned(h, {}, ("shelf_b", "shelf_c"))
    assert last_goal(h).goal == NavigateGoal(pose=VIEW["shelf_v"])
    arrive(h)
    scanned(h, {}, ("shelf_v",))
    [result] = outcomes(h)
    assert result.result is RESULT.NOT_FOUND
    assert result.places_scanned == ("shelf_b", "shelf_v")


def test_a_search_on_the_way_scans_one_place_and_reports_partial() -> None:
    h = make(SEARCH, limit_s=None)
    goal = ObservationGoal(
        "search-1", SEARCH, Fact("on", ("book_3", "?")), ("shelf_v", "shelf_far")
    )
    on_the_way(h, goal, Pose2D(5.0, 0.0))
    answer(h, asked(h)[0])
    arrive(h)
    scanned(h, {}, ("shelf_v",))
    [result] = outcomes(h)
    assert result.result is RESULT.PARTIAL and result.places_scanned == ("shelf_v",)
    # shelf_v is done and shelf_far is too far off the route: nothing more is asked.
    at_pose(h, Pose2D(6.0, 0.0))
    h.at(2.0)
    assert len(asked(h)) == 1


# --- stopping ---------------------------------------------------------------------------------


def test_preemption_cancels_the_robot_and_releases_it() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    envelope = asked(h)[0]
    answer(h, envelope)
    nav = last_goal(h)
    preempt = topics.schedule_preempt("observation_exec.verify")
    h.send(preempt, hard(request_of(envelope)), sender="scheduler")
    assert controls(h) == [(nav.goal_id, "cancel")]
    h.send(preempt, hard(request_of(envelope)), sender="scheduler")  # once is enough
    assert len(controls(h)) == 1
    h.finish_goal(nav, SkillState.CANCELED, Pose2D(7.0, 0.5), reason="canceled")
    [result] = outcomes(h)
    assert result.result is RESULT.ABORTED and "preempted" in result.reason
    assert releases(h) == [request_of(envelope).request_id]
    assert events(h) == ["start", "fail"]
    assert len(h.goals()) == 1  # no scan after a preemption


def test_a_scan_cut_short_by_preemption_says_so() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    envelope = asked(h)[0]
    answer(h, envelope)
    arrive(h)
    scan_goal = last_goal(h)
    h.send(topics.schedule_preempt("observation_exec.verify"), hard(request_of(envelope)))
    assert controls(h) == [(scan_goal.goal_id, "cancel")]
    h.finish_goal(scan_goal, SkillState.CANCELED, VIEW["shelf_v"], reason="canceled")
    [result] = outcomes(h)
    assert result.result is RESULT.ABORTED and "preempted" in result.reason
    assert releases(h) == [request_of(envelope).request_id]


def test_a_preemption_of_another_request_is_ignored() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    envelope = asked(h)[0]
    answer(h, envelope)
    stale = SchedulePreempt("observation_exec.verify/99", "the deadline", False, 0.0)
    h.send(topics.schedule_preempt("observation_exec.verify"), stale, sender="scheduler")
    assert controls(h) == []


def test_a_soft_preemption_finishes_the_place_being_observed() -> None:
    h = make(SEARCH)
    h.send(topics.ROBOT_POSE, RobotPose(0.0, Pose2D(0.0, 0.0)), sender="robot")
    h.send(
        topics.observation_assign(SEARCH),
        ObservationAssignment(
            ObservationGoal(
                "search-1",
                SEARCH,
                Fact("on", ("book_3", "?")),
                ("shelf_b", "shelf_c"),
                None,
                True,
            )
        ),
    )
    envelope = asked(h)[0]
    answer(h, envelope)
    nav = last_goal(h)
    h.send(
        topics.schedule_preempt("observation_exec.search"),
        SchedulePreempt(request_of(envelope).request_id, "plan p2 replaced p1.0", True, 0.0),
        sender="scheduler",
    )
    assert controls(h) == []  # the drive to the first place goes on
    h.finish_goal(nav, SkillState.SUCCEEDED, VIEW["shelf_b"])
    scan_goal = last_goal(h)
    h.finish_goal(
        scan_goal,
        SkillState.SUCCEEDED,
        VIEW["shelf_b"],
        result=SkillResult(
            scan_goal.goal_id,
            0.0,
            SkillState.SUCCEEDED,
            "scanned",
            VIEW["shelf_b"],
            0.0,
            0.0,
            ScanReport(0.0, VIEW["shelf_b"], (), ("shelf_b",)),
        ),
    )
    [result] = outcomes(h)
    assert result.result is RESULT.PARTIAL and "yielded to the plan" in result.reason
    assert len(h.goals()) == 2  # no drive to shelf_c
    assert releases(h) == [request_of(envelope).request_id]


def hard(request: ScheduleRequest) -> SchedulePreempt:
    return SchedulePreempt(request.request_id, "the deadline", False, 0.0)


def test_a_withdrawal_while_running_cancels_and_aborts() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    answer(h, asked(h)[0])
    nav = last_goal(h)
    h.send(topics.observation_withdraw(VERIFY), ObservationWithdrawal("verify-1", "settled"))
    assert controls(h) == [(nav.goal_id, "cancel")]
    h.finish_goal(nav, SkillState.CANCELED, Pose2D(7.0, 0.5), reason="canceled")
    [result] = outcomes(h)
    assert result.result is RESULT.ABORTED and "withdrawn" in result.reason
    assert len(releases(h)) == 1


def test_a_grant_for_a_goal_withdrawn_meanwhile_is_given_back() -> None:
    h = make(VERIFY)
    on_the_way(h, VERIFY_V, Pose2D(5.0, 0.0))
    envelope = asked(h)[0]
    h.send(topics.observation_withdraw(VERIFY), ObservationWithdrawal("verify-1", "settled"))
    answer(h, envelope)
    assert releases(h) == [request_of(envelope).request_id]
    assert h.goals() == [] and events(h) == [] and outcomes(h) == []


# --- another domain ---------------------------------------------------------------------------

ROOMS = {"room_1": Pose2D(0.0, 5.0), "room_2": Pose2D(0.0, 10.0)}


def test_a_search_for_a_person_uses_their_own_predicate_for_where_they_are_not() -> None:
    domain = ward()
    agent = ObservationExecAgent(
        SEARCH,
        ActiveScheme(),
        ExponentialDecay({"at": 600.0}, 600.0),
        FlatMap(ROOMS, {room: (pose,) for room, pose in ROOMS.items()}),
        observables=domain.observables,
        locators=locators_of(domain),
        navigations=domain.navigations(),
        threshold=0.6,
        max_detour_s=10.0,
        limit_s=None,
        scan_s=6.0,
    )
    h = make_harness(agent)
    # A scan a moment ago covered room_1 without the patient.
    absent = delta(0.0, change("denied", Fact("at", ("patient_1", "room_1")), 0.0), snapshot=True)
    h.send(topics.KNOWLEDGE_DELTA, absent, sender="knowledge")
    at_pose(h, Pose2D(0.0, 0.0))
    sought = Fact("at", ("patient_1", "?"))
    assign(h, ObservationGoal("search-1", SEARCH, sought, ("room_1", "room_2"), None, True))
    [envelope] = asked(h)
    assert request_of(envelope).end_pose == ROOMS["room_2"]
    answer(h, envelope)
    arrive(h)
    assert last_goal(h).goal == ScanGoal(place="room_2", nominal_s=6.0)
    scan_goal = last_goal(h)
    report = ScanReport(
        0.0, ROOMS["room_2"], (MarkerSighting(2, "patient_1", "room_2"),), ("room_2",)
    )
    ended = SkillResult(
        scan_goal.goal_id, 0.0, SkillState.SUCCEEDED, "", ROOMS["room_2"], 6.0, 0.0, report
    )
    h.finish_goal(scan_goal, SkillState.SUCCEEDED, ROOMS["room_2"], result=ended)
    [result] = outcomes(h)
    assert (result.result, result.found_at, result.target) == (RESULT.FOUND, "room_2", sought)
