"""Planner adapters: statuses, the hard deadline, determinism, the registry."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from unified_planning.model import Problem

from activeobs.planning import (
    FAST_DOWNWARD_CONFIGS,
    FastDownwardPlanner,
    PlanStatus,
    PyperplanPlanner,
    TaskPlanner,
    available_planners,
    engines,
    make_planner,
    planner_names,
    without_action_costs,
)
from activeobs.planning.process import ProcessOutcome, run_until

needs_pyperplan = pytest.mark.skipif(
    "pyperplan" not in available_planners(), reason="pyperplan is not installed"
)


def _processes_named(name: str) -> set[int]:
    """Pids of every process (zombies too) whose command name is `name`."""
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if (entry / "comm").read_text().strip() == name:
                    found.add(int(entry.name))
            except OSError:
                continue  # it ended while we looked
    return found


# -- registry ----------------------------------------------------------------------------------


def test_make_planner_knows_its_engines() -> None:
    assert planner_names() == ("fast-downward", "pyperplan")
    planner = make_planner("fast-downward")
    assert isinstance(planner, FastDownwardPlanner)
    assert planner.name == "fast-downward"
    assert planner.config == "anytime"


def test_make_planner_lists_the_known_names_for_an_unknown_one() -> None:
    with pytest.raises(ValueError, match="fast-downward, pyperplan"):
        make_planner("popf")


def test_unknown_fast_downward_config_is_rejected() -> None:
    with pytest.raises(ValueError, match="anytime"):
        FastDownwardPlanner("lama-2011")
    with pytest.raises(ValueError, match="improve_s"):
        FastDownwardPlanner(improve_s=0.0)


@pytest.mark.parametrize("timeout_s", [0.0, -1.0, float("inf"), float("nan")])
def test_a_timeout_is_required(library_problem: Problem, timeout_s: float) -> None:
    with pytest.raises(ValueError, match="timeout_s"):
        FastDownwardPlanner().solve(library_problem, timeout_s)


# -- Fast Downward -----------------------------------------------------------------------------


@pytest.mark.parametrize("config", FAST_DOWNWARD_CONFIGS)
def test_every_config_solves_the_library(library_problem: Problem, config: str) -> None:
    result = FastDownwardPlanner(config).solve(library_problem, timeout_s=30.0)
    assert result.status is PlanStatus.SOLVED, result.message
    assert len(result.actions) == 12
    assert {a.name for a in result.actions} == {"goto_shelf", "goto_table", "fetch", "place"}
    assert result.cost is not None and result.cost > 0
    assert result.engine == "fast-downward"


def test_cost_aware_configs_beat_the_cost_blind_one(
    synthetic_problem: Callable[[int], Problem],
) -> None:
    problem = synthetic_problem(8)
    costs = {c: FastDownwardPlanner(c).solve(problem, 60.0).cost for c in FAST_DOWNWARD_CONFIGS}
    assert all(cost is not None for cost in costs.values())
    assert costs["optimal"] <= costs["anytime"] <= costs["greedy"]  # type: ignore[operator]
    assert costs["anytime"] < costs["lama-first"]  # type: ignore[operator]


def test_same_problem_same_plan(library_problem: Problem) -> None:
    planner = FastDownwardPlanner()
    first = planner.solve(library_problem, 30.0)
    second = planner.solve(library_problem, 30.0)
    assert first.actions == second.actions
    assert first.cost == second.cost


def test_zero_goals_give_the_empty_plan_without_a_process(
    library_problem: Problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_process(*args: object, **kwargs: object) -> ProcessOutcome:
        raise AssertionError("no engine process for an empty goal")

    monkeypatch.setattr("activeobs.planning.engines.run_until", no_process)
    problem = library_problem.clone()
    problem.clear_goals()
    result = FastDownwardPlanner().solve(problem, 10.0)
    assert result.status is PlanStatus.SOLVED
    assert result.actions == ()


def test_unsolvable_problem(unsolvable_problem: Problem) -> None:
    result = FastDownwardPlanner().solve(unsolvable_problem, 30.0)
    assert result.status is PlanStatus.UNSOLVABLE
    assert result.actions == ()


def test_timeout_ends_the_downward_process(synthetic_problem: Callable[[int], Problem]) -> None:
    # A* with LM-cut needs far longer than this for 14 deliveries; the translator does not.
    problem = synthetic_problem(14)
    before = _processes_named("downward")
    result = FastDownwardPlanner("optimal").solve(problem, timeout_s=2.0)
    assert result.status is PlanStatus.TIMEOUT
    assert "search" in result.message  # the search binary was running when time ran out
    assert result.actions == ()
    assert _processes_named("downward") - before == set()


def test_an_engine_failure_is_an_error_with_its_message(
    library_problem: Problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    calls: list[str] = []

    def failing_search(cmd: list[object], **kwargs: object) -> ProcessOutcome:
        calls.append(str(cmd[0]))
        if len(calls) == 1:  # let the translator run for real
            return run_until(cmd, **kwargs)  # type: ignore[arg-type]
        return ProcessOutcome(
            pid=1, returncode=32, stdout="", stderr="search: bad things\n", elapsed_s=0.0
        )

    monkeypatch.setattr("activeobs.planning.engines.run_until", failing_search)
    result = FastDownwardPlanner().solve(library_problem, 30.0)
    assert result.status is PlanStatus.ERROR
    assert "code 32" in result.message and "bad things" in result.message


def test_an_interrupted_anytime_search_keeps_its_best_plan(tmp_path: Path) -> None:
    planner = FastDownwardPlanner()
    plan = tmp_path / "plan"
    (tmp_path / "plan.1").write_text("(fetch b s)\n; cost = 9 (general cost)\n")
    (tmp_path / "plan.2").write_text("(fetch b s)\n")  # cut short by the kill
    killed = ProcessOutcome(pid=1, returncode=None, stdout="", stderr="", elapsed_s=1.0)
    outcome = planner._search_outcome(killed, plan)
    assert outcome.status is PlanStatus.SOLVED
    assert outcome.plan_text is not None and "cost = 9" in outcome.plan_text
    assert "time limit" in outcome.message
    (tmp_path / "plan.1").unlink()
    (tmp_path / "plan.2").unlink()
    assert planner._search_outcome(killed, plan).status is PlanStatus.TIMEOUT


def test_plan_names_map_back_through_the_writer() -> None:
    names = {"goto_shelf": "goto_shelf", "here": "here", "shelf_a": "Shelf_A"}

    class Named:
        def __init__(self, name: str) -> None:
            self.name = name

    actions, cost = engines._parse_plan(
        "(GOTO_SHELF here shelf_a)\n; cost = 17 (general cost)\n",
        lambda token: Named(names[token]),
    )
    assert [(a.name, a.args) for a in actions] == [("goto_shelf", ("here", "Shelf_A"))]
    assert cost == 17
    with pytest.raises(ValueError, match="unknown name"):
        engines._parse_plan("(fly here)", lambda token: Named(names[token]))
    with pytest.raises(ValueError, match="not a plan step"):
        engines._parse_plan("goto_shelf here", lambda token: Named(names[token]))


# -- pyperplan ---------------------------------------------------------------------------------


def test_without_action_costs_keeps_the_logic(library_problem: Problem) -> None:
    stripped = without_action_costs(library_problem)
    assert stripped.quality_metrics == []
    assert all(f.type.is_bool_type() for f in stripped.fluents)
    assert stripped.goals == library_problem.goals
    assert [a.name for a in stripped.actions] == [a.name for a in library_problem.actions]


@needs_pyperplan
def test_pyperplan_solves_the_library(library_problem: Problem) -> None:
    planner: TaskPlanner = make_planner("pyperplan")
    assert isinstance(planner, PyperplanPlanner)
    first = planner.solve(library_problem, 30.0)
    assert first.status is PlanStatus.SOLVED, first.message
    assert len(first.actions) == 12
    assert first.cost is None  # pyperplan knows no costs
    assert planner.solve(library_problem, 30.0).actions == first.actions


@needs_pyperplan
def test_pyperplan_unsolvable(unsolvable_problem: Problem) -> None:
    assert make_planner("pyperplan").solve(unsolvable_problem, 30.0).status is PlanStatus.UNSOLVABLE


@needs_pyperplan
def test_pyperplan_obeys_the_deadline(synthetic_problem: Callable[[int], Problem]) -> None:
    result = make_planner("pyperplan").solve(synthetic_problem(30), timeout_s=0.5)
    assert result.status is PlanStatus.TIMEOUT


def test_unavailable_engine_is_reported(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("importlib.util.find_spec", lambda name: None)
    with pytest.raises(engines.PlannerUnavailableError, match="pyperplan"):
        make_planner("pyperplan")
    with pytest.raises(engines.PlannerUnavailableError, match="up-fast-downward"):
        make_planner("fast-downward")
    assert available_planners() == ()
