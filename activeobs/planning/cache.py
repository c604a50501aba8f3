"""A memo in front of a planner: the same problem, the same plan, without a new process.

Planning problems repeat: every run of a deterministic scenario asks for the same plans, and a
robot that replans to the same state asks again. The key is the PDDL text of the problem, so any
change (a new belief, a new travel cost) misses the cache.
"""

from __future__ import annotations

import hashlib
import time
from collections import OrderedDict
from dataclasses import replace

from unified_planning.io import PDDLWriter
from unified_planning.model import Problem

from activeobs.planning.engines import EngineOutcome, PddlFiles, TaskPlanner
from activeobs.planning.result import PlanResult, PlanStatus


class CachingPlanner(TaskPlanner):
    def __init__(self, inner: TaskPlanner, *, max_entries: int = 256) -> None:
        self._inner = inner
        self._max = max_entries
        self._memo: OrderedDict[str, PlanResult] = OrderedDict()
        self.hits = 0
        self.misses = 0

    @property
    def name(self) -> str:
        return self._inner.name

    def solve(self, problem: Problem, timeout_s: float) -> PlanResult:
        start_s = time.monotonic()
        writer = PDDLWriter(problem)
        key = hashlib.sha256(
            (writer.get_domain() + "\n" + writer.get_problem()).encode()
        ).hexdigest()
        cached = self._memo.get(key)
        if cached is not None:
            self.hits += 1
            self._memo.move_to_end(key)
            return replace(cached, planning_time_s=time.monotonic() - start_s)
        self.misses += 1
        result = self._inner.solve(problem, timeout_s)
        if result.status is PlanStatus.SOLVED:  # failures may be transient (a timeout)
            self._memo[key] = result
            if len(self._memo) > self._max:
                self._memo.popitem(last=False)
        return result

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:  # pragma: no cover
        raise NotImplementedError("CachingPlanner delegates solve() to its inner planner")
