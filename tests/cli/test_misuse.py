"""Command-line misuse (issue #11, "Command line"): each mistake is refused before any work with
one line on stderr and exit code 2 (USER_ERROR_EXIT_CODE), never a traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from activeobs.cli import experiment_cmds
from activeobs.cli.common import USER_ERROR_EXIT_CODE
from activeobs.cli.main import app

runner = CliRunner()
SCENARIO = str(Path(__file__).resolve().parent.parent / "scenarios" / "no_moves.yaml")


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """Records any run or experiment started: a refused option must start none."""
    started: list[str] = []

    def fake_run(*args: object, **kwargs: object) -> None:
        started.append("run")
        raise AssertionError("a run started")

    def fake_experiment(*args: object, **kwargs: object) -> None:
        started.append("experiment")
        raise AssertionError("an experiment started")

    import activeobs.experiments.run

    monkeypatch.setattr(activeobs.experiments.run, "run_scenario", fake_run)
    monkeypatch.setattr(experiment_cmds, "run_experiment", fake_experiment)
    return started


def _refused(args: list[str]) -> str:
    result = runner.invoke(app, args)
    assert result.exit_code == USER_ERROR_EXIT_CODE == 2, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    return lines[0]


def _experiment(out: str) -> list[str]:
    return ["experiment", SCENARIO, "--schemes", "active", "--runs", "1", "--out", out]


def test_experiment_out_that_is_a_file(tmp_path: Path, no_work: list[str]) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("mine")
    assert _refused(_experiment(str(a_file))) == f"--out {a_file}: is a file, not a folder"
    assert a_file.read_text() == "mine" and not no_work


def test_experiment_out_under_a_file(tmp_path: Path, no_work: list[str]) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("mine")
    under = a_file / "deeper" / "out"
    assert _refused(_experiment(str(under))) == f"--out {under}: {a_file} is a file, not a folder"
    assert not no_work


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc")
def test_experiment_out_in_proc(no_work: list[str]) -> None:
    line = _refused(_experiment("/proc/x"))
    assert line.startswith("--out /proc/x: cannot create the folder (")
    assert not no_work


@pytest.mark.parametrize("seed", ["-1", str(2**32), str(-(2**40))])
def test_run_with_a_seed_out_of_range(seed: str, no_work: list[str]) -> None:
    line = _refused(["run", SCENARIO, "--seed", seed])
    assert line == f"--seed: expected a whole number from 0 to {2**32 - 1}, got {seed}"
    assert not no_work


def test_run_trace_into_a_folder_is_refused_before_the_run(
    tmp_path: Path, no_work: list[str]
) -> None:
    assert _refused(["run", SCENARIO, "--trace", str(tmp_path)]) == (
        f"--trace {tmp_path}: is a folder; expected a file name"
    )
    assert not no_work  # was: refused only after the whole run, with a traceback


def test_run_trace_under_a_file_is_refused_before_the_run(
    tmp_path: Path, no_work: list[str]
) -> None:
    a_file = tmp_path / "file"
    a_file.write_text("mine")
    target = a_file / "t.jsonl"
    assert _refused(["run", SCENARIO, "--trace", str(target)]) == (
        f"--trace {target}: {a_file} is a file, not a folder"
    )
    assert not no_work


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc")
def test_run_trace_in_proc_is_refused_before_the_run(no_work: list[str]) -> None:
    line = _refused(["run", SCENARIO, "--trace", "/proc/x/t.jsonl"])
    assert line.startswith("--trace /proc/x/t.jsonl: cannot create the folder /proc/x (")
    assert not no_work


def test_run_with_an_unknown_scheme_is_refused_before_the_run(no_work: list[str]) -> None:
    assert "unknown scheme 'passive'" in _refused(["run", SCENARIO, "--scheme", "passive"])
    assert not no_work


def test_run_trace_is_written_where_asked(tmp_path: Path) -> None:
    target = tmp_path / "new" / "folder" / "t.jsonl"
    result = runner.invoke(app, ["run", SCENARIO, "--trace", str(target), "--no-show"])
    assert result.exit_code == 0, result.output
    assert (
        target.read_bytes()
        .splitlines()[-1]
        .startswith(b'{"from":"trace","msg":{"type":"trace_end"')
    )
    assert not [p for p in target.parent.iterdir() if p != target]  # no probe file left


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda d: d / "missing", "{path}: no such folder"),
        (lambda d: d, "{path}: no runs/ folder; is this an experiment folder?"),
        (lambda d: (d / "f").write_text("x") and d / "f",
         "{path}: not a folder; expected an experiment folder"),
    ],
    ids=["missing", "not-an-experiment", "a-file"],
)  # fmt: skip
def test_plot_on_a_bad_folder(tmp_path: Path, make, message: str) -> None:
    path = make(tmp_path)
    assert _refused(["plot", str(path)]) == message.format(path=path)


def test_a_misuse_from_the_console_script_is_one_line_and_exit_2(tmp_path: Path) -> None:
    # The real entry point, in a process of its own: no traceback reaches the terminal.
    for args in (["run", SCENARIO, "--seed", "-1"], ["run", SCENARIO, "--trace", str(tmp_path)]):
        done = subprocess.run(
            [sys.executable, "-m", "activeobs.cli", *args],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert done.returncode == 2, done.stderr
        assert done.stdout == ""
        assert len(done.stderr.strip().splitlines()) == 1, done.stderr
        assert "Traceback" not in done.stderr
