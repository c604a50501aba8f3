"""Commands for distributed runs: `launch` (everything) and `agent` (one agent, any host)."""

from __future__ import annotations

import tempfile
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from activeobs.cli.common import ScenarioArg, open_scenario, user_errors
from activeobs.core.atomic import write_bytes_atomic
from activeobs.core.errors import ActiveObsError

if TYPE_CHECKING:
    from activeobs.distributed.launcher import Launch

INTERRUPTED_EXIT_CODE = 130  # as a shell reports a process ended by SIGINT


class BusKind(StrEnum):
    ZENOH = "zenoh"
    INPROCESS = "inprocess"


class CallPath(StrEnum):
    SOCKET = "socket"
    ZENOH = "zenoh"


def launch(
    scenario: ScenarioArg,
    bus: Annotated[BusKind, typer.Option(help="Where the agents run.")] = BusKind.ZENOH,
    scheme: Annotated[str, typer.Option(help="Observation scheme.")] = "active",
    seed: Annotated[int | None, typer.Option(help="Seed; default: the scenario's.")] = None,
    workdir: Annotated[
        Path | None,
        typer.Option(help="Spec, logs, credentials and call journals; default: a temp dir."),
    ] = None,
    trace: Annotated[Path | None, typer.Option(help="Write the run trace here.")] = None,
    endpoint: Annotated[
        str | None,
        typer.Option(
            help="Where to listen, e.g. tls/192.0.2.10:7447 (beyond this host: with a "
            "--transport-config that allows it); default: a free loopback port."
        ),
    ] = None,
    external: Annotated[
        str,
        typer.Option(help="Agents started elsewhere with `activeobs agent` (comma-separated)."),
    ] = "",
    transport_config: Annotated[
        Path | None,
        typer.Option(
            help="Transport settings: TLS, authentication (docs/distributed.md); default: "
            "authentication with a password made for this run, in the work directory."
        ),
    ] = None,
    calls: Annotated[
        CallPath,
        typer.Option(
            help="How the runtime calls the agent processes it starts: on a Unix socket in "
            "the work directory (faster), or as Zenoh queries, as it calls --external agents."
        ),
    ] = CallPath.SOCKET,
) -> None:
    """Run the simulator and each agent in its own process, connected over Zenoh."""
    from activeobs.experiments.run import run_scenario

    others = frozenset(n.strip() for n in external.split(",") if n.strip())
    with user_errors():
        if trace is not None and not trace.parent.is_dir():
            raise ActiveObsError(f"--trace {trace}: there is no folder {trace.parent}")
        if workdir is not None and workdir.exists() and not workdir.is_dir():
            raise ActiveObsError(f"--workdir {workdir}: not a folder")
        loaded = open_scenario(scenario)
        if bus is BusKind.INPROCESS:
            if (
                others
                or endpoint is not None
                or transport_config is not None
                or calls is not CallPath.SOCKET
            ):
                raise ActiveObsError(
                    "--external, --endpoint, --transport-config and --calls need --bus zenoh"
                )
            artifacts = run_scenario(loaded, scheme, seed=seed)
            restarts: list[str] = []
        else:
            from activeobs.distributed.launcher import check_options, launch_run

            # Everything checked before a folder is made or a process started.
            check_options(
                loaded,
                scheme,
                endpoint=endpoint,
                external=others,
                transport_file=transport_config,
            )
            folder = workdir or Path(tempfile.mkdtemp(prefix="activeobs-launch-"))
            if others:
                typer.echo(
                    f"waiting for {', '.join(sorted(others))}: run on their host "
                    f"`activeobs agent --spec {folder}/spec.json --agent NAME`"
                )
            try:
                artifacts, launched = launch_run(
                    loaded,
                    scheme,
                    workdir=folder,
                    seed=seed,
                    endpoint=endpoint,
                    external=others,
                    transport_file=transport_config,
                    on_up=_say_up,
                    calls=calls.value,
                )
            except KeyboardInterrupt:
                typer.echo(f"interrupted: every agent process stopped; logs in {folder}/logs")
                raise typer.Exit(code=INTERRUPTED_EXIT_CODE) from None
            restarts = launched.restarts
            typer.echo(f"{len(launched.processes)} agent processes; logs in {folder}/logs")
            if launched.rejected:
                typer.echo(
                    f"{len(launched.rejected)} host replies rejected (not used), the first: "
                    f"{launched.rejected[0]}"
                )
    if trace is not None:
        write_bytes_atomic(trace, artifacts.trace)
    m = artifacts.metrics
    typer.echo(
        f"{m.scheme} over {bus}{'' if bus is BusKind.INPROCESS else f' (calls: {calls})'}: "
        f"{'success' if m.success else 'FAILED'}, {m.deliveries}/"
        f"{m.deliveries_planned} delivered, path {m.path_length_m:.1f} m, time "
        f"{m.total_time_s:.1f} s, {m.messages} messages"
        + (f", restarted: {', '.join(restarts)}" if restarts else "")
    )
    if not m.success:
        typer.echo(f"  {artifacts.outcome.reason}")
        raise typer.Exit(code=1)


def _say_up(launch: Launch) -> None:
    typer.echo(f"{len(launch.processes)} agents up in {launch.startup_s:.1f} s; running", err=True)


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
