"""`activeobs experiment` and `activeobs plot` through typer's CliRunner (not a terminal)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from activeobs.cli.main import app

runner = CliRunner()
SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
MISSING_BOOK = str(SCENARIOS / "missing_book.yaml")
FIGURE_STEMS = ("trajectories", "path_time", "step_times", "timeline")


@pytest.fixture(scope="module")
def experiment(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """An experiment made by the command, figures included; returns its folder and stdout."""
    out = tmp_path_factory.mktemp("cli") / "exp"
    args = ["experiment", MISSING_BOOK, "--schemes", "active,reactive,oracle", "--runs", "2"]
    result = runner.invoke(app, [*args, "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out, result.stdout


def test_table_fits_80_columns_with_every_scheme(experiment: tuple[Path, str]) -> None:
    out, stdout = experiment
    lines = stdout.splitlines()
    table_and_notes = [line for line in lines if not line.startswith(("results: ", "figures: "))]
    assert max(len(line) for line in table_and_notes) <= 80
    assert any(line.startswith("results: ") and str(out) in line for line in lines)
    header = next(line for line in lines if line.split()[:2] == ["scheme", "ok"])
    assert header.split() == ["scheme", "ok", "path", "m", "time", "s"] + ["ratio"] * 2 + [
        "fail",
        "obs",
        "over",
    ]
    rows = {
        cells[0]: cells
        for cells in (line.split() for line in lines)
        if cells[:1] in (["active"], ["reactive"], ["oracle"])
    }
    assert sorted(rows) == ["active", "oracle", "reactive"]
    assert rows["oracle"][1] == "100%"
    assert rows["oracle"][8:10] == ["1.00", "1.00"]  # the oracle's ratios to itself


def test_notes_say_the_ratios_and_that_runs_are_identical(experiment: tuple[Path, str]) -> None:
    _, stdout = experiment
    text = " ".join(stdout.split())
    assert "active/reactive: path " in text
    assert "every run of a scheme is identical: the scenario has no randomness" in text
    assert "figures: " in text


def test_noisy_runs_are_not_called_identical(tmp_path: Path) -> None:
    args = ["experiment", str(SCENARIOS / "noisy.yaml"), "--schemes", "active", "--runs", "3"]
    result = runner.invoke(app, [*args, "--out", str(tmp_path), "--no-figures"])
    assert result.exit_code == 0, result.output
    assert "identical" not in result.stdout
    assert not (tmp_path / "figures").exists()


def test_plot_remakes_the_figures_from_the_result_files(
    experiment: tuple[Path, str], tmp_path: Path
) -> None:
    out, _ = experiment
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    before = {p.name: p.read_bytes() for p in (copy / "figures").iterdir()}
    assert sorted(before) == sorted(f"{stem}.png" for stem in FIGURE_STEMS)
    shutil.rmtree(copy / "figures")

    result = runner.invoke(app, ["plot", str(copy)])

    assert result.exit_code == 0, result.output
    assert sorted(Path(line).name for line in result.stdout.split()) == sorted(before)
    assert {p.name: p.read_bytes() for p in (copy / "figures").iterdir()} == before


def test_plot_svg_adds_svg_files_and_png_alone_removes_them_again(
    experiment: tuple[Path, str], tmp_path: Path
) -> None:
    out, _ = experiment
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    png = {p.name: p.read_bytes() for p in (copy / "figures").iterdir()}

    assert runner.invoke(app, ["plot", str(copy), "--svg"]).exit_code == 0
    names = sorted(p.name for p in (copy / "figures").iterdir())
    assert names == sorted([*png, *(f"{stem}.svg" for stem in FIGURE_STEMS)])
    assert all(b"<svg" in (copy / "figures" / f"{s}.svg").read_bytes()[:1000] for s in FIGURE_STEMS)

    # Without --svg the older SVG files would show older results: they go.
    assert runner.invoke(app, ["plot", str(copy)]).exit_code == 0
    assert {p.name: p.read_bytes() for p in (copy / "figures").iterdir()} == png


def _broken(kind: str, experiment: Path, tmp_path: Path) -> Path:
    folder = tmp_path / kind
    if kind == "missing":
        return folder
    if kind == "empty":
        folder.mkdir()
        return folder
    shutil.copytree(experiment, folder)
    if kind == "corrupt-run":
        next((folder / "runs").glob("*.json")).write_text('{"metrics": 1}')
    elif kind == "no-trace":
        shutil.rmtree(folder / "traces")
    elif kind == "no-scenario":
        (folder / "scenario.yaml").unlink()
    return folder


@pytest.mark.parametrize(
    ("kind", "message"),
    [
        ("missing", "no such folder"),
        ("empty", "no runs/ folder; is this an experiment folder?"),
        ("corrupt-run", "not a run result"),
        ("no-trace", "trace missing; rerun the experiment"),
        ("no-scenario", "scenario.yaml: missing"),
    ],
)
def test_plot_of_a_bad_folder_exits_2_with_a_clear_message(
    experiment: tuple[Path, str], tmp_path: Path, kind: str, message: str
) -> None:
    folder = _broken(kind, experiment[0], tmp_path)
    result = runner.invoke(app, ["plot", str(folder)])
    assert result.exit_code == 2
    assert message in " ".join(result.stderr.split())
    assert "Traceback" not in result.output
    assert result.stdout == ""


def test_experiment_with_an_unknown_scheme_exits_2(tmp_path: Path) -> None:
    args = ["experiment", MISSING_BOOK, "--schemes", "active,passive", "--out", str(tmp_path)]
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert "--schemes: unknown scheme 'passive'; known schemes: " in result.stderr
    assert not (tmp_path / "runs").exists()


def test_experiment_into_a_folder_of_another_scenario_exits_2(
    experiment: tuple[Path, str], tmp_path: Path
) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(experiment[0], copy)
    args = ["experiment", str(SCENARIOS / "no_moves.yaml"), "--runs", "1", "--out", str(copy)]
    result = runner.invoke(app, args)
    assert result.exit_code == 2
    assert "holds results of another experiment" in " ".join(result.stderr.split())
    assert "Traceback" not in result.output
