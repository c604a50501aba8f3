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
    """Run one scheme once and print what the robot did, how the run ended and why.

    Exit code: 0 every task done, 1 finished with explained failures, 3 stalled (what each
    agent waited for is printed), 4 stopped by the time cap, 5 an agent crashed; 2 for a
    usage error.
    """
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
        f"{m.scheme}: {m.outcome}, {m.deliveries}/"
        f"{m.deliveries_planned} delivered, path {m.path_length_m:.1f} m, "
        f"time {m.total_time_s:.1f} s (task {m.task_time_s:.1f}, verify {m.verify_time_s:.1f}, "
        f"search {m.search_time_s:.1f}), failed behaviors {m.failed_task_behaviors}, "
        f"overruns {m.deadline_overruns}, replans {m.replans}"
    )
    typer.echo(f"why: {m.reason}")
    stalled = artifacts.outcome.stalled
    if stalled is not None:
        for wait in stalled.agents:
            if wait.waiting_for or wait.last_topic:
                said = f"; last said {wait.last_topic} at {wait.last_t_s:.1f} s"
                typer.echo(
                    f"  {wait.agent}: {wait.waiting_for or '-'}{said if wait.last_topic else ''}"
                )
    raise typer.Exit(code=artifacts.outcome.outcome.exit_code)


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
