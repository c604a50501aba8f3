"""Commands about experiments: `experiment` and `plot`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from activeobs.cli.common import ScenarioArg, open_scenario, user_errors
from activeobs.core.errors import ActiveObsError
from activeobs.experiments.experiment import (
    RunKey,
    RunRecord,
    ratio,
    run_experiment,
    scenario_is_random,
    summarize,
)
from activeobs.schemes.registry import available_schemes

DEFAULT_SCHEMES = "active,reactive,accompanying,oracle"


def results_table(records: list[RunRecord], *, random: bool) -> Table:
    summaries = summarize(records)
    table = Table(title="Active observation vs. the baselines")
    for column in (
        "scheme",
        "success",
        "path (m)",
        "time (s)",
        "path / oracle",
        "time / oracle",
        "failed behaviors",
        "observations",
        "overruns",
    ):
        table.add_column(column, justify="left" if column == "scheme" else "right")
    for s in summaries:
        table.add_row(
            s.scheme,
            f"{s.success_rate:.0%}",
            f"{s.path_mean_m:.1f} ± {s.path_sd_m:.1f}",
            f"{s.time_mean_s:.1f} ± {s.time_sd_s:.1f}",
            "-" if s.path_ratio_to_oracle is None else f"{s.path_ratio_to_oracle:.2f}",
            "-" if s.time_ratio_to_oracle is None else f"{s.time_ratio_to_oracle:.2f}",
            f"{s.failed_mean:.1f}",
            f"{s.observations_mean:.1f}",
            str(s.overruns),
        )
    notes = []
    for other in ("reactive", "accompanying"):
        p, t = ratio(summaries, "active", other, "path"), ratio(summaries, "active", other, "time")
        if p is not None and t is not None:
            notes.append(f"active/{other}: path {p:.2f}, time {t:.2f}")
    if not random:
        notes.append(
            "the scenario has no randomness (no sensor noise, stochastic readers or "
            "timing jitter), so every run of a scheme is identical"
        )
    table.caption = "; ".join(notes)
    return table


def experiment(
    scenario: ScenarioArg,
    schemes: Annotated[str, typer.Option(help="Comma-separated scheme names.")] = DEFAULT_SCHEMES,
    runs: Annotated[
        int, typer.Option(min=1, help="Runs per scheme, seeds seed..seed+runs-1.")
    ] = 10,
    out: Annotated[Path, typer.Option(help="Output folder; reused folders resume.")] = Path(
        "results/library"
    ),
    jobs: Annotated[int, typer.Option(min=1, help="Worker processes.")] = 1,
    figures: Annotated[bool, typer.Option(help="Make the figures at the end.")] = True,
) -> None:
    """Run each scheme several times, print the comparison table, write results and figures."""
    console = Console()
    with user_errors():
        loaded = open_scenario(scenario)
        names = [s.strip() for s in schemes.split(",") if s.strip()]
        unknown = [n for n in names if n not in available_schemes()]
        if unknown or not names:
            raise ActiveObsError(
                f"--schemes: unknown scheme(s) {', '.join(unknown) or '(none given)'}; "
                f"expected a comma-separated list of: {', '.join(available_schemes())}"
            )
        with Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
            transient=True,
        ) as progress:
            task = progress.add_task("runs", total=len(names) * runs)

            def tick(key: RunKey, skipped: bool) -> None:
                note = " (already done)" if skipped else ""
                progress.update(task, advance=1, description=f"{key.stem}{note}")

            records = run_experiment(
                loaded, names, runs=runs, out_dir=out, jobs=jobs, progress=tick
            )
        console.print(results_table(records, random=scenario_is_random(loaded)))
        console.print(f"results: {out}/summary.csv, {out}/runs/, {out}/traces/")
        if figures:
            from activeobs.viz.figures import make_figures

            written = make_figures(out)
            console.print(f"figures: {out}/figures/ ({len(written)} files)")


def plot(
    folder: Annotated[Path, typer.Argument(help="An experiment output folder.")],
) -> None:
    """Remake the figures of an experiment from its result files."""
    from activeobs.viz.figures import make_figures

    with user_errors():
        written = make_figures(folder)
    for path in written:
        typer.echo(str(path))


def register(app: typer.Typer) -> None:
    app.command()(experiment)
    app.command()(plot)
