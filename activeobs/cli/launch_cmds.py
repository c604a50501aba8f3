"""Commands for distributed runs: `launch` (everything) and `agent` (one agent, any host)."""

from __future__ import annotations

import tempfile
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from activeobs.cli.common import ScenarioArg, open_scenario, user_errors
from activeobs.core.atomic import write_bytes_atomic


class BusKind(StrEnum):
    ZENOH = "zenoh"
    INPROCESS = "inprocess"


def launch(
    scenario: ScenarioArg,
    bus: Annotated[BusKind, typer.Option(help="Where the agents run.")] = BusKind.ZENOH,
    scheme: Annotated[str, typer.Option(help="Observation scheme.")] = "active",
    seed: Annotated[int | None, typer.Option(help="Seed; default: the scenario's.")] = None,
    workdir: Annotated[
        Path | None, typer.Option(help="Spec, logs and the knowledge store; default: a temp dir.")
    ] = None,
    trace: Annotated[Path | None, typer.Option(help="Write the run trace here.")] = None,
    endpoint: Annotated[
        str | None,
        typer.Option(help="Where to listen, e.g. tcp/0.0.0.0:7447; default: loopback only."),
    ] = None,
    external: Annotated[
        str,
        typer.Option(help="Agents started elsewhere with `activeobs agent` (comma-separated)."),
    ] = "",
    transport_config: Annotated[
        Path | None,
        typer.Option(help="Transport settings: TLS, authentication (docs/distributed.md)."),
    ] = None,
) -> None:
    """Run the simulator and each agent in its own process, connected over Zenoh."""
    from activeobs.experiments.run import run_scenario

    with user_errors():
        loaded = open_scenario(scenario)
        if bus is BusKind.INPROCESS:
            artifacts = run_scenario(loaded, scheme, seed=seed)
            restarts: list[str] = []
        else:
            from activeobs.distributed.launcher import launch_run

            folder = workdir or Path(tempfile.mkdtemp(prefix="activeobs-launch-"))
            others = frozenset(n.strip() for n in external.split(",") if n.strip())
            if others:
                typer.echo(
                    f"waiting for {', '.join(sorted(others))}: run on their host "
                    f"`activeobs agent --spec {folder}/spec.json --agent NAME`"
                )
            artifacts, launched = launch_run(
                loaded,
                scheme,
                workdir=folder,
                seed=seed,
                endpoint=endpoint,
                external=others,
                transport_file=transport_config,
            )
            restarts = launched.restarts
            typer.echo(f"{len(launched.processes)} agent processes; logs in {folder}/logs")
    if trace is not None:
        write_bytes_atomic(trace, artifacts.trace)
    m = artifacts.metrics
    typer.echo(
        f"{m.scheme} over {bus}: {'success' if m.success else 'FAILED'}, {m.deliveries}/"
        f"{m.deliveries_planned} delivered, path {m.path_length_m:.1f} m, time "
        f"{m.total_time_s:.1f} s, {m.messages} messages"
        + (f", restarted: {', '.join(restarts)}" if restarts else "")
    )
    if not m.success:
        raise typer.Exit(code=1)


def agent(
    spec: Annotated[Path, typer.Option(help="The launch spec written by `launch`.")],
    name: Annotated[str, typer.Option("--agent", help="Which agent to run.")],
    transport_config: Annotated[
        Path | None, typer.Option(help="This host's transport settings (TLS, auth).")
    ] = None,
) -> None:
    """Run one agent for a distributed run (for example on another host)."""
    from activeobs.distributed.agent_process import main

    extra = ["--transport-config", str(transport_config)] if transport_config else []
    raise typer.Exit(code=main(["--spec", str(spec), "--agent", name, *extra]))


def register(app: typer.Typer) -> None:
    app.command()(launch)
    app.command()(agent)
