"""Commands about scenario files: `validate` and `map`."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Annotated

import typer

from activeobs.cli.common import ScenarioArg, open_scenario, user_errors
from activeobs.scenario import Scenario

IMAGE_SUFFIXES = (".png", ".svg")


def summary(scenario: Scenario) -> str:
    """One line: what the scenario holds."""
    types = Counter(p.type for p in scenario.world.places)
    counts = [
        (len(scenario.objects), "object"),
        (len(scenario.tasks), "task"),
        *((n, t) for t, n in types.items()),
        (len(scenario.world.walls), "wall"),
        (len(scenario.movers.events), "mover event"),
    ]
    parts = ", ".join(f"{n} {_plural(word, n)}" for n, word in counts)
    return f"{scenario.name} ({scenario.domain}: {parts})"


def _plural(word: str, count: int) -> str:
    if count == 1:
        return word
    if word.endswith("lf"):
        return word[:-1] + "ves"
    return word + ("es" if word.endswith(("s", "sh", "ch", "x")) else "s")


def validate(scenario: ScenarioArg) -> None:
    """Check a scenario file and list every problem, one per line."""
    with user_errors():
        loaded = open_scenario(scenario)
    typer.echo(f"ok: {summary(loaded)}")


def map_command(
    scenario: ScenarioArg,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out",
            "-o",
            help="Image to write (.png or .svg). Default: <scenario name>-map.png here.",
            dir_okay=False,
        ),
    ] = None,
) -> None:
    """Draw the scenario's map: walls, shelves, tables, books and the start pose."""
    if out is not None and out.suffix.lower() not in IMAGE_SUFFIXES:
        raise typer.BadParameter(
            f"expected a {' or '.join(IMAGE_SUFFIXES)} file, got {out}", param_hint="--out"
        )
    with user_errors():
        loaded = open_scenario(scenario)
    # Imported here: matplotlib is slow to import and only this command needs it.
    from activeobs.viz.map_plot import render_map

    out_path = out if out is not None else Path(f"{loaded.name}-map.png")
    written = render_map(loaded, out_path)
    typer.echo(f"wrote {written}")


def register(app: typer.Typer) -> None:
    app.command("validate")(validate)
    app.command("map")(map_command)
