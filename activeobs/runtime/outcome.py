"""How a run ended: exactly one outcome, each with its own exit code."""

from __future__ import annotations

from enum import StrEnum


class Outcome(StrEnum):
    SUCCEEDED = "succeeded"  # every task is done
    FAILED = "failed"  # the run finished; some tasks were given up, each with its reason
    STALLED = "stalled"  # nothing ran and nobody waited for anything: no progress was possible
    CAPPED = "capped"  # still working when the time cap stopped it
    CRASHED = "crashed"  # an agent raised: a bug, reported with the agent and the message

    @property
    def exit_code(self) -> int:
        return EXIT_CODES[self]


# 2 is left to user errors (a bad scenario file or flag), as every command uses it.
EXIT_CODES = {
    Outcome.SUCCEEDED: 0,
    Outcome.FAILED: 1,
    Outcome.STALLED: 3,
    Outcome.CAPPED: 4,
    Outcome.CRASHED: 5,
}
