"""A read-only replica of the knowledge base, kept by every agent that reads knowledge.

The knowledge management agent owns the base and publishes each change; a replica replays the
changes in order into a private `KnowledgeBase`, so it answers the same questions with no
request on the bus. Confidence is computed from the clock time passed in. Where an object is
comes from the domain's observable predicate for it (`locators`: object -> predicate).
"""

from __future__ import annotations

from collections.abc import Mapping

from activeobs.domain.facts import Fact
from activeobs.domain.specs import Observable
from activeobs.knowledge.base import Belief, KnowledgeBase, Source
from activeobs.knowledge.decay import DecayModel
from activeobs.runtime.messages import BeliefChange, KnowledgeDelta
from activeobs.schemes.base import Confidence


class KnowledgeView(Confidence):
    def __init__(self, decay: DecayModel, locators: Mapping[str, Observable]) -> None:
        functional = {o.predicate: 1 for o in locators.values()}
        self._kb = KnowledgeBase(decay, functional)
        self._locators = locators
        self.synced = False

    def apply(self, delta: KnowledgeDelta) -> None:
        for change in delta.changes:
            self._replay(change)
        self.synced = True

    def _replay(self, change: BeliefChange) -> None:
        source = Source(change.source)
        if change.kind in ("asserted", "refreshed"):
            self._kb.tell(change.fact, t_s=change.t_s, source=source, confidence=change.confidence)
        elif change.kind == "denied":
            self._kb.tell_not(
                change.fact, t_s=change.t_s, source=source, confidence=change.confidence
            )
        elif change.kind == "retracted":
            self._kb.retract(change.fact, t_s=change.t_s, reason=change.reason)
        else:
            raise ValueError(f"unknown knowledge change kind {change.kind!r}")

    # --- questions ----------------------------------------------------------------------------

    def believed(self, fact: Fact) -> bool:
        return self._kb.belief(fact) is not None

    def belief(self, fact: Fact) -> Belief | None:
        return self._kb.belief(fact)

    def confidence(self, fact: Fact, now_s: float) -> float:
        return self._kb.confidence(fact, now_s)

    def locator(self, obj: str) -> Observable | None:
        return self._locators.get(obj)

    def place_of(self, obj: str) -> str | None:
        """Where `obj` is believed to be; None when nobody knows (or it is not located)."""
        locator = self._locators.get(obj)
        if locator is None:
            return None
        belief = self._kb.value_of(locator.predicate, (obj,))
        return None if belief is None else locator.place_of(belief.fact)

    def known_absent(self, fact: Fact, now_s: float, threshold: float) -> bool:
        """A recent enough negative observation says the fact does not hold."""
        negative = self._kb.negative(fact)
        if negative is None or self.believed(fact):
            return False
        return (
            self._kb.decay.confidence(
                negative.initial_confidence, now_s - negative.observed_at_s, fact.predicate
            )
            >= threshold
        )
