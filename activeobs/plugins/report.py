"""What a contract check reports: problems that fail it, and warnings that do not."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager

from activeobs.core.errors import ContractError, ContractProblem


class ContractWarning(UserWarning):
    """A plugin does something legal but probably unintended (a trip that costs nothing)."""


class Report:
    """The problems found in one plugin, raised together as one `ContractError`."""

    def __init__(self, plugin: str) -> None:
        self.plugin = plugin
        self.problems: list[ContractProblem] = []

    def problem(self, item: str, expected: str) -> None:
        self.problems.append(ContractProblem(item, expected))

    def warn(self, item: str, message: str) -> None:
        warnings.warn(f"{self.plugin}: {item}: {message}", ContractWarning, stacklevel=4)

    def __bool__(self) -> bool:
        return bool(self.problems)

    def raise_if_any(self) -> None:
        if self.problems:
            raise ContractError(self.plugin, list(self.problems))

    @contextmanager
    def guard(self, item: str, doing: str) -> Iterator[None]:
        """Report an exception raised inside as a problem of `item`, instead of propagating:
        a plugin's bug is what the check is there to find."""
        try:
            yield
        except Exception as exc:
            self.problem(item, f"expected {doing} to work; it raised {type(exc).__name__}: {exc}")
