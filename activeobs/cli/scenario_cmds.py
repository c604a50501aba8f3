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
    """Draw the scenario's map: walls, places, objects and the start pose."""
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


def migrate(
    old: Annotated[Path, typer.Argument(help="A version 1 scenario file.", show_default=False)],
    new: Annotated[Path, typer.Argument(help="Where to write version 2.", show_default=False)],
) -> None:
    """Convert a version 1 (library-only) scenario file to version 2, and check the result."""
    from activeobs.core.atomic import write_text_atomic
    from activeobs.core.errors import ScenarioError
    from activeobs.scenario.loader import parse_scenario
    from activeobs.scenario.migrate import migrate_v1
    from activeobs.scenario.yaml_io import dump_yaml, read_yaml

    with user_errors():
        if not old.is_file():
            raise ScenarioError(str(old), [f"{old}: no such file"])
        document = read_yaml(old.read_text(encoding="utf-8"), str(old))
        if not isinstance(document.data, dict):
            raise ScenarioError(str(old), [f"{old}: expected a mapping of scenario sections"])
        text = dump_yaml(migrate_v1(document.data, str(old)))
        parse_scenario(text, str(new), base_dir=new.parent)  # refuse to write what fails
        write_text_atomic(new, text)
    typer.echo(f"wrote {new}")


def register(app: typer.Typer) -> None:
    app.command("validate")(validate)
    app.command("map")(map_command)
    app.command("migrate")(migrate)
