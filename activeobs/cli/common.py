"""Helpers every command uses: the SCENARIO argument, turning user errors into exit code 2, and
checks of options made before any work starts (seeds, output folders and files)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from activeobs.core.errors import ActiveObsError
from activeobs.scenario import Scenario, load_scenario, packaged_scenarios

USER_ERROR_EXIT_CODE = 2
SEED_MAX = 2**32 - 1  # as a scenario's `seed`

ScenarioArg = Annotated[
    str,
    typer.Argument(
        metavar="SCENARIO",
        help="A scenario YAML file, or the name of a packaged scenario "
        f"({', '.join(packaged_scenarios())}).",
        show_default=False,
    ),
]


@contextmanager
def user_errors() -> Iterator[None]:
    """Report an ActiveObsError in red on stderr and exit with code 2, without a traceback.

    Any other exception is a bug in activeobs and propagates unchanged.
    """
    try:
        yield
    except ActiveObsError as exc:
        # soft_wrap: one problem stays on one line; markup off: "objects[1]" is not a style tag.
        Console(stderr=True, soft_wrap=True).print(
            str(exc), style="red", markup=False, highlight=False
        )
        raise typer.Exit(code=USER_ERROR_EXIT_CODE) from None


def open_scenario(scenario: str) -> Scenario:
    """Load the SCENARIO argument; call inside `user_errors()`."""
    return load_scenario(scenario)


def check_seed(seed: int | None, option: str = "--seed") -> None:
    """A seed is a whole number in [0, 2^32 - 1], like a scenario's `seed`."""
    if seed is not None and not 0 <= seed <= SEED_MAX:
        raise ActiveObsError(f"{option}: expected a whole number from 0 to {SEED_MAX}, got {seed}")


def _nearest_existing(path: Path) -> Path:
    for candidate in (path, *path.parents):
        if candidate.exists():
            return candidate
    return Path(".")


def _probe_writable(folder: Path, option: str, shown: Path) -> None:
    """Create and remove a file in `folder`: the only sure test (root, read-only mounts,
    /proc, full disks)."""
    try:
        fd, name = tempfile.mkstemp(dir=folder, prefix=".activeobs-probe-")
    except OSError as exc:
        raise ActiveObsError(
            f"{option} {shown}: cannot write in {folder} ({exc.strerror or exc})"
        ) from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


def prepare_output_folder(path: Path, option: str = "--out") -> Path:
    """Make `path` a folder this process can write in, or raise a one-line ActiveObsError:
    called before any work, so that a bad `--out` never costs a run."""
    if path.exists() and not path.is_dir():
        raise ActiveObsError(f"{option} {path}: is a file, not a folder")
    existing = _nearest_existing(path)
    if not existing.is_dir():
        raise ActiveObsError(f"{option} {path}: {existing} is a file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ActiveObsError(
            f"{option} {path}: cannot create the folder ({exc.strerror or exc})"
        ) from None
    _probe_writable(path, option, path)
    return path


def check_output_file(path: Path, option: str) -> None:
    """Make sure a file can be written at `path` (its folder is created if missing), or raise
    a one-line ActiveObsError: called before any work, so that a bad path never costs a run."""
    if path.is_dir():
        raise ActiveObsError(f"{option} {path}: is a folder; expected a file name")
    if path.name in ("", ".", ".."):
        raise ActiveObsError(f"{option} {path}: expected a file name")
    existing = _nearest_existing(path.parent)
    if not existing.is_dir():
        raise ActiveObsError(f"{option} {path}: {existing} is a file, not a folder")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ActiveObsError(
            f"{option} {path}: cannot create the folder {path.parent} ({exc.strerror or exc})"
        ) from None
    _probe_writable(path.parent, option, path)
