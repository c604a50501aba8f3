"""The knowledge base: beliefs about ground facts, with confidence that decays with age.

A belief is one observation (or prior, or inference) of a fact at a time with an initial
confidence; its confidence at any later time comes from the decay model, computed when read, so
nothing is swept periodically. Negative knowledge ("obj_2 was not at place_2 at t=84") is kept
apart from positive beliefs. Functional predicates have one value per key: telling
at(obj_2, place_3) retracts at(obj_2, place_2).

Every change goes through one journal (`history`), and the state is a pure function of it: the
base can be rebuilt from `to_records()`, plain JSON-able dicts.

Time rules: observation times may be negative (prior knowledge, observed before the run). An
observation older than what is already known about the same fact, or about the same key of a
functional predicate, does not override it: it is ignored and the call returns no change.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Mapping
from enum import StrEnum
from typing import Any

import msgspec

from activeobs.domain.facts import Fact
from activeobs.knowledge.decay import DecayModel


class Source(StrEnum):
    PRIOR = "prior"  # known before the run
    OBSERVED = "observed"  # seen by the robot's sensors
    INFERRED = "inferred"  # concluded, e.g. from a skill's result


class Belief(msgspec.Struct, frozen=True):
    """One piece of knowledge. `holds=False` is negative knowledge: the fact was seen not to
    hold at `observed_at_s`."""

    fact: Fact
    holds: bool
    source: Source
    observed_at_s: float
    initial_confidence: float


class ChangeKind(StrEnum):
    ASSERTED = "asserted"  # a new positive belief
    REFRESHED = "refreshed"  # the same fact observed again: new time and confidence
    RETRACTED = "retracted"  # a positive belief removed
    DENIED = "denied"  # negative knowledge recorded


class KnowledgeChange(msgspec.Struct, frozen=True):
    """One journal entry. `confidence` is the initial confidence of the belief recorded
    (ASSERTED, REFRESHED, DENIED); 0.0 for RETRACTED."""

    kind: ChangeKind
    fact: Fact
    t_s: float
    source: Source
    reason: str = ""
    confidence: float = 0.0


def _normalized(t_s: float, source: Source, confidence: float) -> tuple[float, Source, float]:
    """Checked values of the types the journal stores (an int time or a str source would
    otherwise go into the records as they came)."""
    _check_time("t_s", t_s)
    _check_confidence(confidence)
    return float(t_s), Source(source), float(confidence)


_Key = tuple[str, tuple[str, ...]]
_Entry = tuple[float, Fact, int]  # (crossing time, fact, version of the belief it was made for)


def _check_confidence(confidence: float) -> None:
    if not 0.0 <= confidence <= 1.0:  # also rejects NaN
        raise ValueError(f"confidence must be in [0, 1], got {confidence}")


def _check_time(name: str, t_s: float) -> None:
    if not math.isfinite(t_s):
        raise ValueError(f"{name} must be finite, got {t_s}")


class KnowledgeBase:
    """Beliefs with decaying confidence. An instance per robot (or per test), never global.

    `functional` maps a predicate to how many leading arguments form its key: {"at": 1} means an
    object is at one place at a time. By default no predicate is functional.
    """

    def __init__(self, decay: DecayModel, functional: Mapping[str, int] | None = None) -> None:
        self.decay = decay
        self._functional = dict(functional or {})
        for predicate, arity in self._functional.items():
            if arity < 1:
                raise ValueError(f"functional key of {predicate} needs >= 1 argument, got {arity}")
        self._positive: dict[Fact, Belief] = {}
        self._negative: dict[Fact, Belief] = {}
        self._by_key: dict[_Key, Fact] = {}
        self._version: dict[Fact, int] = {}  # serial of the change that made the belief
        self._serial = 0
        self._heaps: dict[float, list[_Entry]] = {}  # per threshold, built on first use
        self._history: list[KnowledgeChange] = []

    @property
    def functional(self) -> Mapping[str, int]:
        return dict(self._functional)

    # -- writing -------------------------------------------------------------------------------

    def tell(
        self,
        fact: Fact,
        *,
        t_s: float,
        source: Source,
        confidence: float = 1.0,
        reason: str = "",
    ) -> list[KnowledgeChange]:
        """Believe `fact` as of `t_s`. Retracts the belief it replaces for a functional key."""
        t_s, source, confidence = _normalized(t_s, source, confidence)
        current = self._positive.get(fact)
        if self._is_older(fact, t_s):
            return []
        changes: list[KnowledgeChange] = []
        key = self._key(fact)
        other = None if key is None else self._by_key.get(key)
        if other is not None and other != fact:
            if t_s < self._positive[other].observed_at_s:
                return []  # a newer observation puts it elsewhere
            changes.append(
                KnowledgeChange(ChangeKind.RETRACTED, other, t_s, source, f"{fact} holds instead")
            )
        kind = ChangeKind.ASSERTED if current is None else ChangeKind.REFRESHED
        changes.append(KnowledgeChange(kind, fact, t_s, source, reason, confidence))
        return self._apply_all(changes)

    def tell_not(
        self,
        fact: Fact,
        *,
        t_s: float,
        source: Source,
        confidence: float = 1.0,
        reason: str = "",
    ) -> list[KnowledgeChange]:
        """Record that `fact` did not hold at `t_s`; retracts the positive belief in it."""
        t_s, source, confidence = _normalized(t_s, source, confidence)
        if self._is_older(fact, t_s):
            return []
        changes: list[KnowledgeChange] = []
        if fact in self._positive:
            changes.append(
                KnowledgeChange(ChangeKind.RETRACTED, fact, t_s, source, "observed not to hold")
            )
        changes.append(KnowledgeChange(ChangeKind.DENIED, fact, t_s, source, reason, confidence))
        return self._apply_all(changes)

    def retract(
        self, fact: Fact, *, t_s: float, reason: str, source: Source = Source.INFERRED
    ) -> list[KnowledgeChange]:
        """Stop believing `fact` (no negative knowledge is recorded: use `tell_not` for that)."""
        t_s, source, _ = _normalized(t_s, source, 0.0)
        current = self._positive.get(fact)
        if current is None or t_s < current.observed_at_s:
            return []
        return self._apply_all([KnowledgeChange(ChangeKind.RETRACTED, fact, t_s, source, reason)])

    def _is_older(self, fact: Fact, t_s: float) -> bool:
        known = [self._positive.get(fact), self._negative.get(fact)]
        return any(b is not None and t_s < b.observed_at_s for b in known)

    def _key(self, fact: Fact) -> _Key | None:
        arity = self._functional.get(fact.predicate)
        if arity is None or len(fact.args) < arity:
            return None
        return (fact.predicate, fact.args[:arity])

    def _apply_all(self, changes: list[KnowledgeChange]) -> list[KnowledgeChange]:
        for change in changes:
            self._apply(change)
        return changes

    def _apply(self, change: KnowledgeChange) -> None:
        """The only place state changes; replaying the journal through it rebuilds the base."""
        fact = change.fact
        key = self._key(fact)
        if change.kind in (ChangeKind.ASSERTED, ChangeKind.REFRESHED):
            if (change.kind is ChangeKind.REFRESHED) != (fact in self._positive):
                raise ValueError(f"inconsistent journal: {change.kind} of {fact}")
            if key is not None and self._by_key.get(key, fact) != fact:
                raise ValueError(f"inconsistent journal: {fact} asserted while key is taken")
            _check_confidence(change.confidence)
            self._serial += 1
            belief = Belief(fact, True, change.source, change.t_s, change.confidence)
            self._positive[fact] = belief
            self._version[fact] = self._serial
            if key is not None:
                self._by_key[key] = fact
            self._negative.pop(fact, None)  # seen to hold now: older negative knowledge is void
            for threshold, heap in self._heaps.items():
                self._schedule(heap, belief, threshold)
        elif change.kind is ChangeKind.RETRACTED:
            if fact not in self._positive:
                raise ValueError(f"inconsistent journal: retracting {fact}, not believed")
            del self._positive[fact]
            del self._version[fact]
            if key is not None:
                del self._by_key[key]
        else:
            _check_confidence(change.confidence)
            self._negative[fact] = Belief(fact, False, change.source, change.t_s, change.confidence)
        self._history.append(change)

    # -- reading -------------------------------------------------------------------------------

    def belief(self, fact: Fact) -> Belief | None:
        """The positive belief in exactly this fact."""
        return self._positive.get(fact)

    def value_of(self, predicate: str, key_args: tuple[str, ...]) -> Belief | None:
        """The positive belief of a functional predicate with these key arguments (where is
        obj_2: value_of("at", ("obj_2",)) for a predicate at(object, place))."""
        arity = self._functional.get(predicate)
        if arity is None:
            raise ValueError(f"{predicate} is not functional here: {sorted(self._functional)}")
        if len(key_args) != arity:
            raise ValueError(f"the key of {predicate} has {arity} argument(s), got {key_args}")
        fact = self._by_key.get((predicate, key_args))
        return None if fact is None else self._positive[fact]

    def negative(self, fact: Fact) -> Belief | None:
        """The latest negative knowledge about exactly this fact (void once it is seen again)."""
        return self._negative.get(fact)

    def confidence(self, fact: Fact, now_s: float) -> float:
        """Confidence in `fact` at `now_s`; 0.0 if it is not believed (unknown or denied)."""
        _check_time("now_s", now_s)
        belief = self._positive.get(fact)
        if belief is None:
            return 0.0
        value = self.decay.confidence(
            belief.initial_confidence, now_s - belief.observed_at_s, fact.predicate
        )
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"decay model returned {value} for {fact}, outside [0, 1]")
        return value

    def beliefs(self) -> list[Belief]:
        """Positive beliefs, sorted by fact."""
        return [self._positive[f] for f in sorted(self._positive)]

    def negatives(self) -> list[Belief]:
        """Negative knowledge, sorted by fact."""
        return [self._negative[f] for f in sorted(self._negative)]

    def __len__(self) -> int:
        """The number of positive beliefs."""
        return len(self._positive)

    # -- staleness -----------------------------------------------------------------------------

    def crossing_s(self, fact: Fact, threshold: float) -> float | None:
        """When the belief in `fact` falls below `threshold` (None: not believed, or never)."""
        belief = self._positive.get(fact)
        return None if belief is None else self._crossing(belief, threshold)

    def _crossing(self, belief: Belief, threshold: float) -> float | None:
        age_s = self.decay.age_at_threshold(
            belief.initial_confidence, threshold, belief.fact.predicate
        )
        return None if age_s is None else belief.observed_at_s + age_s

    def due_crossings(self, until_s: float, threshold: float) -> list[Fact]:
        """Believed facts whose confidence fell below `threshold` at or before `until_s`, in
        order of crossing time. Each is reported once per observation: re-observing a fact
        re-arms it; a fact retracted or re-observed since is not reported for its old belief.
        """
        _check_time("until_s", until_s)
        heap = self._heaps.get(threshold)
        if heap is None:
            heap = self._heaps[threshold] = []
            for belief in self._positive.values():
                self._schedule(heap, belief, threshold)
        due: list[Fact] = []
        while heap and heap[0][0] <= until_s:
            _, fact, version = heapq.heappop(heap)
            if self._version.get(fact) == version:
                due.append(fact)
        return due

    def next_crossing_s(self, threshold: float) -> float | None:
        """No belief falls below `threshold` before this time (None: none ever will). May be
        early, never late: a caller may skip `due_crossings` until then."""
        heap = self._heaps.get(threshold)
        if heap is None:
            heap = self._heaps[threshold] = []
            for belief in self._positive.values():
                self._schedule(heap, belief, threshold)
        return heap[0][0] if heap else None

    def _schedule(self, heap: list[_Entry], belief: Belief, threshold: float) -> None:
        crossing_s = self._crossing(belief, threshold)
        if crossing_s is None:
            return
        heapq.heappush(heap, (crossing_s, belief.fact, self._version[belief.fact]))
        if len(heap) > 2 * len(self._positive) + 64:
            # Entries of replaced beliefs pile up under frequent refreshes: keep the live ones.
            heap[:] = [e for e in heap if self._version.get(e[1]) == e[2]]
            heapq.heapify(heap)

    # -- persistence ---------------------------------------------------------------------------

    def history(self) -> list[KnowledgeChange]:
        """Every change so far, oldest first."""
        return list(self._history)

    def history_since(self, index: int) -> list[KnowledgeChange]:
        """The changes after the first `index` ones: what a journal written so far lacks."""
        return self._history[index:]

    def journal_length(self) -> int:
        return len(self._history)

    def to_records(self) -> list[dict[str, Any]]:
        """The journal as plain dicts of str, float and lists (JSON-able)."""
        records: list[dict[str, Any]] = msgspec.to_builtins(self._history)
        return records

    @classmethod
    def from_records(
        cls,
        records: Iterable[Mapping[str, Any]],
        decay: DecayModel,
        functional: Mapping[str, int] | None = None,
    ) -> KnowledgeBase:
        """Rebuild a base by replaying a journal from `to_records`. Raises ValueError if the
        records are malformed or inconsistent."""
        try:
            changes = msgspec.convert(list(records), list[KnowledgeChange])
        except msgspec.ValidationError as exc:
            raise ValueError(f"bad knowledge records: {exc}") from exc
        base = cls(decay, functional)
        for change in changes:
            _check_time("t_s", change.t_s)
            base._apply(change)
        return base
