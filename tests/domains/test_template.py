"""The domain template of docs/domains.md, `examples/tidy_home/`, is a domain outside the package:
copied to a temporary folder, it runs end to end with the `activeobs` command and through the
Python API with every scheme, and a broken copy fails with one line naming the file and field."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.experiments.run import run_scenario
from activeobs.runtime.outcome import Outcome
from activeobs.scenario import load_scenario

REPO = Path(__file__).resolve().parents[2]
TEMPLATE = REPO / "examples" / "tidy_home"
TASKS = 3


def activeobs_command() -> list[str]:
    """The console script of this interpreter's environment, else the one on PATH, else the
    module."""
    script = Path(sys.executable).parent / "activeobs"
    if script.is_file():
        return [str(script)]
    found = shutil.which("activeobs")
    return [found] if found is not None else [sys.executable, "-m", "activeobs.cli"]


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*activeobs_command(), *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, "COLUMNS": "200"},
        timeout=300,
    )


def copy_template(to: Path) -> Path:
    shutil.copytree(TEMPLATE, to, ignore=shutil.ignore_patterns("__pycache__"))
    return to


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert text.count(old) == 1, f"{old!r} not once in {path}"
    path.write_text(text.replace(old, new), encoding="utf-8")


@pytest.fixture(scope="module")
def copied(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return copy_template(tmp_path_factory.mktemp("template") / "my_home")


def test_the_template_has_what_the_tutorial_says() -> None:
    names = {p.name for p in TEMPLATE.iterdir()}
    assert {"domain.pddl", "behaviors.yaml", "scenario.yaml", "README.md", "tidy.py"} <= names


def test_a_copy_runs_end_to_end_with_the_command(copied: Path, tmp_path: Path) -> None:
    elsewhere = tmp_path / "elsewhere"  # the domain is found from the scenario, not from here
    elsewhere.mkdir()
    result = run_cli("run", str(copied / "scenario.yaml"), cwd=elsewhere)
    assert result.returncode == 0, result.stdout + result.stderr
    assert f"RUN succeeded: all {TASKS} tasks done" in result.stdout
    assert f"active: succeeded, {TASKS}/{TASKS} delivered" in result.stdout
    assert f"why: all {TASKS} tasks done" in result.stdout
    assert "search(lies(blocks, ?)" in result.stdout  # nobody saw the blocks
    assert "teddy seen at bed" in result.stdout  # a child moved the teddy


@pytest.mark.parametrize("scheme", ["active", "reactive", "accompanying", "oracle"])
def test_a_copy_runs_with_every_scheme(copied: Path, scheme: str) -> None:
    scenario = load_scenario(copied / "scenario.yaml")
    assert scenario.domain == str(copied.resolve())
    artifacts = run_scenario(scenario, scheme)
    assert artifacts.outcome.outcome is Outcome.SUCCEEDED, artifacts.metrics.reason
    assert artifacts.metrics.deliveries == artifacts.metrics.deliveries_planned == TASKS


def test_the_plugin_is_optional(tmp_path: Path) -> None:
    folder = copy_template(tmp_path / "plain")
    edit(folder / "behaviors.yaml", "plugin: tidy.py:TidyHome\n", "")
    (folder / "tidy.py").unlink()
    artifacts = run_scenario(load_scenario(folder / "scenario.yaml"), "active")
    assert artifacts.outcome.outcome is Outcome.SUCCEEDED, artifacts.metrics.reason


def test_a_scenario_names_its_domain_relative_to_itself(tmp_path: Path) -> None:
    folder = copy_template(tmp_path / "domains" / "tidy_home")
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    scenario = scenarios / "evening.yaml"
    scenario.write_text(
        (folder / "scenario.yaml")
        .read_text(encoding="utf-8")
        .replace("\ndomain: .  ", "\ndomain: ../domains/tidy_home  ", 1),
        encoding="utf-8",
    )
    assert load_scenario(scenario).domain == str(folder.resolve())
    result = run_cli("validate", "scenarios/evening.yaml", cwd=tmp_path)
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.startswith(f"ok: tidy-home ({folder.resolve()}: 3 objects, 3 tasks")


@pytest.mark.parametrize("spec", ["./tidy_home", "tidy_home"])
def test_a_relative_domain_never_means_the_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, spec: str
) -> None:
    folder = copy_template(tmp_path / "scenario_here")
    copy_template(tmp_path / "tidy_home")  # in the working directory, not next to the scenario
    monkeypatch.chdir(tmp_path)
    edit(folder / "scenario.yaml", "\ndomain: .  ", f"\ndomain: {spec}  ")
    with pytest.raises(ScenarioError) as caught:
        load_scenario(folder / "scenario.yaml")
    (problem,) = caught.value.problems
    assert f"domain: unknown domain '{(folder / 'tidy_home').resolve()}'" in problem


def one_problem(result: subprocess.CompletedProcess[str]) -> str:
    """The one line of a user error: exit code 2, no traceback."""
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr
    (problem,) = result.stderr.splitlines()
    return problem


def test_a_typo_in_behaviors_yaml_names_the_file_and_field(tmp_path: Path) -> None:
    folder = copy_template(tmp_path / "typo")
    edit(folder / "behaviors.yaml", "    duration_s: 12.0 ", "    duration: 12.0 ")
    problem = one_problem(run_cli("run", str(folder / "scenario.yaml"), cwd=tmp_path))
    behaviors = folder.resolve() / "behaviors.yaml"
    line = _line_of(behaviors, "duration: 12.0")
    assert problem.startswith(f"{folder / 'scenario.yaml'}:9: domain: {behaviors}:{line}:")
    assert problem.endswith(
        ": task_behaviors.pick_up.duration: unknown key 'duration' (expected one of: skill, "
        "target, args, travel, duration_s, limit_s, cost); did you mean 'duration_s'?"
    )


def test_a_duration_of_a_behavior_the_domain_lacks(tmp_path: Path) -> None:
    folder = copy_template(tmp_path / "durations")
    edit(folder / "scenario.yaml", "durations_s: {pick_up: 12.0", "durations_s: {pickup: 12.0")
    problem = one_problem(run_cli("run", "durations/scenario.yaml", cwd=tmp_path))
    assert problem.startswith("durations/scenario.yaml:")
    assert problem.endswith(
        ": durations_s.pickup: unknown behavior of the tidy-home domain 'pickup' (expected one "
        "of: go, pick_up, put_away, search, verify); did you mean 'pick_up'?"
    )


def _line_of(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


def test_a_task_behavior_cannot_scan(tmp_path: Path) -> None:
    # scan is the observations' skill: a task behavior that scans has no skill goal.
    folder = copy_template(tmp_path / "scans")
    behaviors = folder.resolve() / "behaviors.yaml"
    line = _line_of(behaviors, "skill: pick")
    edit(folder / "behaviors.yaml", "skill: pick", "skill: scan")
    problem = one_problem(run_cli("validate", str(folder / "scenario.yaml"), cwd=tmp_path))
    assert problem.endswith(
        f"domain: {behaviors}:{line}: task_behaviors.pick_up.skill: unknown skill 'scan'; "
        "known: navigate, pick, place"
    )


def test_a_plugin_that_fails_to_import_is_one_line_at_validate(tmp_path: Path) -> None:
    folder = copy_template(tmp_path / "plugin")
    plugin = folder.resolve() / "tidy.py"
    plugin.write_text(plugin.read_text() + "import nonexistent_module_xyz\n")
    line = len(plugin.read_text().splitlines())
    problem = one_problem(run_cli("validate", str(folder / "scenario.yaml"), cwd=tmp_path))
    assert problem.endswith(
        f"plugin: {plugin}:{line} fails to load: ModuleNotFoundError: "
        "No module named 'nonexistent_module_xyz'"
    )


def test_a_plugin_class_the_file_lacks_is_named(tmp_path: Path) -> None:
    folder = copy_template(tmp_path / "plugin_class")
    edit(folder / "behaviors.yaml", "tidy.py:TidyHome", "tidy.py:Tidy")
    problem = one_problem(run_cli("validate", str(folder / "scenario.yaml"), cwd=tmp_path))
    assert problem.endswith(f"plugin: {folder.resolve() / 'tidy.py'} has no Tidy")
