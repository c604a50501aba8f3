"""The `activeobs` console script.

To add commands, write a module with `register(app: typer.Typer) -> None` (see scenario_cmds.py)
and add it to `_COMMAND_MODULES`.
"""

from __future__ import annotations

import gc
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


# The youngest generation's collection threshold (Python's default: 700 allocations). A run
# allocates many short-lived messages and poses, few of them in reference cycles: at 10,000 the
# default experiment spends about 8 % less CPU, for barely more memory at its peak.
GC_YOUNG_THRESHOLD = 10_000


def main() -> None:
    """The console script: the app under a process-wide garbage collector setting (this is
    the application, not the library), then an exit that skips the final collection."""
    gc.set_threshold(GC_YOUNG_THRESHOLD, *gc.get_threshold()[1:])
    try:
        app()
    finally:
        # The process ends next, and the interpreter's last collection would walk every object
        # left (0.3-0.5 s after the default experiment) only to free memory the exit frees.
        # Frozen objects are not collected; files and processes are closed by then.
        gc.freeze()
