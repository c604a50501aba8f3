"""A memo in front of a planner: the same problem, the same plan, without a new process.

Planning problems repeat: every run of a deterministic scenario asks for the same plans, and a
robot that replans to the same state asks again. The key is the PDDL text of the problem, so any
change (a new belief, a new travel cost) misses the cache.
"""

from __future__ import annotations

import hashlib
import math
import time
from collections import OrderedDict
from dataclasses import replace
from typing import TYPE_CHECKING

from unified_planning.io import PDDLWriter
from unified_planning.model import Problem

from activeobs.domain.behaviors import TaskStep
from activeobs.planning.engines import EngineOutcome, PddlFiles, TaskPlanner
from activeobs.planning.result import PlanResult, PlanStatus

if TYPE_CHECKING:
    from activeobs.domains.library import LibraryDomain, PlanningState, TravelCost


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


class PlanMemo:
    """A memo one level up: keyed on the planning state and the travel costs the problem uses.

    Writing PDDL to key `CachingPlanner` costs as much as a small plan; here a hit costs one
    problem build (which records the costs it asks for) and no planner process.
    """

    def __init__(self, *, max_entries: int = 256) -> None:
        self._max = max_entries
        self._memo: OrderedDict[tuple[str, tuple[tuple[str, str, int | None], ...]], PlanResult]
        self._memo = OrderedDict()
        self.hits = 0
        self.misses = 0

    def plan(
        self,
        domain: LibraryDomain,
        state: PlanningState,
        travel_cost_s: TravelCost,
        planner: TaskPlanner,
        *,
        timeout_s: float,
        plan_id: str,
    ) -> tuple[PlanResult, tuple[TaskStep, ...]]:
        costs: dict[tuple[str, str], int | None] = {}

        def recording(origin: str, destination: str) -> float:
            cost = travel_cost_s(origin, destination)
            costs[(origin, destination)] = round(cost * 10) if math.isfinite(cost) else None
            return cost

        start_s = time.monotonic()
        problem = domain.build_problem(state, recording)
        key = (repr(state), tuple((a, b, c) for (a, b), c in sorted(costs.items())))
        result = self._memo.get(key)
        if result is not None:
            self.hits += 1
            self._memo.move_to_end(key)
            result = replace(result, planning_time_s=time.monotonic() - start_s)
        else:
            self.misses += 1
            result = planner.solve(problem, timeout_s)
            if result.status is PlanStatus.SOLVED:
                self._memo[key] = result
                if len(self._memo) > self._max:
                    self._memo.popitem(last=False)
        if result.status is not PlanStatus.SOLVED:
            return result, ()
        return result, domain.to_steps(result, state, travel_cost_s, plan_id=plan_id)
