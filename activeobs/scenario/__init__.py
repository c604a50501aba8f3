"""Scenario files: the YAML schema, its validation and loading."""

from activeobs.scenario.checks import check_scenario
from activeobs.scenario.loader import (
    default_scenario_path,
    dump_scenario,
    load_scenario,
    packaged_scenarios,
    parse_scenario,
    resolve_scenario_path,
)
from activeobs.scenario.problems import Problem
from activeobs.scenario.schema import Scenario

__all__ = [
    "Problem",
    "Scenario",
    "check_scenario",
    "default_scenario_path",
    "dump_scenario",
    "load_scenario",
    "packaged_scenarios",
    "parse_scenario",
    "resolve_scenario_path",
]
