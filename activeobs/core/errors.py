"""Errors that reach the user as a clear message rather than a traceback."""

from __future__ import annotations


class ActiveObsError(Exception):
    """Base class for errors caused by user input or configuration."""


class ScenarioError(ActiveObsError):
    """A scenario file is invalid. `problems` holds one line per problem."""

    def __init__(self, path: str, problems: list[str]) -> None:
        self.path = path
        self.problems = problems
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{path}: {len(problems)} problem(s)\n{lines}")
