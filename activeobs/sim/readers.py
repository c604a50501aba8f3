"""Readers who move books: scripted events and a seeded Poisson process.

Every stochastic event draws, in this order, a uniform number for the book, one for the
destination and an exponential gap to the next event, whether or not the move can happen. The
readers' stream therefore never depends on what the robot does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from activeobs.scenario.schema import ReaderEvent, Readers
from activeobs.sim.books import BookLedger
from activeobs.sim.streams import pick

LogRecord = dict[str, Any]


class ReaderSchedule:
    """The time-ordered reader events of one run. At equal times scripted events come first."""

    def __init__(
        self,
        readers: Readers,
        shelves: Sequence[str],
        rng: np.random.Generator,
        is_spared: Callable[[str], bool] = lambda book: False,
    ) -> None:
        self._is_spared = is_spared
        self._scripted: list[ReaderEvent] = sorted(readers.events, key=lambda e: e.t_s)
        self._next_scripted = 0
        stochastic = readers.stochastic
        self._rate_per_s = stochastic.rate_per_s
        self._until_s = math.inf if stochastic.until_s is None else stochastic.until_s
        self._places = tuple(stochastic.places) or tuple(shelves)
        self._rng = rng
        self._next_stochastic_s = self._draw_gap(0.0)

    def _draw_gap(self, after_s: float) -> float:
        if self._rate_per_s <= 0.0:
            return math.inf
        t_s = after_s + float(self._rng.exponential(1.0 / self._rate_per_s))
        return t_s if t_s <= self._until_s else math.inf

    def _scripted_s(self) -> float:
        if self._next_scripted < len(self._scripted):
            return self._scripted[self._next_scripted].t_s
        return math.inf

    def next_time_s(self) -> float | None:
        t_s = min(self._scripted_s(), self._next_stochastic_s)
        return None if math.isinf(t_s) else t_s

    def fire(self, ledger: BookLedger) -> LogRecord:
        """Apply the next event to `ledger` and return its log record."""
        scripted_s = self._scripted_s()
        if scripted_s <= self._next_stochastic_s:
            event = self._scripted[self._next_scripted]
            self._next_scripted += 1
            return _scripted_move(event, ledger, self._is_spared)
        t_s = self._next_stochastic_s
        u_book, u_place = float(self._rng.random()), float(self._rng.random())
        self._next_stochastic_s = self._draw_gap(t_s)
        return self._stochastic_move(t_s, u_book, u_place, ledger)

    def _stochastic_move(
        self, t_s: float, u_book: float, u_place: float, ledger: BookLedger
    ) -> LogRecord:
        record: LogRecord = {"t_s": t_s, "source": "stochastic"}
        candidates = [
            b
            for b in ledger.book_names
            if ledger.place_of(b) is not None and not self._is_spared(b)
        ]
        if not candidates:
            return record | {"event": "reader_skip", "reason": "no book a reader may take"}
        book = pick(candidates, u_book)
        from_place = ledger.place_of(book)
        record |= {"book": book, "from": from_place}
        destinations = [p for p in self._places if p != from_place]
        if not destinations:
            return record | {"event": "reader_skip", "reason": f"no place other than {from_place}"}
        to_place = pick(destinations, u_place)
        record["to"] = to_place
        if ledger.free_slot(to_place) is None:
            return record | {"event": "reader_skip", "reason": f"{to_place} has no free slot"}
        return record | {"event": "reader_move", "slot": ledger.move(book, to_place)}


def _scripted_move(
    event: ReaderEvent, ledger: BookLedger, is_spared: Callable[[str], bool]
) -> LogRecord:
    record: LogRecord = {
        "t_s": event.t_s,
        "source": "scripted",
        "book": event.book,
        "from": event.from_place,
        "to": event.to_place,
    }
    actual = ledger.place_of(event.book)
    reason: str | None = None
    if ledger.holding == event.book:
        reason = f"{event.book} is held by the robot"
    elif is_spared(event.book):
        reason = f"{event.book} was delivered; readers leave it alone"
    elif actual != event.from_place:
        reason = f"{event.book} is on {actual}, not on {event.from_place}"
    elif event.to_place == event.from_place:
        reason = f"{event.book} is already on {event.to_place}"
    elif ledger.free_slot(event.to_place) is None:
        reason = f"{event.to_place} has no free slot"
    if reason is not None:
        return record | {"event": "reader_skip", "reason": reason}
    return record | {"event": "reader_move", "slot": ledger.move(event.book, event.to_place)}
