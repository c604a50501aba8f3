"""The observation decision agent: Algorithms 1-3, one observation per target, giving up."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.agents.observation_decision import ObservationDecisionAgent
from activeobs.domain.behaviors import ObservationGoal, ObservationKind, TaskStep
from activeobs.domain.facts import Fact
from activeobs.domains.library.synthetic import synthetic_library
from activeobs.domains.registry import make_domain
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.runtime import topics
from activeobs.runtime.messages import (
    BeliefChange,
    Decision,
    ObservationAssignment,
    ObservationNeed,
    ObservationOutcome,
    ObservationResult,
    ObservationWithdrawal,
    StaleFact,
    TaskSequence,
)
from activeobs.schemes.active import ActiveScheme
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.baselines import AccompanyingScheme, ReactiveScheme
from tests.agents.conftest import (
    Harness,
    change,
    delta,
    library,
    locators_of,
    make_harness,
    ward,
)
from tests.conftest import on

THRESHOLD = 0.6
# The library scenario's search order comes first; then every other place a book can lie on.
ORDER = ("shelf_6", "shelf_5", "shelf_4", "shelf_3", "shelf_2", "shelf_1")
TABLES = ("table_1", "table_2", "table_3", "table_4")
SEARCH, VERIFY = ObservationKind.SEARCH, ObservationKind.VERIFY

# book_1 was seen just now (confident); book_2 15 minutes ago (0.9 * 2 ** -1.5 = 0.32: stale);
# nobody knows where book_3 is.
KNOWLEDGE = delta(
    0.0,
    change("asserted", on("book_1", "shelf_1"), 0.0, 0.95, "prior"),
    change("asserted", on("book_2", "shelf_2"), -900.0, 0.9, "prior"),
    snapshot=True,
)


def fetch_steps(plan: str, first: int, book: str, shelf: str) -> tuple[TaskStep, TaskStep]:
    fact = on(book, shelf)
    return (
        TaskStep(f"{plan}.{first}", "goto_shelf", ("here", shelf), (fact,), target_place=shelf),
        TaskStep(f"{plan}.{first + 1}", "fetch", (book, shelf), (fact,), target_place=shelf),
    )


def unresolved(plan: str, first: int, book: str) -> tuple[TaskStep, TaskStep]:
    return (
        TaskStep(f"{plan}.{first}", "goto_shelf", (), missing=(book,)),
        TaskStep(f"{plan}.{first + 1}", "fetch", (book,), missing=(book,)),
    )


FIVE_BOOKS = make_domain(synthetic_library(5))

P1 = (
    *fetch_steps("p1", 0, "book_1", "shelf_1"),
    *fetch_steps("p1", 2, "book_2", "shelf_2"),
    *unresolved("p1", 4, "book_3"),
)


def make(scheme: ObservationScheme | None = None, *, passes: int = 2) -> Harness:
    domain = library()
    agent = ObservationDecisionAgent(
        domain,
        scheme or ActiveScheme(),
        ExponentialDecay({"on": 600.0}, 600.0),
        threshold=THRESHOLD,
        locators=locators_of(domain),
        search_passes=passes,
    )
    h = make_harness(agent)
    h.send(topics.KNOWLEDGE_DELTA, KNOWLEDGE, sender="knowledge")
    return h


def plan(h: Harness, plan_id: str, steps: tuple[TaskStep, ...]) -> None:
    h.send(topics.PLAN_SEQUENCE, TaskSequence(plan_id, h.clock.now_s(), steps, "test"))


def assigned(h: Harness) -> list[ObservationGoal]:
    return [a.goal for a in h.published("observation/") if isinstance(a, ObservationAssignment)]


def withdrawn(h: Harness) -> list[str]:
    return [w.obs_id for w in h.published("observation/") if isinstance(w, ObservationWithdrawal)]


def summary(goals: list[ObservationGoal]) -> list[tuple[str, str, str | None, bool]]:
    return [(g.kind, str(g.target), g.for_step, g.blocking) for g in goals]


def outcome(
    goal: ObservationGoal, result: ObservationResult, t_s: float = 0.0
) -> ObservationOutcome:
    return ObservationOutcome(goal.obs_id, goal.kind, goal.target, result, t_s, reason="test")


def need(
    step: TaskStep, fact: Fact | None, missing: str | None, now: bool = False
) -> ObservationNeed:
    return ObservationNeed(step, fact, missing, now, 0.0)


def knowledge(h: Harness, *changes: BeliefChange) -> None:
    h.send(topics.KNOWLEDGE_DELTA, delta(h.clock.now_s(), *changes), sender="knowledge")


# --- Algorithm 1 ------------------------------------------------------------------------------


def test_algorithm_1_searches_the_missing_and_verifies_the_stale() -> None:
    h = make()
    plan(h, "p1", P1)
    goals = assigned(h)
    # One verify for book_2 although two steps need on(book_2, shelf_2); nothing for book_1.
    assert summary(goals) == [
        ("verify", "on(book_2, shelf_2)", "p1.2", False),
        ("search", "on(book_3, ?)", "p1.4", False),
    ]
    verify, search = goals
    assert verify.places == ("shelf_2",) and verify.fallback == ()
    assert (search.places, search.fallback) == (ORDER, TABLES)
    assert verify.obs_id != search.obs_id
    assert all(isinstance(p, ObservationAssignment) for p in h.published("observation/verify/"))
    # Each decision is recorded with its reason.
    decisions = [d for d in h.published(topics.TRACE_DECISION) if isinstance(d, Decision)]
    assert [d.what for d in decisions] == ["verify on(book_2, shelf_2)", "search on(book_3, ?)"]
    assert all("Algorithm 1 over p1" in d.reason for d in decisions)


def test_a_precondition_not_believed_at_all_is_searched_for() -> None:
    h = make()
    plan(h, "p1", fetch_steps("p1", 0, "book_3", "shelf_4"))
    assert summary(assigned(h)) == [("search", "on(book_3, ?)", "p1.0", False)]


def test_a_replan_with_the_same_needs_decides_nothing_new() -> None:
    h = make()
    plan(h, "p1", P1)
    plan(h, "p2", P1)
    assert len(assigned(h)) == 2
    assert withdrawn(h) == []


def test_a_replan_that_no_longer_needs_a_target_withdraws_its_observation() -> None:
    h = make()
    plan(h, "p1", P1)
    verify, _ = assigned(h)
    plan(h, "p2", (*fetch_steps("p2", 0, "book_1", "shelf_1"), *unresolved("p2", 2, "book_3")))
    assert withdrawn(h) == [verify.obs_id]
    withdrawals = h.published(topics.observation_withdraw(VERIFY))
    assert len(withdrawals) == 1


def test_a_blocking_observation_still_needed_after_a_replan_stops_blocking() -> None:
    h = make()
    step = unresolved("p1", 0, "book_3")[0]
    h.send(topics.OBSERVATION_NEED, need(step, None, "book_3"))
    plan(h, "p2", (*fetch_steps("p2", 0, "book_1", "shelf_1"), *unresolved("p2", 2, "book_3")))
    # The step it blocked went with p1: p2's own step asks again when it has to wait.
    assert summary(assigned(h))[0] == ("search", "on(book_3, ?)", "p1.0", True)
    assert summary(assigned(h))[-1] == ("search", "on(book_3, ?)", "p1.0", False)
    assert withdrawn(h) == []


def test_a_blocking_observation_the_new_plan_does_not_need_is_withdrawn() -> None:
    h = make()
    step = unresolved("p1", 0, "book_3")[0]
    h.send(topics.OBSERVATION_NEED, need(step, None, "book_3"))
    plan(h, "p2", fetch_steps("p2", 0, "book_1", "shelf_1"))
    assert withdrawn(h) == [assigned(h)[0].obs_id]


@settings(max_examples=60, deadline=None)
@given(
    states=st.lists(st.sampled_from(["unknown", "stale", "confident"]), min_size=1, max_size=5),
    repeat=st.booleans(),
)
def test_algorithm_1_decides_one_observation_per_target(states: list[str], repeat: bool) -> None:
    # book_1 ... book_5 of a synthetic library, each on its own shelf or unknown.
    domain = FIVE_BOOKS
    agent = ObservationDecisionAgent(
        domain,
        ActiveScheme(),
        ExponentialDecay({"on": 600.0}, 600.0),
        threshold=THRESHOLD,
        locators=locators_of(domain),
    )
    h = make_harness(agent)
    ages = {"stale": 900.0, "confident": 0.0}
    books = [(f"book_{i + 1}", f"shelf_{i + 1}") for i in range(len(states))]
    changes = [
        change("asserted", on(book, shelf), -ages[s], 0.9, "prior")
        for (book, shelf), s in zip(books, states, strict=True)
        if s != "unknown"
    ]
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, *changes, snapshot=True))
    steps = tuple(
        s for i, (book, shelf) in enumerate(books) for s in fetch_steps("p1", 2 * i, book, shelf)
    )
    plan(h, "p1", steps)
    if repeat:
        plan(h, "p2", steps)
    expected = []
    for i, ((book, shelf), s) in enumerate(zip(books, states, strict=True)):
        if s == "unknown":
            expected.append(("search", f"on({book}, ?)", f"p1.{2 * i}", False))
        elif s == "stale":
            expected.append(("verify", f"on({book}, {shelf})", f"p1.{2 * i}", False))
    assert summary(assigned(h)) == expected


# --- requests from task execution ---------------------------------------------------------------


def test_a_need_makes_an_offline_observation_blocking_without_a_new_one() -> None:
    h = make()
    plan(h, "p1", P1)
    offline = assigned(h)[0]
    fetch = P1[3]
    h.send(topics.OBSERVATION_NEED, need(fetch, on("book_2", "shelf_2"), None))
    goals = assigned(h)
    assert len(goals) == 3
    assert goals[2].obs_id == offline.obs_id
    assert (goals[2].blocking, goals[2].for_step) == (True, "p1.3")
    # Asking again changes nothing.
    h.send(topics.OBSERVATION_NEED, need(fetch, on("book_2", "shelf_2"), None))
    assert len(assigned(h)) == 3


# --- Algorithm 2 ------------------------------------------------------------------------------


def test_algorithm_2_a_refuted_verify_becomes_a_search() -> None:
    h = make()
    plan(h, "p1", P1)
    verify = assigned(h)[0]
    # The outcome can arrive before the knowledge change it caused.
    h.send(topics.OBSERVATION_OUTCOME, outcome(verify, ObservationResult.REFUTED))
    new = assigned(h)[2:]
    assert summary(new) == [("search", "on(book_2, ?)", "p1.2", False)]
    assert (new[0].places, new[0].fallback) == (ORDER, TABLES)
    assert "Algorithm 2" in new[0].reason
    # A duplicate outcome of the same verify is ignored.
    h.send(topics.OBSERVATION_OUTCOME, outcome(verify, ObservationResult.REFUTED))
    assert len(assigned(h)) == 3


def test_a_confirmed_verify_decides_nothing_more() -> None:
    h = make()
    plan(h, "p1", P1)
    verify = assigned(h)[0]
    h.send(topics.OBSERVATION_OUTCOME, outcome(verify, ObservationResult.CONFIRMED))
    assert len(assigned(h)) == 2
    # The verify is done: a later need for the same fact is a new observation.
    h.send(topics.OBSERVATION_NEED, need(P1[3], on("book_2", "shelf_2"), None))
    again = assigned(h)[2:]
    assert summary(again) == [("verify", "on(book_2, shelf_2)", "p1.3", True)]
    assert again[0].obs_id != verify.obs_id


def test_a_scheme_without_algorithm_2_does_not_search_after_a_refuted_verify() -> None:
    class NoAlgorithm2(ActiveScheme):
        searches_after_refuted_verify = False

    h = make(NoAlgorithm2())
    plan(h, "p1", P1)
    verify = assigned(h)[0]
    h.send(topics.OBSERVATION_OUTCOME, outcome(verify, ObservationResult.REFUTED))
    assert len(assigned(h)) == 2


# --- Algorithm 3 ------------------------------------------------------------------------------


def test_algorithm_3_a_stale_precondition_of_a_remaining_step_is_verified() -> None:
    h = make()
    plan(h, "p1", P1)
    h.at(400.0)
    h.send(topics.KNOWLEDGE_STALE, StaleFact(on("book_1", "shelf_1"), 400.0, 0.59))
    new = assigned(h)[2:]
    assert summary(new) == [("verify", "on(book_1, shelf_1)", "p1.0", False)]
    assert new[0].places == ("shelf_1",)
    assert "Algorithm 3" in new[0].reason


def test_algorithm_3_ignores_a_stale_fact_the_plan_does_not_need() -> None:
    h = make()
    plan(h, "p1", P1)
    h.send(topics.KNOWLEDGE_STALE, StaleFact(on("book_7", "shelf_4"), 0.0, 0.5))
    assert len(assigned(h)) == 2


def test_algorithm_3_does_not_duplicate_a_pending_verify() -> None:
    h = make()
    plan(h, "p1", P1)
    h.send(topics.KNOWLEDGE_STALE, StaleFact(on("book_2", "shelf_2"), 0.0, 0.3))
    assert len(assigned(h)) == 2


# --- withdrawal -------------------------------------------------------------------------------


def test_a_verify_is_withdrawn_when_another_observation_confirms_its_fact() -> None:
    h = make()
    plan(h, "p1", P1)
    verify, _ = assigned(h)
    h.at(5.0)
    knowledge(h, change("refreshed", on("book_2", "shelf_2"), 5.0))
    assert withdrawn(h) == [verify.obs_id]
    assert len(assigned(h)) == 2


def test_a_verify_settled_elsewhere_is_withdrawn_without_a_search() -> None:
    h = make()
    plan(h, "p1", P1)
    verify, _ = assigned(h)
    h.at(5.0)
    knowledge(
        h,
        change("retracted", on("book_2", "shelf_2"), 5.0),
        change("asserted", on("book_2", "shelf_3"), 5.0),
    )
    assert withdrawn(h) == [verify.obs_id]
    assert len(assigned(h)) == 2  # the book is known elsewhere: no search


def test_a_verify_refuted_by_another_observation_becomes_a_search() -> None:
    h = make()
    plan(h, "p1", P1)
    verify, _ = assigned(h)
    h.at(5.0)
    knowledge(
        h,
        change("retracted", on("book_2", "shelf_2"), 5.0),
        change("denied", on("book_2", "shelf_2"), 5.0),
    )
    assert withdrawn(h) == [verify.obs_id]
    assert summary(assigned(h)[2:]) == [("search", "on(book_2, ?)", "p1.2", False)]


def test_a_search_is_withdrawn_when_the_object_turns_up() -> None:
    h = make()
    plan(h, "p1", P1)
    _, search = assigned(h)
    h.at(5.0)
    knowledge(h, change("asserted", on("book_3", "shelf_6"), 5.0))
    assert withdrawn(h) == [search.obs_id]


def test_a_late_outcome_of_a_withdrawn_observation_is_ignored() -> None:
    h = make()
    plan(h, "p1", P1)
    _, search = assigned(h)
    knowledge(h, change("asserted", on("book_3", "shelf_6"), 0.0))
    h.send(topics.OBSERVATION_OUTCOME, outcome(search, ObservationResult.NOT_FOUND))
    assert len(assigned(h)) == 2
    assert h.published(topics.OBSERVATION_EXHAUSTED) == []


# --- giving up --------------------------------------------------------------------------------


def test_gives_up_after_repeated_full_searches() -> None:
    h = make(passes=2)
    step = unresolved("p1", 0, "book_3")[0]
    h.send(topics.OBSERVATION_NEED, need(step, None, "book_3"))
    first = assigned(h)[0]
    h.send(topics.OBSERVATION_OUTCOME, outcome(first, ObservationResult.NOT_FOUND))
    assert h.published(topics.OBSERVATION_EXHAUSTED) == []
    second = assigned(h)[1]
    assert second.obs_id != first.obs_id
    assert summary([second]) == [("search", "on(book_3, ?)", "p1.0", True)]
    h.send(topics.OBSERVATION_OUTCOME, outcome(second, ObservationResult.NOT_FOUND))
    exhausted = h.published(topics.OBSERVATION_EXHAUSTED)
    assert len(exhausted) == 1
    assert isinstance(exhausted[0], ObservationOutcome)
    assert exhausted[0].obs_id == second.obs_id
    assert exhausted[0].target == Fact("on", ("book_3", "?"))
    assert len(assigned(h)) == 2  # no third search
    decisions = [d for d in h.published(topics.TRACE_DECISION) if isinstance(d, Decision)]
    assert decisions[-1].what == "give up on book_3"


def test_a_partial_search_does_not_count_as_a_full_pass() -> None:
    h = make(passes=1)
    step = unresolved("p1", 0, "book_3")[0]
    h.send(topics.OBSERVATION_NEED, need(step, None, "book_3"))
    first = assigned(h)[0]
    h.send(topics.OBSERVATION_OUTCOME, outcome(first, ObservationResult.PARTIAL))
    assert h.published(topics.OBSERVATION_EXHAUSTED) == []
    h.send(topics.OBSERVATION_OUTCOME, outcome(first, ObservationResult.NOT_FOUND))
    assert len(h.published(topics.OBSERVATION_EXHAUSTED)) == 1


# --- schemes ----------------------------------------------------------------------------------


def test_reactive_decides_nothing_offline_and_ignores_decay() -> None:
    h = make(ReactiveScheme())
    plan(h, "p1", P1)
    h.send(topics.KNOWLEDGE_STALE, StaleFact(on("book_1", "shelf_1"), 0.0, 0.5))
    assert assigned(h) == []
    # It still searches when a task behavior waits for a missing object.
    h.send(topics.OBSERVATION_NEED, need(P1[4], None, "book_3"))
    assert summary(assigned(h)) == [("search", "on(book_3, ?)", "p1.4", True)]


def test_accompanying_verifies_on_request_only() -> None:
    h = make(AccompanyingScheme())
    plan(h, "p1", P1)
    assert assigned(h) == []
    h.send(topics.OBSERVATION_NEED, need(P1[1], on("book_1", "shelf_1"), None, now=True))
    assert summary(assigned(h)) == [("verify", "on(book_1, shelf_1)", "p1.1", True)]


# --- another domain ---------------------------------------------------------------------------

PATIENT_AT = Fact("at", ("patient_1", "room_1"))
GIVE = TaskStep(
    "p1.3", "give", ("med_1", "patient_1", "room_1"), (PATIENT_AT,), target_place="room_1"
)


def ward_agent() -> Harness:
    domain = ward()
    agent = ObservationDecisionAgent(
        domain,
        ActiveScheme(),
        ExponentialDecay({"at": 600.0}, 600.0),
        threshold=THRESHOLD,
        locators=locators_of(domain),
    )
    h = make_harness(agent)
    # The patient was seen in room_1 a quarter of an hour ago: stale.
    seen = change("asserted", PATIENT_AT, -900.0, 0.9, "prior")
    h.send(topics.KNOWLEDGE_DELTA, delta(0.0, seen, snapshot=True), sender="knowledge")
    return h


def test_a_person_who_left_their_room_is_searched_for_in_the_same_region_first() -> None:
    h = ward_agent()
    plan(h, "p1", (GIVE,))
    [verify] = assigned(h)
    assert (verify.kind, verify.target, verify.places) == (VERIFY, PATIENT_AT, ("room_1",))
    h.send(topics.OBSERVATION_OUTCOME, outcome(verify, ObservationResult.REFUTED))
    [search] = assigned(h)[1:]
    # Sought by the patient's own predicate; ward_a (rooms 1 and 2) before ward_b (room 3).
    assert search.target == Fact("at", ("patient_1", "?"))
    assert (search.places, search.fallback) == (("room_1", "room_2"), ("room_3",))
    h.at(5.0)
    knowledge(h, change("asserted", Fact("at", ("patient_1", "room_2")), 5.0))
    assert withdrawn(h) == [search.obs_id]


def test_a_person_nobody_has_seen_is_searched_for_everywhere_they_can_be() -> None:
    h = ward_agent()
    waiting = TaskStep("p1.3", "give", ("med_1", "patient_1", "?"), missing=("patient_1",))
    h.send(topics.OBSERVATION_NEED, need(waiting, None, "patient_1"))
    [search] = assigned(h)
    assert search.target == Fact("at", ("patient_1", "?")) and search.blocking
    # Only rooms hold patients: the cabinet is no candidate.
    assert (search.places, search.fallback) == (("room_1", "room_2", "room_3"), ())


def test_algorithm_1_searches_for_an_unknown_object_by_its_own_predicate() -> None:
    h = ward_agent()
    # Nobody knows where the medicine is, and the plan's last step waits for the patient.
    take = TaskStep(
        "p1.1",
        "take",
        ("med_1", "cabinet_1"),
        (Fact("stored", ("med_1", "cabinet_1")),),
        target_place="cabinet_1",
    )
    waiting = TaskStep("p1.3", "give", ("med_1", "patient_2", "?"), missing=("patient_2",))
    plan(h, "p1", (take, waiting))
    assert summary(assigned(h)) == [
        ("search", "stored(med_1, ?)", "p1.1", False),
        ("search", "at(patient_2, ?)", "p1.3", False),
    ]
    assert assigned(h)[0].places == ("cabinet_1",)
