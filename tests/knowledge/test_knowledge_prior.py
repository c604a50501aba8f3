"""Prior knowledge from the default library scenario."""

from __future__ import annotations

import pytest

from activeobs.domain.facts import on
from activeobs.knowledge import NoDecay, Source, from_scenario_prior
from activeobs.scenario import Scenario
from activeobs.scenario.schema import PriorFact


def test_library_prior_beliefs_and_their_staleness(library_scenario: Scenario) -> None:
    kb = from_scenario_prior(library_scenario)
    facts = [b.fact for b in kb.beliefs()]
    assert facts == [on("book_1", "shelf_1"), on("book_2", "shelf_2"), on("book_3", "shelf_3")]
    assert {b.source for b in kb.beliefs()} == {Source.PRIOR}
    book_2 = kb.belief(on("book_2", "shelf_2"))
    assert book_2 is not None and book_2.observed_at_s == -900.0
    # 0.9 seen 900 s ago with a 600 s half-life: 0.9 * 2 ** -1.5.
    assert kb.confidence(on("book_2", "shelf_2"), 0.0) == pytest.approx(0.9 * 2**-1.5)
    assert kb.confidence(on("book_1", "shelf_1"), 0.0) == pytest.approx(0.95)
    threshold = library_scenario.knowledge.threshold
    # Books 2 and 3 start stale (they need pi_o), book 1 is fresh.
    assert kb.due_crossings(0.0, threshold) == [on("book_2", "shelf_2"), on("book_3", "shelf_3")]


def test_the_newest_prior_fact_of_a_book_wins(library_scenario: Scenario) -> None:
    prior = (
        PriorFact(book="book_1", place="shelf_4", confidence=0.9, age_s=10.0),
        PriorFact(book="book_1", place="shelf_1", confidence=0.9, age_s=500.0),
    )
    scenario = library_scenario.model_copy(
        update={"knowledge": library_scenario.knowledge.model_copy(update={"prior": prior})}
    )
    kb = from_scenario_prior(scenario, NoDecay())
    where = kb.value_of("on", ("book_1",))
    assert where is not None and where.fact == on("book_1", "shelf_4")
    assert kb.confidence(where.fact, 1e6) == 0.9  # the decay model passed in is used
