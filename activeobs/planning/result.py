"""What a task planner returns: a status, the plan as plain names, and how long it took."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class PlanStatus(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # the engine proved (or, for incomplete searches, believes) no plan
    TIMEOUT = "timeout"  # the time budget ran out before any plan was found
    ERROR = "error"  # the engine failed or cannot handle the problem; `message` says why


@dataclass(frozen=True)
class PlannedAction:
    """One ground action of a plan, with the names used in the problem (not the PDDL renames)."""

    name: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.name}({', '.join(self.args)})"


@dataclass(frozen=True)
class PlanResult:
    """The outcome of one planner call.

    `actions` is empty unless `status` is SOLVED (an empty plan is SOLVED when the goals already
    hold). `cost` is the plan's total action cost as the engine reported it, in the problem's own
    cost units (deciseconds for the shipped domains), or None if the engine does not report it.
    """

    status: PlanStatus
    actions: tuple[PlannedAction, ...]
    planning_time_s: float
    engine: str
    message: str = ""
    cost: int | None = None

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED
