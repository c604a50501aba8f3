"""The library domain: PDDL and behavior metadata as data files, plus the state <-> plan mapping."""

from activeobs.domains.library.library import (
    COST_UNITS_PER_S,
    HERE,
    LibraryDomain,
    PlanningState,
    TravelCost,
    library_domain_dir,
)

__all__ = [
    "COST_UNITS_PER_S",
    "HERE",
    "LibraryDomain",
    "PlanningState",
    "TravelCost",
    "library_domain_dir",
]
