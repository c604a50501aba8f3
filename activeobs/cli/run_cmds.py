"""Commands about single runs: `run` and `trace`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from activeobs.cli.common import (
    ScenarioArg,
    check_output_file,
    check_seed,
    open_scenario,
    user_errors,
)
from activeobs.core.atomic import write_bytes_atomic
from activeobs.core.errors import ActiveObsError
from activeobs.runtime.trace import TraceError, load_trace, timeline

# `activeobs trace`: 0 a whole trace; 2 not a trace, or incomplete without --partial; 1 an
# incomplete trace printed with --partial.
TRACE_INCOMPLETE_EXIT_CODE = 1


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
    usage error (a bad scenario, scheme, seed or --trace path, refused before the run).
    """
    from activeobs.experiments.run import run_scenario
    from activeobs.schemes.registry import get_scheme

    with user_errors():
        check_seed(seed)
        if trace is not None:
            check_output_file(trace, "--trace")
        loaded = open_scenario(scenario)
        chosen = get_scheme(scheme)
        artifacts = run_scenario(loaded, chosen, seed=seed)
        if trace is not None:
            try:
                write_bytes_atomic(trace, artifacts.trace)
            except OSError as exc:  # the folder changed during the run
                raise ActiveObsError(f"--trace {trace}: cannot write: {exc.strerror}") from None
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
    partial: Annotated[
        bool, typer.Option(help="Print an incomplete trace (no closing record) as far as it goes.")
    ] = False,
) -> None:
    """Print a run trace as a readable timeline.

    Every line must be a trace record, and a whole trace ends with a closing record. Exit code:
    0 a whole trace; 2 a file that is not a trace (the first bad line is named) or, without
    --partial, an incomplete one; 1 an incomplete trace printed with --partial.
    """
    with user_errors():
        if path.exists() and not path.is_file():
            raise ActiveObsError(f"{path}: not a file")
        if not path.is_file():
            raise ActiveObsError(f"{path}: no such trace file")
        try:
            loaded = load_trace(path)
        except TraceError as exc:
            raise ActiveObsError(str(exc)) from None
        incomplete = loaded.incomplete_reason()
        if incomplete is not None and not partial:
            raise ActiveObsError(f"{incomplete}; --partial prints what it holds")
        lines = timeline(loaded.records, decisions=decisions)
    for line in lines:
        typer.echo(line)
    if incomplete is not None:
        typer.echo(f"INCOMPLETE: {incomplete}")
        raise typer.Exit(code=TRACE_INCOMPLETE_EXIT_CODE)


def register(app: typer.Typer) -> None:
    app.command()(run)
    app.command()(trace)
