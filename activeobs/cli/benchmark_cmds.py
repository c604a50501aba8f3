"""`activeobs benchmark random`: every scheme on many random libraries."""

from __future__ import annotations

import io
import textwrap
from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from activeobs.cli.common import user_errors
from activeobs.core.atomic import write_text_atomic
from activeobs.core.errors import ActiveObsError
from activeobs.experiments.benchmark import (
    DEFAULT_SCHEMES,
    REFERENCE_SCHEME,
    BenchmarkConfig,
    BenchmarkRecord,
    MeanInterval,
    exit_code,
    not_succeeded,
    run_benchmark,
    summarize_benchmark,
)
from activeobs.experiments.experiment import RunKey
from activeobs.experiments.random_worlds import PROFILES
from activeobs.runtime.outcome import Outcome
from activeobs.schemes.registry import available_schemes, get_scheme

TABLE_KEY = (
    "time, path: mean over layouts of the scheme's value / the oracle's on the same layout, "
    "with a 95 % t-interval of that mean, over the n layouts where both runs succeeded; "
    "delivered: tasks delivered / tasks, all runs; ok, fail, stall, cap, crash: runs that "
    "succeeded, failed with their reasons, stalled, were still working at the time cap, "
    "raised; over: deadline overruns (runs with any)"
)


def _interval_text(value: MeanInterval | None) -> str:
    if value is None:
        return "-"
    if value.low is None or value.high is None:
        return f"{value.mean:.2f}"
    return f"{value.mean:.2f} [{value.low:.2f}, {value.high:.2f}]"


def results_table(records: list[BenchmarkRecord], title: str) -> Table:
    table = Table(title=title, box=box.SIMPLE_HEAD, pad_edge=False, collapse_padding=True)
    headers = ("scheme", "runs", "time / oracle", "path / oracle", "n", "delivered")
    for header in (*headers, "ok", "fail", "stall", "cap", "crash", "over"):
        table.add_column(header, justify="left" if header == "scheme" else "right")
    for row in summarize_benchmark(records):
        n = row.time_ratio.n if row.time_ratio is not None else 0
        table.add_row(
            row.scheme,
            str(row.runs),
            _interval_text(row.time_ratio),
            _interval_text(row.path_ratio),
            str(n),
            f"{row.delivered}/{row.planned} ({row.delivered_share:.0%})",
            str(row.count(Outcome.SUCCEEDED)),
            str(row.count(Outcome.FAILED)),
            str(row.count(Outcome.STALLED)),
            str(row.count(Outcome.CAPPED)),
            str(row.count(Outcome.CRASHED)),
            f"{row.overruns} ({row.runs_with_overruns})",
        )
    return table


def failure_lines(records: list[BenchmarkRecord]) -> list[str]:
    """One line per run that did not succeed: seed, scheme, outcome and why."""
    lines = []
    for rec in not_succeeded(records):
        m = rec.metrics
        why = m.reason
        if rec.crash is not None:
            why = f"{rec.crash.exception}: {rec.crash.message} (at {rec.crash.where})"
        lines.append(
            f"seed {rec.layout_seed:>4}  {m.scheme:<13} {m.outcome:<9} "
            f"{m.deliveries}/{m.deliveries_planned} delivered, {m.total_time_s:.0f} s: {why}"
        )
    return lines


def _scheme_names(text: str) -> tuple[str, ...]:
    """The --schemes list: each name checked by building its scheme, without repeats."""
    names: list[str] = []
    for piece in (p.strip() for p in text.split(",")):
        if not piece:
            continue
        try:
            names.append(get_scheme(piece).name)
        except ActiveObsError as exc:
            raise ActiveObsError(f"--schemes: {exc}") from None
    if not names:
        raise ActiveObsError(
            f"--schemes: no scheme given; expected a list of: {', '.join(available_schemes())}"
        )
    return tuple(dict.fromkeys(names))


def _wrap(text: str, width: int) -> str:
    return textwrap.fill(text, width=width, initial_indent="  ", subsequent_indent="    ")


def _plain_text(table: Table, records: list[BenchmarkRecord]) -> str:
    """The table, its key and every run that did not succeed, as plain text for table.txt."""
    buffer = io.StringIO()
    width = max(100, Console(width=400).measure(table).maximum)
    console = Console(file=buffer, width=width, color_system=None, force_terminal=False)
    console.print(table)
    console.print(_wrap(f"key: {TABLE_KEY}", width), markup=False, highlight=False)
    lines = failure_lines(records)
    console.print(f"\nRuns that did not succeed: {len(lines)}", markup=False, highlight=False)
    for line in lines:
        console.print(line, markup=False, highlight=False, soft_wrap=True)
    return buffer.getvalue()


# Paragraphs as single lines: typer keeps the line breaks of every paragraph but the first.
RANDOM_HELP = "\n\n".join(
    (
        "Run every scheme on random libraries (seeds SEED..SEED+LAYOUTS-1) and compare them "
        "with the oracle.",
        "Writes each layout's scenario (layouts/), every run's record and trace (runs/, "
        "traces/), summary.csv, table.txt and figures/benchmark.png (and .svg with --svg) "
        "into OUT; an existing folder resumes and never redoes a finished run. A run that "
        "raises is recorded as crashed, and the benchmark goes on.",
        "Exit code: 0 when every run finished (succeeded, or failed with its reasons); 5 when "
        "a run crashed, else 3 when a run stalled, else 4 when a run was still working at its "
        "time cap (a stall); 2 for a bad option or output folder.",
    )
)

MAX_LISTED = 30  # runs listed on the terminal; table.txt lists them all


def random_benchmark(
    layouts: Annotated[int, typer.Option(min=1, help="Number of random layouts.")] = 50,
    seed: Annotated[
        int, typer.Option(min=0, help="Seed of the first layout; then seed+1, ...")
    ] = 1,
    jobs: Annotated[int, typer.Option(min=1, help="Worker processes (layouts in parallel).")] = 1,
    out: Annotated[Path, typer.Option(help="Output folder; reused folders resume.")] = Path(
        "results/benchmark"
    ),
    schemes: Annotated[
        str, typer.Option(help="Comma-separated scheme names; the oracle is the reference.")
    ] = ",".join(DEFAULT_SCHEMES),
    profile: Annotated[
        str, typer.Option(help=f"Generator profile: {', '.join(PROFILES)}.")
    ] = "default",
    figures: Annotated[bool, typer.Option(help="Make the figure at the end.")] = True,
    svg: Annotated[bool, typer.Option(help="Write the figure as SVG too.")] = False,
) -> None:
    """Run every scheme on random libraries and compare them with the oracle (see RANDOM_HELP)."""
    with user_errors():
        names = _scheme_names(schemes)
        if profile not in PROFILES:
            raise ActiveObsError(
                f"--profile: unknown profile {profile!r}; expected one of: {', '.join(PROFILES)}"
            )
        config = BenchmarkConfig(
            layouts=layouts,
            first_seed=seed,
            schemes=names,
            profile=PROFILES[profile],
        )
        # No refresh thread: worker processes are forked while no other thread runs.
        with Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=True,
            auto_refresh=False,
        ) as progress:
            task = progress.add_task("runs", total=len(config.run_keys()))

            def tick(key: RunKey, skipped: bool) -> None:
                note = " (already done)" if skipped else ""
                progress.update(task, advance=1, description=f"{key.stem}{note}")
                progress.refresh()

            records = run_benchmark(config, out, jobs=jobs, progress=tick)
        last = seed + layouts - 1
        title = f"Randomized benchmark: {layouts} layouts (profile {profile}, seeds {seed}-{last})"
        table = results_table(records, title)
        write_text_atomic(out / "table.txt", _plain_text(table, records))
        console = Console()
        if not console.is_terminal:
            console = Console(width=max(100, Console(width=400).measure(table).maximum))
        console.print(table)
        console.print(_wrap(f"key: {TABLE_KEY}", console.width), markup=False, style="dim")
        if REFERENCE_SCHEME not in config.schemes:
            console.print("  no ratios: the oracle was not among the schemes", markup=False)
        lines = failure_lines(records)
        console.print(f"Runs that did not succeed: {len(lines)}", markup=False, highlight=False)
        for line in lines[:MAX_LISTED]:
            console.print(line, markup=False, highlight=False, soft_wrap=True)
        if len(lines) > MAX_LISTED:
            console.print(f"... and {len(lines) - MAX_LISTED} more in {out}/table.txt")
        console.print(
            f"results: {out}/table.txt, {out}/summary.csv, {out}/runs/, {out}/traces/, "
            f"{out}/layouts/",
            markup=False,
            soft_wrap=True,
        )
        if figures:
            from activeobs.viz.benchmark_figure import save_benchmark_figure

            formats = ("png", "svg") if svg else ("png",)
            written = save_benchmark_figure(records, out, title=title, formats=formats)
            console.print(f"figures: {', '.join(map(str, written))}", markup=False, soft_wrap=True)
    code = exit_code(records)
    if code:
        raise typer.Exit(code=code)


def register(app: typer.Typer) -> None:
    # A fresh group per application: `build_app` may be called more than once.
    group = typer.Typer(
        name="benchmark",
        help="Benchmarks that look for breakage: many generated worlds, every scheme.",
        no_args_is_help=True,
    )
    group.command("random", help=RANDOM_HELP)(random_benchmark)
    app.add_typer(group)
