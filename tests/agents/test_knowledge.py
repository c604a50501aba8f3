"""The knowledge management agent: evidence in, every change out, staleness flagged once."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.agents.knowledge import KnowledgeAgent
from activeobs.agents.knowledge_view import KnowledgeView
from activeobs.domain.facts import Fact
from activeobs.knowledge.base import KnowledgeBase, Source
from activeobs.knowledge.decay import ExponentialDecay
from activeobs.robot.skills import MarkerSighting, ScanReport
from activeobs.runtime import topics
from activeobs.runtime.messages import KnowledgeDelta, KnowledgeUpdate, StaleFact
from activeobs.world.pose import Pose2D
from tests.agents.conftest import Harness, library, locators_of, make_harness, ward
from tests.conftest import on

HALF_LIFE_S = 100.0
THRESHOLD = 0.6
# 1.0 * 2 ** (-age / 100) < 0.6 from this age on.
CROSSING_S = HALF_LIFE_S * math.log2(1.0 / THRESHOLD)
WATCHED = ("book_1", "book_2", "book_3")
MARKERS = {"book_1": 1, "book_2": 2, "book_3": 3, "book_9": 9, "visitor": 40}
# The library's books, and book_9, a book of the catalogue that no task asks for.
LOCATORS = locators_of(library(), "book_9")
# As a run builds its base: an object is at one place at a time, by its observable predicate.
FUNCTIONAL = {"on": 1}


def decay() -> ExponentialDecay:
    return ExponentialDecay({"on": HALF_LIFE_S}, HALF_LIFE_S)


def make(kb: KnowledgeBase) -> Harness:
    agent = KnowledgeAgent(
        kb,
        threshold=THRESHOLD,
        locators=LOCATORS,
        watched_objects=WATCHED,
        sighting_confidence=0.9,
        absence_confidence=0.8,
    )
    return make_harness(agent)


def base_of(h: Harness) -> KnowledgeBase:
    assert isinstance(h.agent, KnowledgeAgent)
    return h.agent.kb


def library_kb() -> KnowledgeBase:
    kb = KnowledgeBase(decay(), FUNCTIONAL)
    kb.tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.PRIOR, confidence=0.95)
    kb.tell(on("book_2", "shelf_2"), t_s=-900.0, source=Source.PRIOR, confidence=0.9)
    kb.tell(on("book_9", "shelf_3"), t_s=0.0, source=Source.PRIOR)  # not a watched book
    kb.tell_not(on("book_3", "shelf_4"), t_s=-10.0, source=Source.OBSERVED, confidence=0.7)
    return kb


def scan(t_s: float, seen: dict[str, str], covered: tuple[str, ...]) -> KnowledgeUpdate:
    sightings = tuple(MarkerSighting(MARKERS[b], b, p) for b, p in sorted(seen.items()))
    report = ScanReport(t_s, Pose2D(0.0, 0.0), sightings, covered)
    return KnowledgeUpdate(t_s, "scan", scan=report)


def deltas(h: Harness) -> list[KnowledgeDelta]:
    return [d for d in h.published(topics.KNOWLEDGE_DELTA) if isinstance(d, KnowledgeDelta)]


def kinds(d: KnowledgeDelta) -> list[tuple[str, str]]:
    return [(c.kind, str(c.fact)) for c in d.changes]


def stale(h: Harness) -> list[StaleFact]:
    return [s for s in h.published(topics.KNOWLEDGE_STALE) if isinstance(s, StaleFact)]


def test_the_first_delta_is_a_snapshot_of_the_whole_base() -> None:
    h = make(library_kb())
    published = deltas(h)
    assert len(published) == 1
    first = published[0]
    assert first.snapshot
    assert kinds(first) == [
        ("asserted", "on(book_1, shelf_1)"),
        ("asserted", "on(book_2, shelf_2)"),
        ("asserted", "on(book_9, shelf_3)"),
        ("denied", "on(book_3, shelf_4)"),
    ]
    by_fact = {c.fact: c for c in first.changes}
    old = by_fact[on("book_2", "shelf_2")]
    assert (old.source, old.t_s, old.confidence) == ("prior", -900.0, 0.9)
    assert by_fact[on("book_3", "shelf_4")].confidence == 0.7


def test_a_scan_asserts_denies_and_moves_a_book_to_one_place() -> None:
    h = make(library_kb())
    h.at(10.0)
    h.send(
        topics.KNOWLEDGE_UPDATE,
        scan(10.0, {"book_2": "shelf_3"}, covered=("shelf_2", "shelf_3")),
    )
    published = deltas(h)
    assert len(published) == 2 and not published[1].snapshot
    assert kinds(published[1]) == [
        # Seen on shelf_3: the belief that it is on shelf_2 goes (one place per book).
        ("retracted", "on(book_2, shelf_2)"),
        ("asserted", "on(book_2, shelf_3)"),
        # shelf_2 covered and empty: every watched book is recorded as not there.
        ("denied", "on(book_1, shelf_2)"),
        ("denied", "on(book_2, shelf_2)"),
        ("denied", "on(book_3, shelf_2)"),
        # shelf_3 covered: the watched books not seen, and the unwatched book believed there.
        ("denied", "on(book_1, shelf_3)"),
        ("denied", "on(book_3, shelf_3)"),
        ("retracted", "on(book_9, shelf_3)"),
        ("denied", "on(book_9, shelf_3)"),
    ]
    changes = published[1].changes
    assert {c.confidence for c in changes if c.kind == "asserted"} == {0.9}
    assert {c.confidence for c in changes if c.kind == "denied"} == {0.8}
    assert all(c.t_s == 10.0 for c in changes)
    # shelf_1 was not covered: what is believed about it is untouched.
    assert all(c.fact.args[1] != "shelf_1" for c in changes)
    kb = base_of(h)
    belief = kb.value_of("on", ("book_2",))
    assert belief is not None and belief.fact == on("book_2", "shelf_3")
    assert kb.belief(on("book_1", "shelf_1")) is not None


def test_an_unwatched_book_is_denied_only_where_it_was_believed() -> None:
    h = make(library_kb())
    h.at(10.0)
    h.send(topics.KNOWLEDGE_UPDATE, scan(10.0, {"book_9": "shelf_1"}, covered=()))
    assert kinds(deltas(h)[-1]) == [
        ("retracted", "on(book_9, shelf_3)"),
        ("asserted", "on(book_9, shelf_1)"),
    ]
    # book_9 is known to be on shelf_1 now: a scan of shelf_3 says nothing about it.
    h.at(20.0)
    h.send(topics.KNOWLEDGE_UPDATE, scan(20.0, {}, covered=("shelf_3",)))
    assert kinds(deltas(h)[-1]) == [
        ("denied", "on(book_1, shelf_3)"),
        ("denied", "on(book_2, shelf_3)"),
        ("denied", "on(book_3, shelf_3)"),
    ]


def test_task_effects_are_applied_and_published_in_order() -> None:
    h = make(library_kb())
    h.at(5.0)
    update = KnowledgeUpdate(
        5.0,
        "fetched book_1 from shelf_1",
        asserted=(Fact("holding", ("book_1",)),),
        retracted=(on("book_1", "shelf_1"),),
    )
    h.send(topics.KNOWLEDGE_UPDATE, update)
    assert kinds(deltas(h)[-1]) == [
        ("retracted", "on(book_1, shelf_1)"),
        ("asserted", "holding(book_1)"),
    ]
    h.send(
        topics.KNOWLEDGE_UPDATE,
        KnowledgeUpdate(6.0, "fetch failed", denied=(on("book_9", "shelf_3"),)),
    )
    assert kinds(deltas(h)[-1]) == [
        ("retracted", "on(book_9, shelf_3)"),
        ("denied", "on(book_9, shelf_3)"),
    ]


def test_evidence_older_than_what_is_known_publishes_nothing() -> None:
    h = make(library_kb())
    before = len(deltas(h))
    # book_1 was seen on shelf_1 at t = 0; a claim from t = -50 that it is elsewhere is older.
    h.send(topics.KNOWLEDGE_UPDATE, KnowledgeUpdate(-50.0, "old", asserted=(on("book_1", "x"),)))
    assert len(deltas(h)) == before


def test_stale_fires_once_at_the_crossing_and_again_only_after_a_reobservation() -> None:
    kb = KnowledgeBase(decay(), FUNCTIONAL)
    kb.tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.OBSERVED)
    h = make(kb)
    h.at(CROSSING_S - 0.5)
    assert stale(h) == []
    h.at(CROSSING_S + 0.5)
    flagged = stale(h)
    assert [s.fact for s in flagged] == [on("book_1", "shelf_1")]
    assert flagged[0].t_s == CROSSING_S + 0.5
    assert 0.59 < flagged[0].confidence < THRESHOLD
    for t_s in (CROSSING_S + 1.0, 150.0, 200.0):
        h.at(t_s)
    assert len(stale(h)) == 1  # once per observation, not on every tick below the threshold
    h.send(
        topics.KNOWLEDGE_UPDATE, KnowledgeUpdate(200.0, "seen", asserted=(on("book_1", "shelf_1"),))
    )
    h.at(200.0 + CROSSING_S - 0.5)
    assert len(stale(h)) == 1
    h.at(200.0 + CROSSING_S + 0.5)
    assert len(stale(h)) == 2


def test_a_retracted_belief_never_goes_stale() -> None:
    kb = KnowledgeBase(decay(), FUNCTIONAL)
    kb.tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.OBSERVED)
    kb.tell(on("book_2", "shelf_2"), t_s=0.0, source=Source.OBSERVED)
    h = make(kb)
    h.send(
        topics.KNOWLEDGE_UPDATE, KnowledgeUpdate(1.0, "gone", retracted=(on("book_1", "shelf_1"),))
    )
    h.at(CROSSING_S + 1.0)
    assert [s.fact for s in stale(h)] == [on("book_2", "shelf_2")]


def test_a_marker_of_something_no_predicate_locates_changes_nothing() -> None:
    h = make(library_kb())
    before = len(deltas(h))
    h.at(10.0)
    h.send(topics.KNOWLEDGE_UPDATE, scan(10.0, {"visitor": "shelf_1"}, covered=()))
    assert len(deltas(h)) == before
    assert all("visitor" not in b.fact.args for b in base_of(h).beliefs())


# --- another domain ---------------------------------------------------------------------------

WARD_LOCATORS = locators_of(ward())


def stored(med: str, cabinet: str) -> Fact:
    return Fact("stored", (med, cabinet))


def ward_agent() -> Harness:
    """The ward: medicine is stored(med, cabinet), a patient is at(patient, room)."""
    kb = KnowledgeBase(decay(), {"stored": 1, "at": 1})
    kb.tell(stored("med_1", "cabinet_1"), t_s=0.0, source=Source.PRIOR, confidence=0.95)
    kb.tell(Fact("at", ("patient_1", "room_1")), t_s=0.0, source=Source.PRIOR, confidence=0.9)
    agent = KnowledgeAgent(
        kb, threshold=THRESHOLD, locators=WARD_LOCATORS, watched_objects=("med_1", "patient_1")
    )
    return make_harness(agent)


def ward_scan(t_s: float, seen: dict[str, str], covered: tuple[str, ...]) -> KnowledgeUpdate:
    markers = {"med_1": 1, "patient_1": 2}
    sightings = tuple(MarkerSighting(markers[o], o, p) for o, p in sorted(seen.items()))
    return KnowledgeUpdate(t_s, "scan", scan=ScanReport(t_s, Pose2D(0.0, 0.0), sightings, covered))


def test_sightings_become_the_fact_of_each_objects_own_predicate() -> None:
    assert {o: WARD_LOCATORS[o].predicate for o in ("med_1", "patient_1")} == {
        "med_1": "stored",
        "patient_1": "at",
    }
    h = ward_agent()
    h.at(10.0)
    h.send(
        topics.KNOWLEDGE_UPDATE,
        ward_scan(10.0, {"med_1": "cabinet_1", "patient_1": "room_2"}, covered=("room_1",)),
    )
    changes = kinds(deltas(h)[-1])
    # The patient walked: at() is functional in the patient, so room_1 goes before room_2.
    seen = [c for c in changes if c[0] in ("refreshed", "asserted", "retracted")]
    assert seen == [
        ("refreshed", "stored(med_1, cabinet_1)"),
        ("retracted", "at(patient_1, room_1)"),
        ("asserted", "at(patient_1, room_2)"),
    ]
    # room_1 was covered without the patient in it.
    assert ("denied", "at(patient_1, room_1)") in changes
    kb = base_of(h)
    patient = kb.value_of("at", ("patient_1",))
    medicine = kb.value_of("stored", ("med_1",))
    assert patient is not None and patient.fact == Fact("at", ("patient_1", "room_2"))
    assert medicine is not None and medicine.observed_at_s == 10.0
    # Each replica places both, each by its own predicate.
    view = KnowledgeView(decay(), WARD_LOCATORS)
    for published in deltas(h):
        view.apply(published)
    assert (view.place_of("patient_1"), view.place_of("med_1")) == ("room_2", "cabinet_1")


# --- replicas ---------------------------------------------------------------------------------

BOOKS = ("book_1", "book_2", "book_3", "book_9")
PLACES = ("shelf_1", "shelf_2", "shelf_3")

evidence = st.one_of(
    st.tuples(
        st.just("scan"),
        st.dictionaries(st.sampled_from(BOOKS), st.sampled_from(PLACES), max_size=3),
        st.lists(st.sampled_from(PLACES), max_size=3, unique=True),
    ),
    st.tuples(
        st.sampled_from(["asserted", "denied", "retracted"]),
        st.sampled_from(BOOKS),
        st.sampled_from(PLACES),
    ),
)


@settings(max_examples=60, deadline=None)
@given(steps=st.lists(st.tuples(st.floats(0.0, 30.0), evidence), max_size=8))
def test_a_replica_replaying_the_deltas_agrees_with_the_base(
    steps: list[tuple[float, tuple[object, object, object]]],
) -> None:
    h = make(library_kb())
    t_s = 0.0
    for dt_s, item in steps:
        t_s += dt_s
        h.at(t_s)
        what, a, b = item
        if what == "scan":
            assert isinstance(a, dict) and isinstance(b, list)
            update = scan(t_s, a, tuple(b))
        else:
            assert isinstance(a, str) and isinstance(b, str)
            facts = (on(a, b),)
            if what == "asserted":
                update = KnowledgeUpdate(t_s, "effect", asserted=facts)
            elif what == "denied":
                update = KnowledgeUpdate(t_s, "effect", denied=facts)
            else:
                update = KnowledgeUpdate(t_s, "effect", retracted=facts)
        h.send(topics.KNOWLEDGE_UPDATE, update)
    view = KnowledgeView(decay(), LOCATORS)
    for published in deltas(h):
        view.apply(published)
    kb = base_of(h)
    for book in BOOKS:
        for place in PLACES:
            fact = on(book, place)
            assert view.belief(fact) == kb.belief(fact)
            absent_in_kb = kb.negative(fact) is not None and kb.belief(fact) is None
            assert view.known_absent(fact, t_s, 0.0) == absent_in_kb
