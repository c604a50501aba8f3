"""Commands about single runs: `run` and `trace`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from activeobs.cli.common import ScenarioArg, open_scenario, user_errors
from activeobs.core.atomic import write_bytes_atomic
from activeobs.core.errors import ActiveObsError
from activeobs.runtime.trace import read_trace, timeline


def run(
    scenario: ScenarioArg,
    scheme: Annotated[str, typer.Option(help="Observation scheme.")] = "active",
    seed: Annotated[int | None, typer.Option(help="Seed; default: the scenario's.")] = None,
    trace: Annotated[
        Path | None, typer.Option(help="Write the run trace (JSON lines) here.")
    ] = None,
    show: Annotated[bool, typer.Option(help="Print the behavior timeline.")] = True,
) -> None:
    """Run one scheme once and print what the robot did."""
    from activeobs.experiments.run import run_scenario

    with user_errors():
        loaded = open_scenario(scenario)
        artifacts = run_scenario(loaded, scheme, seed=seed)
    if trace is not None:
        write_bytes_atomic(trace, artifacts.trace)
    if show:
        import json

        records = [json.loads(line) for line in artifacts.trace.splitlines()]
        for line in timeline(records):
            typer.echo(line)
    m = artifacts.metrics
    typer.echo(
        f"{m.scheme}: {'success' if m.success else 'FAILED'}, {m.deliveries}/"
        f"{m.deliveries_planned} delivered, path {m.path_length_m:.1f} m, "
        f"time {m.total_time_s:.1f} s (task {m.task_time_s:.1f}, verify {m.verify_time_s:.1f}, "
        f"search {m.search_time_s:.1f}), failed behaviors {m.failed_task_behaviors}, "
        f"overruns {m.deadline_overruns}, replans {m.replans}"
    )
    if not m.success:
        raise typer.Exit(code=1)


def trace(
    path: Annotated[Path, typer.Argument(help="A trace file written by run or experiment.")],
    decisions: Annotated[bool, typer.Option(help="Show decisions with reasons.")] = True,
) -> None:
    """Print a run trace as a readable timeline."""
    with user_errors():
        if not path.is_file():
            raise ActiveObsError(f"{path}: no such trace file")
        try:
            lines = timeline(read_trace(path), decisions=decisions)
        except (ValueError, KeyError) as exc:
            raise ActiveObsError(f"{path}: not a run trace: {exc}") from None
    for line in lines:
        typer.echo(line)


def register(app: typer.Typer) -> None:
    app.command()(run)
    app.command()(trace)
