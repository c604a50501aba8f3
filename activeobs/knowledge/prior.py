"""The knowledge a run starts with: the scenario's prior facts."""

from __future__ import annotations

from activeobs.domain.facts import on
from activeobs.knowledge.base import KnowledgeBase, Source
from activeobs.knowledge.decay import DecayModel, ExponentialDecay
from activeobs.scenario.schema import Scenario


def from_scenario_prior(scenario: Scenario, decay: DecayModel | None = None) -> KnowledgeBase:
    """A knowledge base holding on(book, place) for each prior fact, observed `age_s` before
    t = 0 (so at t = -age_s) with its confidence. Decay defaults to the scenario's half-lives.
    """
    base = KnowledgeBase(decay or ExponentialDecay.from_scenario(scenario.knowledge))
    # Oldest first, so that for a book with several prior facts the newest is believed.
    for fact in sorted(scenario.knowledge.prior, key=lambda f: (-f.age_s, f.book, f.place)):
        base.tell(
            on(fact.book, fact.place),
            t_s=0.0 - fact.age_s,  # 0.0 - 0.0 is 0.0, where -0.0 would print as "-0.0"
            source=Source.PRIOR,
            confidence=fact.confidence,
            reason="scenario prior",
        )
    return base
