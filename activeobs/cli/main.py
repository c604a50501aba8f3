"""The `activeobs` console script.

To add commands, write a module with `register(app: typer.Typer) -> None` (see scenario_cmds.py)
and add it to `_COMMAND_MODULES`.
"""

from __future__ import annotations

from collections.abc import Callable

import typer

from activeobs.cli import benchmark_cmds, experiment_cmds, launch_cmds, run_cmds, scenario_cmds

_COMMAND_MODULES: tuple[Callable[[typer.Typer], None], ...] = (
    scenario_cmds.register,
    run_cmds.register,
    experiment_cmds.register,
    launch_cmds.register,
    benchmark_cmds.register,
)


def build_app() -> typer.Typer:
    """A fresh application with every command registered."""
    application = typer.Typer(
        name="activeobs",
        help="Active observation for autonomous robots: scenarios, simulation, experiments.",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_show_locals=False,
    )

    # A callback keeps `activeobs COMMAND` a group even while only one command is registered.
    @application.callback()
    def _root() -> None:
        pass

    for register in _COMMAND_MODULES:
        register(application)
    return application


app = build_app()
