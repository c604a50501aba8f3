"""`activeobs validate` and `activeobs map` through typer's CliRunner."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from activeobs.cli.main import app
from activeobs.scenario import default_scenario_path

runner = CliRunner()


def test_help_lists_the_commands() -> None:
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0
    assert "validate" in result.stdout
    assert "map" in result.stdout


@pytest.mark.parametrize("argument", ["library", str(default_scenario_path())])
def test_validate_ok(argument: str) -> None:
    result = runner.invoke(app, ["validate", argument])
    assert result.exit_code == 0, result.output
    assert result.stdout == (
        "ok: library (library: 3 objects, 3 tasks, 6 shelves, 4 tables, 0 walls, 2 mover events)\n"
    )
    assert result.stderr == ""


def test_validate_bad_file_exits_2_with_every_problem(tmp_path: Path) -> None:
    text = default_scenario_path().read_text(encoding="utf-8")
    text = text.replace("schema_version: 2\n", "schema_version: 2\nobjectz: []\n", 1)
    text = text.replace("  jitter_fraction: 0.05", "  jitter_fraction: -0.05", 1)
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    bookz_line = text.splitlines().index("objectz: []") + 1
    scan_line = next(i for i, x in enumerate(text.splitlines(), 1) if "jitter_fraction: -0.05" in x)

    result = runner.invoke(app, ["validate", str(path)])

    assert result.exit_code == 2
    assert result.stdout == ""
    assert "Traceback" not in result.output
    lines = result.stderr.splitlines()
    assert lines[0] == f"{path}: 2 problem(s)"
    assert lines[1].startswith(f"  - {path}:{bookz_line}: objectz: unknown key 'objectz' (expected")
    assert lines[1].endswith("did you mean 'objects'?")
    assert lines[2] == (
        f"  - {path}:{scan_line}: simulation.jitter_fraction: expected a number >= 0, got -0.05"
    )


def test_validate_unknown_name_exits_2() -> None:
    result = runner.invoke(app, ["validate", "libary"])
    assert result.exit_code == 2
    expected = "libary: no such file, and no packaged scenario of that name"
    assert f"{expected} (hospital, library, warehouse)" in result.stderr
    assert result.stderr.count("\n") == 1  # one line
    assert "Traceback" not in result.output


def test_validate_needs_an_argument() -> None:
    result = runner.invoke(app, ["validate"])
    assert result.exit_code == 2
    assert "Missing argument" in result.output


def test_map_rejects_an_unknown_image_type(tmp_path: Path) -> None:
    result = runner.invoke(app, ["map", "library", "--out", str(tmp_path / "map.jpg")])
    assert result.exit_code == 2
    assert "expected a .png or .svg file" in result.output
    assert not (tmp_path / "map.jpg").exists()


def test_map_bad_scenario_exits_2(tmp_path: Path) -> None:
    path = tmp_path / "broken.yaml"
    path.write_text("name: [\n", encoding="utf-8")
    result = runner.invoke(app, ["map", str(path), "--out", str(tmp_path / "m.png")])
    assert result.exit_code == 2
    assert f"{path}:2:1: not valid YAML" in result.stderr
    assert "Traceback" not in result.output


def test_map_writes_a_png(tmp_path: Path) -> None:
    # Skips only while activeobs.viz.map_plot (another engineer's module) does not exist yet.
    pytest.importorskip("activeobs.viz.map_plot")
    out = tmp_path / "library-map.png"
    result = runner.invoke(app, ["map", "library", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert result.stdout == f"wrote {out}\n"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_map_default_output_is_named_after_the_scenario(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("activeobs.viz.map_plot")
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["map", "library"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "library-map.png").is_file()
