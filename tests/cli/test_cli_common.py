"""The error helper every command uses: user errors exit 2 with a message, bugs propagate."""

from __future__ import annotations

import pytest
import typer
from typer.testing import CliRunner

from activeobs.cli.common import USER_ERROR_EXIT_CODE, user_errors
from activeobs.core.errors import ActiveObsError, ScenarioError


def _app(error: Exception) -> typer.Typer:
    app = typer.Typer()

    @app.callback()
    def _root() -> None:
        pass

    @app.command()
    def fail() -> None:
        with user_errors():
            raise error

    return app


def test_user_error_is_one_message_on_stderr_and_exit_2() -> None:
    error = ScenarioError(
        "s.yaml",
        ["s.yaml:3: objects[1].at: unknown place 'x' " + "y" * 150, "s.yaml:4: seed: expected"],
    )
    result = CliRunner().invoke(_app(error), ["fail"])
    assert result.exit_code == USER_ERROR_EXIT_CODE == 2
    assert result.stdout == ""
    # Not wrapped at the terminal width, and "[1]" is not eaten as rich markup.
    assert result.stderr.splitlines() == [
        "s.yaml: 2 problem(s)",
        "  - s.yaml:3: objects[1].at: unknown place 'x' " + "y" * 150,
        "  - s.yaml:4: seed: expected",
    ]


def test_a_single_problem_that_names_its_file_is_one_line() -> None:
    error = ScenarioError("s.yaml", ["s.yaml:3: seed: expected an integer, got 'x'"])
    result = CliRunner().invoke(_app(error), ["fail"])
    assert result.stderr == "s.yaml:3: seed: expected an integer, got 'x'\n"


def test_any_activeobs_error_is_reported() -> None:
    result = CliRunner().invoke(_app(ActiveObsError("no planner found")), ["fail"])
    assert result.exit_code == 2
    assert result.stderr == "no planner found\n"


def test_other_exceptions_are_bugs_and_propagate() -> None:
    with pytest.raises(ZeroDivisionError), user_errors():
        raise ZeroDivisionError("a real bug")
    result = CliRunner().invoke(_app(KeyError("bug")), ["fail"])
    assert result.exit_code == 1
    assert isinstance(result.exception, KeyError)
