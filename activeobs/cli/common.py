"""Helpers every command uses: the SCENARIO argument and turning user errors into exit code 2."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated

import typer
from rich.console import Console

from activeobs.core.errors import ActiveObsError
from activeobs.scenario import Scenario, load_scenario, packaged_scenarios

USER_ERROR_EXIT_CODE = 2

ScenarioArg = Annotated[
    str,
    typer.Argument(
        metavar="SCENARIO",
        help="A scenario YAML file, or the name of a packaged scenario "
        f"({', '.join(packaged_scenarios())}).",
        show_default=False,
    ),
]


@contextmanager
def user_errors() -> Iterator[None]:
    """Report an ActiveObsError in red on stderr and exit with code 2, without a traceback.

    Any other exception is a bug in activeobs and propagates unchanged.
    """
    try:
        yield
    except ActiveObsError as exc:
        # soft_wrap: one problem stays on one line; markup off: "objects[1]" is not a style tag.
        Console(stderr=True, soft_wrap=True).print(
            str(exc), style="red", markup=False, highlight=False
        )
        raise typer.Exit(code=USER_ERROR_EXIT_CODE) from None


def open_scenario(scenario: str) -> Scenario:
    """Load the SCENARIO argument; call inside `user_errors()`."""
    return load_scenario(scenario)
