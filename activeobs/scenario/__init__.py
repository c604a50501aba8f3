"""Scenario files: the YAML schema, its validation and loading."""

from activeobs.scenario.schema import Scenario

__all__ = ["Scenario"]
