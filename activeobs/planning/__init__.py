"""Task planning: engine adapters behind one interface, and their results.

The names below are imported on first use: a process that only reads plans (their results)
does not load the engines.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from activeobs.planning.engines import (
        FAST_DOWNWARD_CONFIGS,
        EngineOutcome,
        FastDownwardPlanner,
        PddlFiles,
        PlannerUnavailableError,
        PyperplanPlanner,
        TaskPlanner,
        available_planners,
        fast_downward_search,
        make_planner,
        planner_names,
        without_action_costs,
    )
    from activeobs.planning.result import PlannedAction, PlanResult, PlanStatus

_WHERE = {
    "FAST_DOWNWARD_CONFIGS": "activeobs.planning.engines",
    "EngineOutcome": "activeobs.planning.engines",
    "FastDownwardPlanner": "activeobs.planning.engines",
    "PddlFiles": "activeobs.planning.engines",
    "PlannerUnavailableError": "activeobs.planning.engines",
    "PyperplanPlanner": "activeobs.planning.engines",
    "TaskPlanner": "activeobs.planning.engines",
    "available_planners": "activeobs.planning.engines",
    "fast_downward_search": "activeobs.planning.engines",
    "make_planner": "activeobs.planning.engines",
    "planner_names": "activeobs.planning.engines",
    "without_action_costs": "activeobs.planning.engines",
    "PlannedAction": "activeobs.planning.result",
    "PlanResult": "activeobs.planning.result",
    "PlanStatus": "activeobs.planning.result",
}


def __getattr__(name: str) -> object:
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(module), name)


__all__ = [
    "FAST_DOWNWARD_CONFIGS",
    "EngineOutcome",
    "FastDownwardPlanner",
    "PddlFiles",
    "PlanResult",
    "PlanStatus",
    "PlannedAction",
    "PlannerUnavailableError",
    "PyperplanPlanner",
    "TaskPlanner",
    "available_planners",
    "fast_downward_search",
    "make_planner",
    "planner_names",
    "without_action_costs",
]
