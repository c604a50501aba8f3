"""Knowledge management agent: owns the knowledge base.

It applies the evidence that execution agents report (scans, task effects), publishes every
change so that replicas stay in step, and flags beliefs whose confidence fell below the
threshold (the input of Algorithm 3). Nobody else writes knowledge.

A scan's sighting of an object at a place is the fact of the object's observable predicate
(`locators`: object -> the domain's predicate for it); a place the scan covered without seeing
an object is negative knowledge about it there, recorded for the objects the tasks care about
and for those believed there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from activeobs.domain.specs import Observable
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
        locators: Mapping[str, Observable],
        watched_objects: tuple[str, ...],
        sighting_confidence: float = 1.0,
        absence_confidence: float = 1.0,
        name: str = "knowledge",
    ) -> None:
        super().__init__(name)
        self._kb = kb
        self._threshold = threshold
        self._locators = locators
        # Negative knowledge is recorded for these objects (the ones the tasks care about);
        # recording the absence of every catalogued object from every scanned place would grow
        # without bound in a real building.
        self._watched = watched_objects
        self._sighting_confidence = sighting_confidence
        self._absence_confidence = absence_confidence
        self._predicates = {o.predicate: o for o in locators.values()}
        self._objects_at: dict[str, set[str]] = {}
        for belief in kb.beliefs():
            self._index(belief.fact.predicate, belief.fact.args, add=True)

    @property
    def kb(self) -> KnowledgeBase:
        return self._kb

    def with_base(self, kb: KnowledgeBase) -> KnowledgeAgent:
        """The same agent over another base (a restored one, read back with this agent's
        functional predicates if it lost them)."""
        functional = self._kb.functional
        if kb.functional != functional:
            kb = KnowledgeBase.from_records(kb.to_records(), kb.decay, functional)
        return KnowledgeAgent(
            kb,
            threshold=self._threshold,
            locators=self._locators,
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
        for kind, beliefs in (("asserted", self._kb.beliefs()), ("denied", self._kb.negatives())):
            for belief in beliefs:
                changes.append(
                    BeliefChange(
                        kind,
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
            locator = self._locators.get(sighting.object)
            if locator is None:
                continue  # a marker of something no task locates
            seen_at.setdefault(sighting.place, set()).add(sighting.object)
            changes += self._track(
                self._kb.tell(
                    locator.fact(sighting.object, sighting.place),
                    t_s=scan.t_s,
                    source=Source.OBSERVED,
                    confidence=self._sighting_confidence,
                    reason=update.reason,
                )
            )
        for place in scan.places_covered:
            seen = seen_at.get(place, set())
            # Watched objects not seen there, and anything believed there but not seen: gone.
            believed_here = sorted(self._objects_at.get(place, set()))
            absent = [o for o in dict.fromkeys([*self._watched, *believed_here]) if o not in seen]
            for obj in absent:
                locator = self._locators.get(obj)
                if locator is None:
                    continue
                changes += self._track(
                    self._kb.tell_not(
                        locator.fact(obj, place),
                        t_s=scan.t_s,
                        source=Source.OBSERVED,
                        confidence=self._absence_confidence,
                        reason=f"{update.reason}: not seen at covered {place}",
                    )
                )
        return changes

    def _index(self, predicate: str, args: tuple[str, ...], *, add: bool) -> None:
        locator = self._predicates.get(predicate)
        if locator is None:
            return
        obj, place = args[locator.object_index], args[locator.place_index]
        if add:
            self._objects_at.setdefault(place, set()).add(obj)
        else:
            self._objects_at.get(place, set()).discard(obj)

    def _track(self, changes: list[KnowledgeChange]) -> list[KnowledgeChange]:
        """Keep the index of objects believed at each place in step with the base."""
        for change in changes:
            added = change.kind in (ChangeKind.ASSERTED, ChangeKind.REFRESHED)
            removed = change.kind in (ChangeKind.RETRACTED, ChangeKind.DENIED)
            if added or removed:
                self._index(change.fact.predicate, change.fact.args, add=added)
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
