"""Planner adapters: statuses, the hard deadline, determinism, the registry."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest
from unified_planning.engines.sequential_simulator import UPSequentialSimulator
from unified_planning.io import PDDLWriter
from unified_planning.model import Fluent, Object, Problem
from unified_planning.plans import ActionInstance
from unified_planning.shortcuts import UserType

from activeobs.planning import (
    FAST_DOWNWARD_CONFIGS,
    FastDownwardPlanner,
    PlannedAction,
    PlanStatus,
    PyperplanPlanner,
    TaskPlanner,
    available_planners,
    engines,
    make_planner,
    planner_names,
    without_action_costs,
)
from activeobs.planning.engines import ProblemWriter
from activeobs.planning.process import ChildProcess, ProcessOutcome, WarmModuleRunner, run_until

needs_pyperplan = pytest.mark.skipif(
    "pyperplan" not in available_planners(), reason="pyperplan is not installed"
)


def _exists(pid: int) -> bool:
    """True while /proc has an entry for `pid`, zombies included."""
    return Path(f"/proc/{pid}").exists()


def _plan_reaches_the_goals(problem: Problem, actions: Sequence[PlannedAction]) -> bool:
    """Replays the plan with unified_planning's simulator: every step applicable, goals hold."""
    objects = {o.name: o for o in problem.all_objects}
    with UPSequentialSimulator(problem, error_on_failed_checks=False) as simulator:
        state = simulator.get_initial_state()
        for action in actions:
            step = ActionInstance(problem.action(action.name), [objects[a] for a in action.args])
            next_state = simulator.apply(state, step)
            if next_state is None:
                return False
            state = next_state
        return bool(simulator.is_goal(state))


# -- registry ----------------------------------------------------------------------------------


def test_make_planner_knows_its_engines() -> None:
    assert planner_names() == ("fast-downward", "ortools-routing", "pyperplan")
    router = make_planner("ortools-routing")
    assert router.name == "ortools-routing"
    assert isinstance(router.fallback, FastDownwardPlanner)  # type: ignore[attr-defined]
    planner = make_planner("fast-downward")
    assert isinstance(planner, FastDownwardPlanner)
    assert planner.name == "fast-downward"
    assert planner.config == "unit-first"
    assert planner.warm


def test_make_planner_lists_the_known_names_for_an_unknown_one() -> None:
    with pytest.raises(ValueError, match="fast-downward, ortools-routing, pyperplan"):
        make_planner("popf")


def test_unknown_fast_downward_config_is_rejected() -> None:
    with pytest.raises(ValueError, match="unit-first, anytime"):
        FastDownwardPlanner("lama-2011")
    with pytest.raises(ValueError, match="improve_s"):
        FastDownwardPlanner(improve_s=0.0)
    with pytest.raises(ValueError, match="improve_s"):
        FastDownwardPlanner("anytime", improve_s=float("inf"))


@pytest.mark.parametrize("timeout_s", [0.0, -1.0, float("inf"), float("nan")])
def test_a_timeout_is_required(library_problem: Problem, timeout_s: float) -> None:
    with pytest.raises(ValueError, match="timeout_s"):
        FastDownwardPlanner().solve(library_problem, timeout_s)


# -- Fast Downward: plans ----------------------------------------------------------------------


@pytest.mark.parametrize("config", FAST_DOWNWARD_CONFIGS)
def test_every_config_solves_the_library(library_problem: Problem, config: str) -> None:
    result = FastDownwardPlanner(config).solve(library_problem, timeout_s=30.0)
    assert result.status is PlanStatus.SOLVED, result.message
    assert len(result.actions) == 12
    assert {a.name for a in result.actions} == {"goto_shelf", "goto_table", "fetch", "place"}
    assert result.cost is not None and result.cost > 0
    assert result.engine == "fast-downward"
    assert _plan_reaches_the_goals(library_problem, result.actions)


def test_cost_aware_configs_beat_the_cost_blind_one(
    synthetic_problem: Callable[[int], Problem],
) -> None:
    problem = synthetic_problem(8)
    costs = {c: FastDownwardPlanner(c).solve(problem, 60.0).cost for c in FAST_DOWNWARD_CONFIGS}
    assert all(cost is not None for cost in costs.values())
    assert costs["optimal"] <= costs["anytime"] <= costs["greedy"]  # type: ignore[operator]
    assert costs["optimal"] <= costs["unit-first"] < costs["lama-first"]  # type: ignore[operator]
    # (`anytime` is no longer cheaper than lama-first here since fetch and place cost their
    # durations: its real-cost greedy first plan is the worse one.)


def test_the_default_plans_no_worse_than_lama_first_on_a_larger_problem(
    synthetic_problem: Callable[[int], Problem],
) -> None:
    problem = synthetic_problem(20)
    default = FastDownwardPlanner().solve(problem, 60.0)
    lama = FastDownwardPlanner("lama-first").solve(problem, 60.0)
    assert default.solved and lama.solved, (default.message, lama.message)
    assert default.cost is not None and lama.cost is not None
    assert default.cost <= lama.cost
    assert _plan_reaches_the_goals(problem, default.actions)


def test_lama_first_takes_over_when_the_first_search_has_no_plan_by_its_checkpoint(
    synthetic_problem: Callable[[int], Problem], monkeypatch: pytest.MonkeyPatch
) -> None:
    problem = synthetic_problem(14)
    started: list[ChildProcess] = []

    class Recorded(ChildProcess):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            started.append(self)

    monkeypatch.setattr(engines, "ChildProcess", Recorded)
    planner = FastDownwardPlanner()
    planner._search = "astar(lmcut())"  # a first search that takes far too long here
    monkeypatch.setattr(engines, "_FIRST_SHARE", 0.0)  # its checkpoint: at once
    result = planner.solve(problem, 30.0)
    assert result.solved, result.message
    assert "lama-first" in result.message
    assert _plan_reaches_the_goals(problem, result.actions)
    first, fallback = started
    assert first.outcome().timed_out  # killed once lama-first had a plan
    assert not _exists(first.pid) and not _exists(fallback.pid)
    lama = FastDownwardPlanner("lama-first").solve(problem, 30.0)
    assert result.cost is not None and lama.cost is not None and result.cost <= lama.cost


def test_zero_goals_give_the_empty_plan_without_a_process(
    library_problem: Problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    def no_process(*args: object, **kwargs: object) -> ProcessOutcome:
        raise AssertionError("no engine process for an empty goal")

    monkeypatch.setattr("activeobs.planning.engines.run_until", no_process)
    monkeypatch.setattr(WarmModuleRunner, "try_run", no_process)
    problem = library_problem.clone()
    problem.clear_goals()
    result = FastDownwardPlanner().solve(problem, 10.0)
    assert result.status is PlanStatus.SOLVED
    assert result.actions == ()


def test_unsolvable_problem(unsolvable_problem: Problem) -> None:
    result = FastDownwardPlanner().solve(unsolvable_problem, 30.0)
    assert result.status is PlanStatus.UNSOLVABLE
    assert result.actions == ()


# -- Fast Downward: determinism ----------------------------------------------------------------


def test_same_problem_same_plan(library_problem: Problem) -> None:
    planner = FastDownwardPlanner()
    first = planner.solve(library_problem, 30.0)
    second = planner.solve(library_problem, 30.0)
    assert first.actions == second.actions
    assert first.cost == second.cost


def test_same_plan_when_the_last_improvement_stops_at_its_limit(
    synthetic_problem: Callable[[int], Problem],
) -> None:
    problem = synthetic_problem(12)
    planner = FastDownwardPlanner()
    first = planner.solve(problem, 60.0)
    second = planner.solve(problem, 60.0)
    assert first.solved, first.message
    assert "stopped at their time limit" in first.message  # the case this test is about
    assert first.actions == second.actions and first.cost == second.cost


def test_warm_and_cold_translators_give_the_same_plan(
    synthetic_problem: Callable[[int], Problem],
) -> None:
    problem = synthetic_problem(6)
    warm = FastDownwardPlanner(warm=True).solve(problem, 60.0)
    cold = FastDownwardPlanner(warm=False).solve(problem, 60.0)
    assert warm.solved and cold.solved
    assert warm.actions == cold.actions and warm.cost == cold.cost


def test_the_warm_translator_writes_the_bytes_of_a_fresh_interpreter(
    synthetic_problem: Callable[[int], Problem], tmp_path: Path
) -> None:
    writer = ProblemWriter(synthetic_problem(10))
    (tmp_path / "domain.pddl").write_text(writer.get_domain())
    (tmp_path / "problem.pddl").write_text(writer.get_problem())
    env = engines._translator_env(engines._fast_downward_bin_dir())
    argv = ["domain.pddl", "problem.pddl", "--sas-file"]
    deadline_s = time.monotonic() + 60.0
    with WarmModuleRunner("fast_downward.translate", python=sys.executable, env=env) as runner:
        for name in ("warm-1.sas", "warm-2.sas"):
            outcome = runner.run([*argv, name], deadline_s=deadline_s, cwd=tmp_path)
            assert outcome.returncode == 0, outcome.stdout + outcome.stderr
            assert "Done!" in outcome.stdout
    cold = run_until(
        [sys.executable, "-m", "fast_downward.translate", *argv, "cold.sas"],
        deadline_s=deadline_s,
        cwd=tmp_path,
        env=env,
    )
    assert cold.returncode == 0
    sas = (tmp_path / "cold.sas").read_bytes()
    assert sas.startswith(b"begin_version")
    assert (tmp_path / "warm-1.sas").read_bytes() == sas
    assert (tmp_path / "warm-2.sas").read_bytes() == sas


def test_same_plan_in_another_process(library_problem: Problem) -> None:
    script = (
        "from tests.planning.conftest import default_library_problem\n"
        "from activeobs.planning import FastDownwardPlanner\n"
        "r = FastDownwardPlanner().solve(default_library_problem(), 60.0)\n"
        "print(r.cost)\n"
        "print(*r.actions, sep='\\n')\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "PYTHONHASHSEED"}  # a random hash seed
    root = Path(__file__).resolve().parents[2]
    run = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, cwd=root
    )
    assert run.returncode == 0, run.stderr
    here = FastDownwardPlanner().solve(library_problem, 60.0)
    assert run.stdout.splitlines() == [str(here.cost), *map(str, here.actions)]


# -- Fast Downward: the deadline ---------------------------------------------------------------


def test_timeout_ends_the_downward_process(
    synthetic_problem: Callable[[int], Problem], monkeypatch: pytest.MonkeyPatch
) -> None:
    # A* with LM-cut needs far longer than this for 14 deliveries; the translator does not.
    problem = synthetic_problem(14)
    outcomes: list[ProcessOutcome] = []

    def recording(*args: object, **kwargs: object) -> ProcessOutcome:
        outcomes.append(run_until(*args, **kwargs))  # type: ignore[arg-type]
        return outcomes[-1]

    planner = FastDownwardPlanner("optimal")
    assert planner.solve(synthetic_problem(1), timeout_s=30.0).solved  # the translator is warm
    monkeypatch.setattr("activeobs.planning.engines.run_until", recording)
    result = planner.solve(problem, timeout_s=3.0)
    assert result.status is PlanStatus.TIMEOUT, result.message
    assert "search" in result.message  # the search binary was running when time ran out
    assert result.actions == ()
    (search,) = outcomes
    assert search.timed_out and not _exists(search.pid)


def test_a_translator_past_the_deadline_is_killed_and_the_server_stays(
    synthetic_problem: Callable[[int], Problem], monkeypatch: pytest.MonkeyPatch
) -> None:
    problem = synthetic_problem(100)  # about a second to translate
    outcomes: list[ProcessOutcome] = []
    real_try_run = WarmModuleRunner.try_run

    def recording(self: WarmModuleRunner, *args: object, **kwargs: object) -> ProcessOutcome:
        outcome = real_try_run(self, *args, **kwargs)  # type: ignore[arg-type]
        assert outcome is not None
        outcomes.append(outcome)
        return outcome

    monkeypatch.setattr(WarmModuleRunner, "try_run", recording)
    planner = FastDownwardPlanner()
    result = planner.solve(problem, timeout_s=0.3)
    assert result.status is PlanStatus.TIMEOUT
    assert "translator" in result.message
    (translate,) = outcomes
    assert translate.timed_out and not _exists(translate.pid)
    server = engines._warm_translator(engines._fast_downward_bin_dir()).server_pid
    assert server is not None and _exists(server)
    assert translate.pid != server
    assert planner.solve(synthetic_problem(3), timeout_s=30.0).solved


def test_an_engine_failure_is_an_error_with_its_message(
    library_problem: Problem, monkeypatch: pytest.MonkeyPatch
) -> None:
    def failing_search(cmd: list[object], **kwargs: object) -> ProcessOutcome:
        assert Path(str(cmd[0])).name == "downward"  # the translator runs in its server
        return ProcessOutcome(
            pid=1, returncode=32, stdout="", stderr="search: bad things\n", elapsed_s=0.0
        )

    monkeypatch.setattr("activeobs.planning.engines.run_until", failing_search)
    result = FastDownwardPlanner("greedy").solve(library_problem, 30.0)
    assert result.status is PlanStatus.ERROR
    assert "code 32" in result.message and "bad things" in result.message


def test_a_failing_first_search_of_the_default_is_an_error(library_problem: Problem) -> None:
    planner = FastDownwardPlanner()
    planner._search = "no_such_search()"  # the binary rejects it at once
    result = planner.solve(library_problem, 30.0)
    assert result.status is PlanStatus.ERROR
    assert "search exited with code" in result.message and "no_such_search" in result.message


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


def test_an_iterated_search_that_ends_on_a_failed_phase_is_solved(tmp_path: Path) -> None:
    # Fast Downward exits with 12 ("incomplete") when the last phase of an iterated search
    # finds nothing, though earlier phases wrote plans.
    planner = FastDownwardPlanner()
    (tmp_path / "plan.1").write_text("(fetch b s)\n; cost = 9 (general cost)\n")
    (tmp_path / "plan.2").write_text("(fetch b s)\n; cost = 7 (general cost)\n")
    stdout = "Time limit reached. Abort search.\n"
    ended = ProcessOutcome(pid=1, returncode=12, stdout=stdout, stderr="", elapsed_s=1.0)
    outcome = planner._search_outcome(ended, tmp_path / "plan")
    assert outcome.status is PlanStatus.SOLVED
    assert outcome.plan_text is not None and "cost = 7" in outcome.plan_text
    assert "best of 2 plans" in outcome.message and "time limit" in outcome.message
    for name in ("plan.1", "plan.2"):
        (tmp_path / name).unlink()
    assert planner._search_outcome(ended, tmp_path / "plan").status is PlanStatus.UNSOLVABLE


# -- writing PDDL ------------------------------------------------------------------------------


def test_problem_writer_writes_what_the_pddl_writer_writes(
    library_problem: Problem, synthetic_problem: Callable[[int], Problem]
) -> None:
    for problem in (library_problem, synthetic_problem(15)):
        fast = ProblemWriter(problem)
        slow = PDDLWriter(problem.clone())  # the writer fills in defaults: keep ours apart
        assert fast.get_domain() == slow.get_domain()
        assert fast.get_problem() == slow.get_problem()
        assert "(= (travel-cost " in fast.get_problem()


def test_problem_writer_falls_back_for_true_defaults() -> None:
    problem = Problem("lights")
    room = UserType("room")
    lit = Fluent("lit", room=room)
    problem.add_fluent(lit, default_initial_value=True)
    problem.add_objects([Object("a", room), Object("b", room)])
    problem.add_goal(lit(problem.object("a")))
    text = ProblemWriter(problem).get_problem()
    assert text == PDDLWriter(problem.clone()).get_problem()
    assert "(lit a)" in text and "(lit b)" in text  # the defaults are written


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
