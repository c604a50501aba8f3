"""The knowledge base: telling, denying, retracting, decay on read, staleness, the journal."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.domain.facts import Fact
from activeobs.knowledge.base import ChangeKind, KnowledgeBase, Source
from activeobs.knowledge.decay import ExponentialDecay, NoDecay
from tests.conftest import on

HALF_LIFE_S = 100.0
# No predicate is functional unless the caller says so: an object is on one place at a time.
FUNCTIONAL = {"on": 1}


def new_base() -> KnowledgeBase:
    decay = ExponentialDecay({"on": HALF_LIFE_S}, default_half_life_s=50.0)
    return KnowledgeBase(decay, FUNCTIONAL)


# -- telling and reading -----------------------------------------------------------------------


def test_tell_asserts_then_refreshes() -> None:
    kb = new_base()
    first = kb.tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.OBSERVED, confidence=0.9)
    assert [c.kind for c in first] == [ChangeKind.ASSERTED]
    again = kb.tell(on("book_1", "shelf_1"), t_s=50.0, source=Source.OBSERVED, confidence=0.8)
    assert [c.kind for c in again] == [ChangeKind.REFRESHED]
    belief = kb.belief(on("book_1", "shelf_1"))
    assert belief is not None
    assert (belief.observed_at_s, belief.initial_confidence, belief.holds) == (50.0, 0.8, True)
    assert len(kb) == 1


def test_functional_predicate_moves_the_book() -> None:
    kb = new_base()
    kb.tell(on("book_2", "shelf_2"), t_s=0.0, source=Source.PRIOR)
    changes = kb.tell(on("book_2", "shelf_3"), t_s=84.0, source=Source.OBSERVED)
    assert [(c.kind, c.fact) for c in changes] == [
        (ChangeKind.RETRACTED, on("book_2", "shelf_2")),
        (ChangeKind.ASSERTED, on("book_2", "shelf_3")),
    ]
    assert kb.belief(on("book_2", "shelf_2")) is None
    where = kb.value_of("on", ("book_2",))
    assert where is not None and where.fact == on("book_2", "shelf_3")
    assert len(kb) == 1


@pytest.mark.parametrize("functional", [None, {}, {"at": 1}], ids=["default", "empty", "other"])
def test_non_functional_predicate_keeps_several_values(functional: dict[str, int] | None) -> None:
    # There is no default functional predicate: `on` is functional only when it is given.
    kb = KnowledgeBase(NoDecay(), functional)
    assert dict(kb.functional) == (functional or {})
    kb.tell(on("book_2", "shelf_2"), t_s=0.0, source=Source.OBSERVED)
    changes = kb.tell(on("book_2", "shelf_3"), t_s=1.0, source=Source.OBSERVED)
    assert [c.kind for c in changes] == [ChangeKind.ASSERTED]  # nothing retracted
    assert len(kb) == 2
    with pytest.raises(ValueError, match="not functional"):
        kb.value_of("on", ("book_2",))


def test_a_functional_key_may_span_several_arguments() -> None:
    # in(item, box, slot) with a key of two: one slot per item and box.
    kb = KnowledgeBase(NoDecay(), {"in": 2})
    kb.tell(Fact("in", ("item_1", "box_1", "slot_1")), t_s=0.0, source=Source.OBSERVED)
    kb.tell(Fact("in", ("item_1", "box_2", "slot_1")), t_s=1.0, source=Source.OBSERVED)
    changes = kb.tell(Fact("in", ("item_1", "box_1", "slot_2")), t_s=2.0, source=Source.OBSERVED)
    assert [(c.kind, c.fact.args) for c in changes] == [
        (ChangeKind.RETRACTED, ("item_1", "box_1", "slot_1")),
        (ChangeKind.ASSERTED, ("item_1", "box_1", "slot_2")),
    ]
    assert len(kb) == 2
    where = kb.value_of("in", ("item_1", "box_2"))
    assert where is not None and where.fact.args[2] == "slot_1"


def test_a_functional_key_needs_an_argument() -> None:
    with pytest.raises(ValueError, match="needs >= 1 argument"):
        KnowledgeBase(NoDecay(), {"on": 0})


def test_value_of_checks_key_length() -> None:
    with pytest.raises(ValueError, match="1 argument"):
        new_base().value_of("on", ("book_2", "shelf_2"))


def test_tell_not_records_negative_knowledge_and_retracts() -> None:
    kb = new_base()
    kb.tell(on("book_2", "shelf_2"), t_s=0.0, source=Source.PRIOR, confidence=0.9)
    changes = kb.tell_not(on("book_2", "shelf_2"), t_s=84.0, source=Source.OBSERVED, reason="scan")
    assert [c.kind for c in changes] == [ChangeKind.RETRACTED, ChangeKind.DENIED]
    assert kb.belief(on("book_2", "shelf_2")) is None
    assert kb.confidence(on("book_2", "shelf_2"), 90.0) == 0.0
    negative = kb.negative(on("book_2", "shelf_2"))
    assert negative is not None
    assert (negative.holds, negative.observed_at_s, negative.source) == (
        False,
        84.0,
        Source.OBSERVED,
    )
    assert kb.negatives() == [negative]


def test_seeing_a_fact_again_voids_negative_knowledge() -> None:
    kb = new_base()
    kb.tell_not(on("book_2", "shelf_2"), t_s=10.0, source=Source.OBSERVED)
    kb.tell(on("book_2", "shelf_2"), t_s=20.0, source=Source.OBSERVED)
    assert kb.negative(on("book_2", "shelf_2")) is None
    assert kb.belief(on("book_2", "shelf_2")) is not None


def test_older_observations_do_not_override_newer_ones() -> None:
    kb = new_base()
    kb.tell(on("book_2", "shelf_3"), t_s=100.0, source=Source.OBSERVED)
    assert kb.tell(on("book_2", "shelf_2"), t_s=90.0, source=Source.OBSERVED) == []
    assert kb.tell_not(on("book_2", "shelf_3"), t_s=90.0, source=Source.OBSERVED) == []
    assert kb.retract(on("book_2", "shelf_3"), t_s=90.0, reason="late") == []
    kb.tell_not(on("book_1", "shelf_1"), t_s=100.0, source=Source.OBSERVED)
    assert kb.tell(on("book_1", "shelf_1"), t_s=50.0, source=Source.OBSERVED) == []
    where = kb.value_of("on", ("book_2",))
    assert where is not None and where.fact == on("book_2", "shelf_3")


def test_retract_without_negative_knowledge() -> None:
    kb = new_base()
    kb.tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.OBSERVED)
    changes = kb.retract(on("book_1", "shelf_1"), t_s=5.0, reason="fetch failed")
    assert [(c.kind, c.source, c.reason) for c in changes] == [
        (ChangeKind.RETRACTED, Source.INFERRED, "fetch failed")
    ]
    assert kb.negative(on("book_1", "shelf_1")) is None
    assert kb.retract(on("book_1", "shelf_1"), t_s=6.0, reason="again") == []
    assert len(kb) == 0


def test_confidence_decays_on_read() -> None:
    kb = new_base()
    kb.tell(on("book_1", "shelf_1"), t_s=-100.0, source=Source.PRIOR, confidence=0.8)
    assert kb.confidence(on("book_1", "shelf_1"), -100.0) == pytest.approx(0.8)
    assert kb.confidence(on("book_1", "shelf_1"), 0.0) == pytest.approx(0.4)
    assert kb.confidence(on("book_1", "shelf_1"), 100.0) == pytest.approx(0.2)
    assert kb.confidence(on("book_9", "shelf_1"), 0.0) == 0.0  # unknown


@pytest.mark.parametrize("bad", [-0.01, 1.01, math.nan])
def test_confidence_outside_unit_interval_is_rejected(bad: float) -> None:
    with pytest.raises(ValueError, match="confidence"):
        new_base().tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.OBSERVED, confidence=bad)


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_non_finite_times_are_rejected(bad: float) -> None:
    kb = new_base()
    with pytest.raises(ValueError, match="finite"):
        kb.tell(on("book_1", "shelf_1"), t_s=bad, source=Source.OBSERVED)
    with pytest.raises(ValueError, match="finite"):
        kb.confidence(on("book_1", "shelf_1"), bad)


def test_a_decay_model_that_leaves_the_unit_interval_is_an_error() -> None:
    class Broken:
        def confidence(self, initial: float, age_s: float, predicate: str) -> float:
            return 1.5

        def age_at_threshold(self, initial: float, threshold: float, predicate: str) -> None:
            return None

    kb = KnowledgeBase(Broken(), FUNCTIONAL)
    kb.tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.OBSERVED)
    with pytest.raises(ValueError, match="outside"):
        kb.confidence(on("book_1", "shelf_1"), 1.0)


def test_beliefs_are_sorted() -> None:
    kb = new_base()
    for book in ["book_3", "book_1", "book_2"]:
        kb.tell(on(book, "shelf_1"), t_s=0.0, source=Source.OBSERVED)
    assert [b.fact.args[0] for b in kb.beliefs()] == ["book_1", "book_2", "book_3"]


def test_values_are_normalized_before_they_are_journaled() -> None:
    kb = new_base()
    kb.tell(on("book_1", "shelf_1"), t_s=3, source="observed", confidence=1)  # type: ignore[arg-type]
    (change,) = kb.history()
    assert type(change.t_s) is float and type(change.confidence) is float
    assert change.source is Source.OBSERVED
    assert json.dumps(kb.to_records()) == (
        '[{"kind": "asserted", "fact": {"predicate": "on", "args": ["book_1", "shelf_1"]}, '
        '"t_s": 3.0, "source": "observed", "reason": "", "confidence": 1.0}]'
    )


# -- staleness ---------------------------------------------------------------------------------


def test_crossing_time_follows_the_decay() -> None:
    kb = new_base()
    kb.tell(on("book_1", "shelf_1"), t_s=10.0, source=Source.OBSERVED, confidence=0.8)
    assert kb.crossing_s(on("book_1", "shelf_1"), 0.4) == pytest.approx(10.0 + HALF_LIFE_S)
    assert kb.crossing_s(on("book_9", "shelf_1"), 0.4) is None


def test_due_crossings_reports_each_observation_once() -> None:
    kb = new_base()
    fact = on("book_1", "shelf_1")
    kb.tell(fact, t_s=0.0, source=Source.OBSERVED, confidence=0.8)  # below 0.4 after 100 s
    assert kb.due_crossings(99.0, 0.4) == []
    assert kb.due_crossings(100.0, 0.4) == [fact]
    assert kb.due_crossings(500.0, 0.4) == []  # reported already
    kb.tell(fact, t_s=500.0, source=Source.OBSERVED, confidence=0.8)  # re-armed
    assert kb.due_crossings(599.0, 0.4) == []
    assert kb.due_crossings(600.0, 0.4) == [fact]


def test_due_crossings_skips_retracted_and_refreshed_beliefs() -> None:
    kb = new_base()
    gone, refreshed = on("book_1", "shelf_1"), on("book_2", "shelf_2")
    kb.tell(gone, t_s=0.0, source=Source.OBSERVED, confidence=0.8)
    kb.tell(refreshed, t_s=0.0, source=Source.OBSERVED, confidence=0.8)
    kb.due_crossings(0.0, 0.4)  # schedule both for this threshold
    kb.tell_not(gone, t_s=50.0, source=Source.OBSERVED)
    kb.tell(refreshed, t_s=90.0, source=Source.OBSERVED, confidence=0.8)
    assert kb.due_crossings(150.0, 0.4) == []
    assert kb.due_crossings(190.0, 0.4) == [refreshed]


def test_due_crossings_orders_by_crossing_time_and_keeps_thresholds_apart() -> None:
    kb = new_base()
    kb.tell(on("book_1", "shelf_1"), t_s=0.0, source=Source.OBSERVED, confidence=0.9)
    kb.tell(on("book_2", "shelf_1"), t_s=0.0, source=Source.OBSERVED, confidence=0.5)
    assert kb.due_crossings(1e4, 0.6) == [on("book_2", "shelf_1"), on("book_1", "shelf_1")]
    assert kb.due_crossings(1e4, 0.3) == [on("book_2", "shelf_1"), on("book_1", "shelf_1")]
    assert kb.due_crossings(1e4, 0.6) == []


def test_due_crossings_heap_stays_bounded_under_refreshes() -> None:
    kb = new_base()
    fact = on("book_1", "shelf_1")
    kb.due_crossings(0.0, 0.4)
    for i in range(1000):
        kb.tell(fact, t_s=float(i), source=Source.OBSERVED, confidence=0.8)
    assert len(kb._heaps[0.4]) <= 2 * len(kb) + 65
    assert kb.due_crossings(1e6, 0.4) == [fact]


# -- persistence -------------------------------------------------------------------------------


def test_records_round_trip_through_json() -> None:
    kb = new_base()
    kb.tell(on("book_2", "shelf_2"), t_s=-900.0, source=Source.PRIOR, confidence=0.9)
    kb.tell(on("book_2", "shelf_3"), t_s=84.0, source=Source.OBSERVED)
    kb.tell_not(on("book_3", "shelf_3"), t_s=84.0, source=Source.OBSERVED, reason="covered")
    records = json.loads(json.dumps(kb.to_records()))
    rebuilt = KnowledgeBase.from_records(records, kb.decay, kb.functional)
    assert rebuilt.functional == kb.functional
    assert rebuilt.beliefs() == kb.beliefs()
    assert rebuilt.negatives() == kb.negatives()
    assert rebuilt.history() == kb.history()
    assert rebuilt.to_records() == kb.to_records()


def test_inconsistent_records_are_rejected() -> None:
    record = {
        "kind": "retracted",
        "fact": {"predicate": "on", "args": ["book_1", "shelf_1"]},
        "t_s": 0.0,
        "source": "observed",
    }
    with pytest.raises(ValueError, match="inconsistent"):
        KnowledgeBase.from_records([record], NoDecay())
    with pytest.raises(ValueError, match="bad knowledge records"):
        KnowledgeBase.from_records([{**record, "kind": "forgotten"}], NoDecay())


# -- invariants over random histories ----------------------------------------------------------

BOOKS = ("book_1", "book_2", "book_3")
PLACES = ("shelf_1", "shelf_2", "table_1")
ALL_FACTS = tuple(on(b, p) for b in BOOKS for p in PLACES)
THRESHOLD = 0.5

operation = st.one_of(
    st.tuples(
        st.sampled_from(["tell", "tell_not"]),
        st.sampled_from(ALL_FACTS),
        st.floats(min_value=0.0, max_value=1.0),
        st.floats(min_value=-20.0, max_value=0.0),  # how late the report is
    ),
    st.tuples(st.just("retract"), st.sampled_from(ALL_FACTS), st.just(0.0), st.just(0.0)),
    st.tuples(st.just("advance"), st.just(ALL_FACTS[0]), st.floats(0.0, 300.0), st.just(0.0)),
    st.tuples(st.just("due"), st.just(ALL_FACTS[0]), st.just(0.0), st.just(0.0)),
)


@dataclass
class Reference:
    """What due_crossings must report: believed, armed (not yet reported) and crossed."""

    armed: set[Fact] = field(default_factory=set)

    def expected_due(self, kb: KnowledgeBase, now_s: float) -> list[Fact]:
        due = []
        for fact in self.armed:
            crossing = kb.crossing_s(fact, THRESHOLD)
            if kb.belief(fact) is not None and crossing is not None and crossing <= now_s:
                due.append((crossing, fact))
        return [fact for _, fact in sorted(due)]


@settings(max_examples=80, deadline=None)
@given(ops=st.lists(operation, max_size=40))
def test_invariants_over_random_histories(ops: list[tuple[str, Fact, float, float]]) -> None:
    kb = new_base()
    reference = Reference()
    now_s = 0.0
    for name, fact, value, lateness_s in ops:
        before = {f: kb.confidence(f, now_s) for f in ALL_FACTS}
        observed: Fact | None = None
        if name == "advance":
            now_s += value
        elif name == "tell":
            changes = kb.tell(
                fact, t_s=now_s + lateness_s, source=Source.OBSERVED, confidence=value
            )
            observed = fact if changes else None
        elif name == "tell_not":
            kb.tell_not(fact, t_s=now_s + lateness_s, source=Source.OBSERVED, confidence=value)
        elif name == "retract":
            kb.retract(fact, t_s=now_s, reason="test")
        else:
            expected = reference.expected_due(kb, now_s)
            assert kb.due_crossings(now_s, THRESHOLD) == expected
            reference.armed -= set(expected)
        if observed is not None:
            reference.armed.add(observed)
        for f in ALL_FACTS:
            confidence = kb.confidence(f, now_s)
            assert 0.0 <= confidence <= 1.0
            if f != observed:
                # Without an observation of f, its confidence never goes up.
                assert confidence <= before[f] + 1e-12
            assert not (kb.belief(f) is not None and kb.negative(f) is not None)
        for book in BOOKS:
            assert sum(kb.belief(on(book, p)) is not None for p in PLACES) <= 1
    records = json.loads(json.dumps(kb.to_records()))
    rebuilt = KnowledgeBase.from_records(records, kb.decay, kb.functional)
    assert rebuilt.beliefs() == kb.beliefs()
    assert rebuilt.negatives() == kb.negatives()
