"""Time sources. Agents and skills read time only through a Clock."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    def now_s(self) -> float:
        """Seconds since the start of the run."""
        ...


class VirtualClock:
    """Simulation time, advanced only by the runtime that owns it."""

    def __init__(self, start_s: float = 0.0) -> None:
        self._now_s = start_s

    def now_s(self) -> float:
        return self._now_s

    def advance_to(self, t_s: float) -> None:
        if t_s < self._now_s:
            raise ValueError(f"virtual time cannot go back: {t_s} < {self._now_s}")
        self._now_s = t_s


class WallClock:
    """Monotonic wall time for real robots, zero at construction."""

    def __init__(self) -> None:
        self._t0 = time.monotonic()

    def now_s(self) -> float:
        return time.monotonic() - self._t0
