"""Movers: people who move objects (readers, workers) and people who walk (patients), as
scripted events and a seeded Poisson process.

Every stochastic event draws, in this order, a uniform number for what moves, one for the
destination and an exponential gap to the next event, whether or not the move can happen. The
movers' stream therefore never depends on what the robot does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from activeobs.scenario.schema import MoverEvent, Movers
from activeobs.sim.objects import ObjectLedger
from activeobs.sim.streams import pick

LogRecord = dict[str, Any]


class MoverSchedule:
    """The time-ordered mover events of one run. At equal times scripted events come first.

    `destinations(obj)`: the places an object may be moved to (those that can hold it).
    """

    def __init__(
        self,
        movers: Movers,
        destinations: Callable[[str], Sequence[str]],
        rng: np.random.Generator,
        is_spared: Callable[[str], bool] = lambda obj: False,
    ) -> None:
        self._is_spared = is_spared
        self._scripted: list[MoverEvent] = sorted(movers.events, key=lambda e: e.t_s)
        self._next_scripted = 0
        stochastic = movers.stochastic
        self._rate_per_s = stochastic.rate_per_s
        self._until_s = math.inf if stochastic.until_s is None else stochastic.until_s
        self._objects = tuple(stochastic.objects)
        self._places = tuple(stochastic.places)
        self._destinations = destinations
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

    def fire(self, ledger: ObjectLedger) -> LogRecord:
        """Apply the next event to `ledger` and return its log record."""
        scripted_s = self._scripted_s()
        if scripted_s <= self._next_stochastic_s:
            event = self._scripted[self._next_scripted]
            self._next_scripted += 1
            return _scripted_move(event, ledger, self._is_spared)
        t_s = self._next_stochastic_s
        u_obj, u_place = float(self._rng.random()), float(self._rng.random())
        self._next_stochastic_s = self._draw_gap(t_s)
        return self._stochastic_move(t_s, u_obj, u_place, ledger)

    def _stochastic_move(
        self, t_s: float, u_obj: float, u_place: float, ledger: ObjectLedger
    ) -> LogRecord:
        record: LogRecord = {"t_s": t_s, "source": "stochastic"}
        movable = self._objects or ledger.names
        candidates = [
            o for o in movable if ledger.place_of(o) is not None and not self._is_spared(o)
        ]
        if not candidates:
            return record | {"event": "mover_skip", "reason": "nothing a mover may take"}
        obj = pick(candidates, u_obj)
        from_place = ledger.place_of(obj)
        record |= {"object": obj, "from": from_place}
        allowed = self._destinations(obj)
        places = [p for p in self._places if p in allowed] if self._places else list(allowed)
        destinations = [p for p in places if p != from_place]
        if not destinations:
            return record | {"event": "mover_skip", "reason": f"no place other than {from_place}"}
        to_place = pick(destinations, u_place)
        record["to"] = to_place
        if ledger.free_slot(to_place) is None:
            return record | {"event": "mover_skip", "reason": f"{to_place} has no free slot"}
        return record | {"event": "mover_move", "slot": ledger.move(obj, to_place)}


def _scripted_move(
    event: MoverEvent, ledger: ObjectLedger, is_spared: Callable[[str], bool]
) -> LogRecord:
    record: LogRecord = {
        "t_s": event.t_s,
        "source": "scripted",
        "object": event.object,
        "from": event.from_place,
        "to": event.to_place,
    }
    actual = ledger.place_of(event.object)
    reason: str | None = None
    recipient = ledger.handed_to(event.object)
    if event.object in ledger.held:
        reason = f"{event.object} is held by the robot"
    elif recipient is not None:  # it is on no place: "at None" would say nothing
        reason = f"{event.object} was handed to {recipient}"
    elif is_spared(event.object):
        reason = f"{event.object} was delivered; movers leave it alone"
    elif actual != event.from_place:
        reason = f"{event.object} is at {actual}, not at {event.from_place}"
    elif ledger.free_slot(event.to_place) is None:
        reason = f"{event.to_place} has no free slot"
    if reason is not None:
        return record | {"event": "mover_skip", "reason": reason}
    return record | {"event": "mover_move", "slot": ledger.move(event.object, event.to_place)}
