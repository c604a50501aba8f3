"""Memos in front of a planner: the same problem, the same plan, without a new process.

Planning problems repeat: every run of a deterministic scenario asks for the same plans, and a
robot that replans to the same state asks again.

- `CachingPlanner` keys on the PDDL text of the problem, so any change misses the cache.
- `PlanMemo` keys on what the caller says identifies the problem (for a domain: the planning
  state and the travel costs the problem uses), which costs nothing to compute, where writing
  PDDL costs as much as a small plan.
"""

from __future__ import annotations

import hashlib
import time
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import replace

from unified_planning.io import PDDLWriter
from unified_planning.model import Problem

from activeobs.planning.engines import EngineOutcome, PddlFiles, TaskPlanner
from activeobs.planning.result import PlanResult, PlanStatus


class CachingPlanner(TaskPlanner):
    def __init__(self, inner: TaskPlanner, *, max_entries: int = 256) -> None:
        self._inner = inner
        self._memo = PlanMemo(max_entries=max_entries)

    @property
    def name(self) -> str:
        return self._inner.name

    def warm_up(self) -> None:
        self._inner.warm_up()

    @property
    def hits(self) -> int:
        return self._memo.hits

    @property
    def misses(self) -> int:
        return self._memo.misses

    def solve(self, problem: Problem, timeout_s: float) -> PlanResult:
        writer = PDDLWriter(problem)
        key = hashlib.sha256(
            (writer.get_domain() + "\n" + writer.get_problem()).encode()
        ).hexdigest()
        return self._memo.solve(key, lambda: self._inner.solve(problem, timeout_s))

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:  # pragma: no cover
        raise NotImplementedError("CachingPlanner delegates solve() to its inner planner")


class PlanMemo:
    """Results by key, least recently used first out. Only SOLVED results are kept: a failure
    may be transient (a timeout)."""

    def __init__(self, *, max_entries: int = 256) -> None:
        self._max = max_entries
        self._memo: OrderedDict[Hashable, PlanResult] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def solve(self, key: Hashable, solve: Callable[[], PlanResult]) -> PlanResult:
        """The memo's result for `key`, or `solve()`'s. A hit's planning time is the time this
        call took."""
        start_s = time.monotonic()
        cached = self._memo.get(key)
        if cached is not None:
            self.hits += 1
            self._memo.move_to_end(key)
            return replace(cached, planning_time_s=time.monotonic() - start_s)
        self.misses += 1
        result = solve()
        if result.status is PlanStatus.SOLVED:
            self._memo[key] = result
            if len(self._memo) > self._max:
                self._memo.popitem(last=False)
        return result
