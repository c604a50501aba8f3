"""Domain definitions: a PDDL domain plus the behavior specs that map its actions to skills.

Each domain is a package directory with `domain.pddl` and `behaviors.yaml` (loaded by
`DomainDefinition`) and a module that builds planning problems from what the robot believes.
See docs/domains.md for writing a new one.
"""

from activeobs.domains.definition import DomainDefinition, DomainError

__all__ = ["DomainDefinition", "DomainError"]
