"""Knowledge management agent: owns the knowledge base.

It applies the evidence that execution agents report (scans, task effects), publishes every
change so that replicas stay in step, and flags beliefs whose confidence fell below the
threshold (the input of Algorithm 3). Nobody else writes knowledge.
"""

from __future__ import annotations

import math

from activeobs.domain.facts import Fact
from activeobs.knowledge.base import ChangeKind, KnowledgeBase, KnowledgeChange, Source
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.messages import BeliefChange, KnowledgeDelta, KnowledgeUpdate, StaleFact


class KnowledgeAgent(Agent):
    def __init__(
        self,
        kb: KnowledgeBase,
        *,
        threshold: float,
        watched_objects: tuple[str, ...],
        sighting_confidence: float = 1.0,
        absence_confidence: float = 1.0,
        name: str = "knowledge",
    ) -> None:
        super().__init__(name)
        self._kb = kb
        self._threshold = threshold
        # Negative knowledge is recorded for these objects (the ones the tasks care about);
        # recording the absence of every catalogued book from every scanned place would grow
        # without bound in a real library.
        self._watched = watched_objects
        self._sighting_confidence = sighting_confidence
        self._absence_confidence = absence_confidence
        self._books_on: dict[str, set[str]] = {}
        for belief in kb.beliefs():
            if belief.fact.predicate == "on":
                self._books_on.setdefault(belief.fact.args[1], set()).add(belief.fact.args[0])

    @property
    def kb(self) -> KnowledgeBase:
        return self._kb

    def with_base(self, kb: KnowledgeBase) -> KnowledgeAgent:
        """The same agent over another base (a restored one)."""
        return KnowledgeAgent(
            kb,
            threshold=self._threshold,
            watched_objects=self._watched,
            sighting_confidence=self._sighting_confidence,
            absence_confidence=self._absence_confidence,
            name=self.name,
        )

    @property
    def threshold(self) -> float:
        return self._threshold

    def on_start(self) -> None:
        self.on_payload(topics.KNOWLEDGE_UPDATE, KnowledgeUpdate, self._on_update)
        self.publish(topics.KNOWLEDGE_DELTA, self._snapshot())

    def next_tick_s(self) -> float | None:
        crossing = self._kb.next_crossing_s(self._threshold)
        return math.inf if crossing is None else crossing

    def on_tick(self, now_s: float) -> None:
        for fact in self._kb.due_crossings(now_s, self._threshold):
            conf = self._kb.confidence(fact, now_s)
            self.publish(topics.KNOWLEDGE_STALE, StaleFact(fact, now_s, conf))

    def _snapshot(self) -> KnowledgeDelta:
        changes: list[BeliefChange] = []
        for belief in self._kb.beliefs():
            changes.append(
                BeliefChange(
                    "asserted",
                    belief.fact,
                    str(belief.source),
                    belief.observed_at_s,
                    belief.initial_confidence,
                    "snapshot",
                )
            )
        for belief in self._kb.negatives():
            changes.append(
                BeliefChange(
                    "denied",
                    belief.fact,
                    str(belief.source),
                    belief.observed_at_s,
                    belief.initial_confidence,
                    "snapshot",
                )
            )
        return KnowledgeDelta(self.now_s(), tuple(changes), snapshot=True)

    def _on_update(self, update: KnowledgeUpdate) -> None:
        t_s = update.t_s
        changes: list[KnowledgeChange] = []
        for fact in update.retracted:
            changes += self._track(self._kb.retract(fact, t_s=t_s, reason=update.reason))
        for fact in update.denied:
            changes += self._track(
                self._kb.tell_not(fact, t_s=t_s, source=Source.OBSERVED, reason=update.reason)
            )
        for fact in update.asserted:
            changes += self._track(
                self._kb.tell(fact, t_s=t_s, source=Source.OBSERVED, reason=update.reason)
            )
        if update.scan is not None:
            changes += self._apply_scan(update)
        if changes:
            self.publish(
                topics.KNOWLEDGE_DELTA,
                KnowledgeDelta(self.now_s(), tuple(self._wire(c) for c in changes)),
            )

    def _apply_scan(self, update: KnowledgeUpdate) -> list[KnowledgeChange]:
        scan = update.scan
        assert scan is not None
        changes: list[KnowledgeChange] = []
        seen_at: dict[str, set[str]] = {}
        for sighting in scan.sightings:
            seen_at.setdefault(sighting.place, set()).add(sighting.book)
            changes += self._track(
                self._kb.tell(
                    Fact("on", (sighting.book, sighting.place)),
                    t_s=scan.t_s,
                    source=Source.OBSERVED,
                    confidence=self._sighting_confidence,
                    reason=update.reason,
                )
            )
        for place in scan.places_covered:
            seen = seen_at.get(place, set())
            # Watched books not seen there, and any book believed there but not seen: gone.
            believed_here = sorted(self._books_on.get(place, set()))
            absent = [b for b in dict.fromkeys([*self._watched, *believed_here]) if b not in seen]
            for book in absent:
                changes += self._track(
                    self._kb.tell_not(
                        Fact("on", (book, place)),
                        t_s=scan.t_s,
                        source=Source.OBSERVED,
                        confidence=self._absence_confidence,
                        reason=f"{update.reason}: not seen on covered {place}",
                    )
                )
        return changes

    def _track(self, changes: list[KnowledgeChange]) -> list[KnowledgeChange]:
        """Keep the index of books believed on each place in step with the base."""
        for change in changes:
            if change.fact.predicate != "on":
                continue
            book, place = change.fact.args
            if change.kind in (ChangeKind.ASSERTED, ChangeKind.REFRESHED):
                self._books_on.setdefault(place, set()).add(book)
            elif change.kind in (ChangeKind.RETRACTED, ChangeKind.DENIED):
                self._books_on.get(place, set()).discard(book)
        return changes

    @staticmethod
    def _wire(change: KnowledgeChange) -> BeliefChange:
        return BeliefChange(
            str(change.kind),
            change.fact,
            str(change.source),
            change.t_s,
            change.confidence,
            change.reason,
        )
