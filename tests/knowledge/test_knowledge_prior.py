"""Initial knowledge from the default library scenario (`initial_knowledge` of a run)."""

from __future__ import annotations

import pytest

from activeobs.domain.facts import Fact
from activeobs.experiments.run import RunContext, initial_knowledge
from activeobs.knowledge import KnowledgeBase, Source
from activeobs.scenario import Scenario
from activeobs.scenario.schema import PriorFact
from activeobs.schemes import get_scheme
from tests.conftest import on


def knowledge_of(
    scenario: Scenario, scheme: str = "active", truth: dict[str, str | None] | None = None
) -> KnowledgeBase:
    return initial_knowledge(scenario, get_scheme(scheme), RunContext(scenario), truth or {})


def test_library_prior_beliefs_and_their_staleness(library_scenario: Scenario) -> None:
    kb = knowledge_of(library_scenario)
    assert dict(kb.functional) == {"on": 1}  # given by the domain's locating predicate
    beliefs = [b for b in kb.beliefs() if b.fact.predicate == "on"]
    assert [b.fact for b in beliefs] == [
        on("book_1", "shelf_1"),
        on("book_2", "shelf_2"),
        on("book_3", "shelf_3"),
    ]
    assert {b.source for b in beliefs} == {Source.PRIOR}
    book_2 = kb.belief(on("book_2", "shelf_2"))
    assert book_2 is not None and book_2.observed_at_s == -900.0
    # 0.9 seen 900 s ago with a 600 s half-life: 0.9 * 2 ** -1.5.
    assert kb.confidence(on("book_2", "shelf_2"), 0.0) == pytest.approx(0.9 * 2**-1.5)
    assert kb.confidence(on("book_1", "shelf_1"), 0.0) == pytest.approx(0.95)
    threshold = library_scenario.knowledge.threshold
    # Books 2 and 3 start stale (they need pi_o), book 1 is fresh.
    assert kb.due_crossings(0.0, threshold) == [on("book_2", "shelf_2"), on("book_3", "shelf_3")]


def test_the_robots_own_facts_never_go_stale(library_scenario: Scenario) -> None:
    kb = knowledge_of(library_scenario)
    hand_empty = kb.belief(Fact("hand-empty", ()))
    assert hand_empty is not None and hand_empty.source is Source.INFERRED
    assert kb.confidence(hand_empty.fact, 1e9) == 1.0
    assert kb.crossing_s(hand_empty.fact, library_scenario.knowledge.threshold) is None


def test_the_newest_prior_fact_of_a_book_wins(library_scenario: Scenario) -> None:
    prior = (
        PriorFact(fact="on(book_1, shelf_4)", confidence=0.9, age_s=10.0),
        PriorFact(fact="on(book_1, shelf_1)", confidence=0.9, age_s=500.0),
    )
    knowledge = library_scenario.knowledge.model_copy(
        update={"prior": prior, "half_life_s": {"on": 100.0}}
    )
    kb = knowledge_of(library_scenario.model_copy(update={"knowledge": knowledge}))
    where = kb.value_of("on", ("book_1",))
    assert where is not None and where.fact == on("book_1", "shelf_4")
    assert kb.belief(on("book_1", "shelf_1")) is None
    # The scenario's half-life is used: seen 10 s before the start, 100 s later it is halved.
    assert kb.confidence(where.fact, 90.0) == pytest.approx(0.45)


def test_a_scheme_reading_ground_truth_ignores_the_prior(library_scenario: Scenario) -> None:
    truth: dict[str, str | None] = {"book_1": "table_1", "book_2": "shelf_3", "book_3": None}
    kb = knowledge_of(library_scenario, "oracle", truth)
    located = sorted(b.fact for b in kb.beliefs() if b.fact.predicate == "on")
    assert located == [on("book_1", "table_1"), on("book_2", "shelf_3")]
    assert all(b.source is Source.INFERRED for b in kb.beliefs())
