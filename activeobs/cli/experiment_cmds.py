"""Commands about experiments: `experiment` and `plot`."""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from activeobs.cli.common import ScenarioArg, open_scenario, prepare_output_folder, user_errors
from activeobs.experiments.experiment import (
    RunKey,
    RunRecord,
    ratio,
    run_experiment,
    scenario_is_random,
    summarize,
    varying_schemes,
    worst_outcome,
)
from activeobs.schemes.registry import ABLATION, scheme_list

DEFAULT_SCHEMES = "active,reactive,accompanying,oracle"

# Short headers keep the table within 80 columns; the key printed under it spells them out.
TABLE_KEY = (
    "ok: share of runs that did every task; path, time: mean ± sd; ratio: mean / the "
    "oracle's mean; fail: failed task behaviors per run; obs: observations per run; over: "
    "deadline overruns, all runs"
)


def results_table(records: list[RunRecord]) -> Table:
    table = Table(
        title="Active observation vs. the baselines",
        box=box.SIMPLE_HEAD,
        pad_edge=False,
        collapse_padding=True,
    )
    headers = ("scheme", "ok", "path m", "time s", "path\nratio", "time\nratio", "fail", "obs")
    for header in (*headers, "over"):
        table.add_column(header, justify="left" if header == "scheme" else "right")

    def ratio_text(value: float | None) -> str:
        return "-" if value is None else f"{value:.2f}"

    for s in summarize(records):
        table.add_row(
            s.scheme,
            f"{s.success_rate:.0%}",
            f"{s.path_mean_m:.1f} ± {s.path_sd_m:.1f}",
            f"{s.time_mean_s:.1f} ± {s.time_sd_s:.1f}",
            ratio_text(s.path_ratio_to_oracle),
            ratio_text(s.time_ratio_to_oracle),
            f"{s.failed_mean:.1f}",
            f"{s.observations_mean:.1f}",
            str(s.overruns),
        )
    return table


def table_notes(records: list[RunRecord], *, random: bool) -> list[str]:
    """What the table alone does not say: the paper's ratios and whether runs were identical."""
    summaries = summarize(records)
    notes = []
    for other in ("reactive", "accompanying"):
        p, t = ratio(summaries, "active", other, "path"), ratio(summaries, "active", other, "time")
        if p is not None and t is not None:
            notes.append(f"active/{other}: path {p:.2f}, time {t:.2f}")
    varying = varying_schemes(records)
    several = [s.scheme for s in summaries if s.runs > 1]
    if not random and not varying and several:
        notes.append(
            "every run of a scheme is identical: the scenario has no randomness (no sensor "
            "noise, stochastic readers or timing jitter), so the seed changes nothing"
        )
    elif not random and varying:
        notes.append(
            f"runs of {', '.join(varying)} differ although the scenario has no randomness: "
            "a determinism bug, please report it"
        )
    elif random:
        same = [s for s in several if s not in varying]
        if same:
            notes.append(f"runs of {', '.join(same)} are identical despite the scenario's noise")
    return notes


def _wrap(text: str, width: int) -> str:
    return textwrap.fill(text, width=width, initial_indent="  ", subsequent_indent="    ")


def _console_for(table: Table) -> Console:
    """A terminal's own width; otherwise (pipe, file, CI) wide enough for the table, where
    rich would otherwise assume 80 columns and fold the cells."""
    console = Console()
    if console.is_terminal:
        return console
    needed = Console(width=400).measure(table).maximum
    return Console(width=max(80, needed))


def experiment(
    scenario: ScenarioArg,
    schemes: Annotated[
        str,
        typer.Option(
            help="Comma-separated scheme specs: a name, or name:option=value,... "
            "(see the README's ablation section)."
        ),
    ] = DEFAULT_SCHEMES,
    ablation: Annotated[
        bool,
        typer.Option(
            help="Run the ablation instead: the paper's admission rule, on-the-way observations "
            "off, a max_detour_s sweep, the baselines with active's planning options."
        ),
    ] = False,
    runs: Annotated[
        int, typer.Option(min=1, help="Runs per scheme, seeds seed..seed+runs-1.")
    ] = 10,
    out: Annotated[
        Path | None,
        typer.Option(
            help="Output folder; reused folders resume. Default: results/SCENARIO "
            "(results/SCENARIO-ablation with --ablation)."
        ),
    ] = None,
    jobs: Annotated[int, typer.Option(min=1, help="Worker processes.")] = 1,
    figures: Annotated[bool, typer.Option(help="Make the figures at the end.")] = True,
    svg: Annotated[bool, typer.Option(help="Write the figures as SVG too (PNG always).")] = False,
) -> None:
    """Run each scheme several times, print the comparison table, write results and figures.

    A result already in the folder is used, unless its file cannot be read, is another run's
    (scheme, seed, scenario or version), or its trace is missing or incomplete: such a run is
    recomputed, and the output says which and why.

    Exit code: 0 when every run succeeded, 1 when some finished with explained failures, 3 when
    one stalled, 4 when one hit the time cap, 5 when one crashed (the worst case decides);
    2 for a usage error (a bad scenario, scheme or --out, refused before any run).
    """
    redone: list[str] = []
    with user_errors():
        loaded = open_scenario(scenario)
        names = list(ABLATION) if ablation else scheme_list(schemes)
        if out is None:
            out = Path("results") / (f"{loaded.name}-ablation" if ablation else loaded.name)
        prepare_output_folder(out, "--out")
        # No refresh thread: the bar redraws on each finished run, and worker processes are
        # forked while no other thread runs (see run_experiment).
        with Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=True,
            auto_refresh=False,
        ) as progress:
            task = progress.add_task("runs", total=len(names) * runs)

            def tick(key: RunKey, skipped: bool) -> None:
                note = " (already done)" if skipped else ""
                progress.update(task, advance=1, description=f"{key.stem}{note}")
                progress.refresh()

            def note_redo(key: RunKey, why: str) -> None:
                redone.append(f"recomputed {key.stem}: {why}")

            records = run_experiment(
                loaded, names, runs=runs, out_dir=out, jobs=jobs, progress=tick, redo=note_redo
            )
        table = results_table(records)
        console = _console_for(table)
        console.print(table)
        for note in table_notes(records, random=scenario_is_random(loaded)):
            console.print(_wrap(note, console.width), markup=False, highlight=False)
        console.print(_wrap(f"key: {TABLE_KEY}", console.width), markup=False, style="dim")
        # soft_wrap: a path stays on one line, whole for copying.
        console.print(
            f"results: {out}/summary.csv, {out}/runs/, {out}/traces/", markup=False, soft_wrap=True
        )
        if figures:
            from activeobs.viz.figures import make_figures

            formats = ("png", "svg") if svg else ("png",)
            written = make_figures(out, formats=formats, jobs=jobs)
            console.print(
                f"figures: {out}/figures/ ({len(written)} files)", markup=False, soft_wrap=True
            )
        for line in unsuccessful_runs(records):
            console.print(line, markup=False, highlight=False, soft_wrap=True)
        for line in redone:
            console.print(line, markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(code=worst_outcome(records).exit_code)


def unsuccessful_runs(records: list[RunRecord]) -> list[str]:
    """A line for every run that did not succeed: its outcome and its reason."""
    lines = []
    for rec in records:
        m = rec.metrics
        if m.outcome != "succeeded":
            lines.append(f"{m.scheme} seed {m.seed}: {m.outcome}: {m.reason}")
    return lines


def plot(
    folder: Annotated[Path, typer.Argument(help="An experiment output folder.")],
    svg: Annotated[bool, typer.Option(help="Write the figures as SVG too (PNG always).")] = False,
) -> None:
    """Remake the figures of an experiment from its result files."""
    from activeobs.viz.figures import make_figures

    with user_errors():
        written = make_figures(folder, formats=("png", "svg") if svg else ("png",))
    for path in written:
        typer.echo(str(path))


def register(app: typer.Typer) -> None:
    app.command()(experiment)
    app.command()(plot)
