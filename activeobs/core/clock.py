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
    """Monotonic wall time for real robots, zero at construction.

    `speedup` > 1 runs a simulated robot faster than real time while keeping wall-clock
    semantics (time passes while agents think); real robots use 1.
    """

    def __init__(self, speedup: float = 1.0) -> None:
        if speedup <= 0.0:
            raise ValueError(f"speedup must be positive, got {speedup}")
        self.speedup = speedup
        self._t0 = time.monotonic()

    def now_s(self) -> float:
        return (time.monotonic() - self._t0) * self.speedup

    def sleep_until(self, t_s: float) -> None:
        delay = (t_s - self.now_s()) / self.speedup
        if delay > 0.0:
            time.sleep(delay)
