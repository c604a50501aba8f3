"""Errors that reach the user as a clear message rather than a traceback."""

from __future__ import annotations

from dataclasses import dataclass


class ActiveObsError(Exception):
    """Base class for errors caused by user input or configuration."""


MAX_LISTED_PROBLEMS = 50
"""A message lists at most this many problems, then how many more there are."""


class ScenarioError(ActiveObsError):
    """A scenario file is invalid. `problems` holds one line per problem, all of them; the
    message lists the first `MAX_LISTED_PROBLEMS` and counts the rest."""

    def __init__(self, path: str, problems: list[str]) -> None:
        self.path = path
        self.problems = problems
        if len(problems) == 1 and problems[0].startswith(f"{path}:"):
            super().__init__(problems[0])  # one problem that names its file: one line
            return
        listed = [f"  - {p}" for p in problems[:MAX_LISTED_PROBLEMS]]
        rest = len(problems) - len(listed)
        if rest:
            listed.append(f"  ... and {rest} more problem(s) (fix these first)")
        lines = "\n".join(listed)
        super().__init__(f"{path}: {len(problems)} problem(s)\n{lines}")


@dataclass(frozen=True)
class ContractProblem:
    """One broken item of a plugin's contract: what it is, and what was expected of it."""

    item: str
    expected: str

    def __str__(self) -> str:
        return f"{self.item}: {self.expected}"


class ContractError(ActiveObsError):
    """A plugin (a domain, a simulator backend) breaks the contract of its kind.

    `plugin` names it (such as "domain 'name'"), `problems` lists each broken item and what was
    expected of it, one line each (see `activeobs.plugins`)."""

    def __init__(self, plugin: str, problems: list[ContractProblem]) -> None:
        self.plugin = plugin
        self.problems = problems
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{plugin}: {len(problems)} contract problem(s)\n{lines}")

    def items(self) -> tuple[str, ...]:
        """The broken items, in the order found."""
        return tuple(p.item for p in self.problems)
