"""Task planning: engine adapters behind one interface, and their results."""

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
