"""Task planners behind one interface, each a thin adapter around an existing engine.

A `TaskPlanner` takes a unified_planning `Problem` and a time budget and returns a `PlanResult`.
The adapters write the problem as PDDL with unified_planning's `PDDLWriter`, run the engine as a
child process (see `activeobs.planning.process`) and map the plan back through the writer's name
map. They do not go through unified_planning's engine wrappers because those cannot guarantee
what a robot needs from a planner call:

- a hard deadline that leaves no planner process behind: the wrappers signal Fast Downward's
  driver script without waiting for it, and its children outlive it as zombies when PID 1 does
  not reap them (the case in most containers); pyperplan's wrapper ignores the timeout;
- Fast Downward search configurations that use action costs (the wrapper's default,
  `lama-first`, ignores them) and anytime searches that write one plan file per improvement.

Error policy: `solve` never raises because of the engine. A crash, an unexpected exit code or
an unreadable plan come back as `PlanStatus.ERROR` with the engine's own message. `solve` raises
`ValueError` for a bad call (a non-positive or infinite timeout) and lets exceptions from
unified_planning while writing the problem propagate: those are bugs in the problem, not
engine failures.
"""

from __future__ import annotations

import importlib.resources
import importlib.util
import math
import os
import re
import sys
import tempfile
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from unified_planning.io import PDDLWriter
from unified_planning.model import Problem
from unified_planning.model.metrics import MinimizeActionCosts

from activeobs.core.errors import ActiveObsError
from activeobs.planning.process import ProcessOutcome, run_until
from activeobs.planning.result import PlannedAction, PlanResult, PlanStatus


class PlannerUnavailableError(ActiveObsError):
    """A known planner whose engine is not installed."""


@dataclass(frozen=True)
class PddlFiles:
    """The problem as PDDL files in a scratch directory that lives for one `solve` call."""

    domain: Path
    problem: Path
    workdir: Path


@dataclass(frozen=True)
class EngineOutcome:
    """What an engine run produced: a status and, when SOLVED, the plan file's text."""

    status: PlanStatus
    plan_text: str | None = None
    message: str = ""


def _tail(text: str, lines: int = 8) -> str:
    """The last lines of an engine's output: where its error message is."""
    kept = [line for line in text.strip().splitlines() if line.strip()]
    return "\n".join(kept[-lines:])


class TaskPlanner(ABC):
    """A classical planner. An adapter for another engine implements `name` and `_run` (run
    the engine on the PDDL files until `deadline_s`, a `time.monotonic()` time; see
    `activeobs.planning.process.run_until`) and, if needed, `_prepare`."""

    @property
    @abstractmethod
    def name(self) -> str: ...

    def solve(self, problem: Problem, timeout_s: float) -> PlanResult:
        """Plan for `problem` within `timeout_s` seconds of wall time (a hard limit)."""
        if not (math.isfinite(timeout_s) and timeout_s > 0.0):
            raise ValueError(f"timeout_s must be positive and finite, got {timeout_s}")
        start_s = time.monotonic()
        if not problem.goals:
            # Every engine would return the empty plan; don't start a process for it.
            return PlanResult(PlanStatus.SOLVED, (), 0.0, self.name, "no goals", cost=0)
        problem = self._prepare(problem)
        writer = PDDLWriter(problem)
        with tempfile.TemporaryDirectory(prefix="activeobs-plan-") as tmp:
            workdir = Path(tmp)
            files = PddlFiles(workdir / "domain.pddl", workdir / "problem.pddl", workdir)
            writer.write_domain(str(files.domain))
            writer.write_problem(str(files.problem))
            outcome = self._run(files, deadline_s=start_s + timeout_s)
        elapsed_s = time.monotonic() - start_s
        if outcome.status is not PlanStatus.SOLVED:
            return PlanResult(outcome.status, (), elapsed_s, self.name, outcome.message)
        assert outcome.plan_text is not None  # SOLVED outcomes carry their plan
        try:
            actions, cost = _parse_plan(outcome.plan_text, writer.get_item_named)
        except ValueError as exc:
            return PlanResult(PlanStatus.ERROR, (), elapsed_s, self.name, f"bad plan: {exc}")
        return PlanResult(PlanStatus.SOLVED, actions, elapsed_s, self.name, outcome.message, cost)

    def _prepare(self, problem: Problem) -> Problem:
        """Adapt the problem to what the engine supports (default: as it is)."""
        return problem

    @abstractmethod
    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome: ...


# Both engines ground with Python sets of strings: without a fixed hash seed, the same problem
# can give a different (equally valid) plan on every call.
_FIXED_HASH_SEED = {"PYTHONHASHSEED": "0"}

_COST_LINE = re.compile(r"^;\s*cost\s*=\s*(\d+)")


def _parse_plan(
    text: str, item_named: Callable[[str], object]
) -> tuple[tuple[PlannedAction, ...], int | None]:
    """Parse '(action arg ...)' lines back into problem names; read a '; cost = N' comment."""
    actions: list[PlannedAction] = []
    cost: int | None = None
    for raw in text.splitlines():
        line = raw.strip()
        if not line:
            continue
        if line.startswith(";"):
            match = _COST_LINE.match(line)
            if match is not None:
                cost = int(match.group(1))
            continue
        if not (line.startswith("(") and line.endswith(")")):
            raise ValueError(f"not a plan step: {line!r}")
        tokens = line[1:-1].split()
        if not tokens:
            raise ValueError("empty plan step")
        # Engines lower-case names (PDDL is case-insensitive); so does the writer's name map.
        try:
            names = [_item_name(item_named(token.lower())) for token in tokens]
        except KeyError as exc:
            raise ValueError(f"unknown name in plan step {line!r}: {exc}") from exc
        actions.append(PlannedAction(names[0], tuple(names[1:])))
    return tuple(actions), cost


def _item_name(item: object) -> str:
    name = getattr(item, "name", None)
    if not isinstance(name, str):
        raise ValueError(f"plan names something without a name: {item!r}")
    return name


# --------------------------------------------------------------------------------------------
# Fast Downward


def _anytime(improve_s: float) -> str:
    """Greedy best-first search with FF on the real action costs for a first plan, then weighted
    A* with w=3 and w=2, each bounded by the best plan so far and limited to `improve_s`."""
    improve = [f"eager_wastar([hff],preferred=[hff],w={w},max_time={improve_s:g})" for w in (3, 2)]
    phases = ",".join(["eager_greedy([hff],preferred=[hff])", *improve])
    return f"let(hff,ff(),iterated([{phases}],repeat_last=false))"


def fast_downward_search(config: str, *, improve_s: float = 0.5) -> str:
    """The `--search` argument of Fast Downward's search binary for a named configuration.

    Measured on synthetic scenarios (benchmarks/bench_planning.py), plan cost relative to the
    optimum and time per call: `anytime` (the default) is optimal or within a few percent up to
    10 deliveries and takes at most the first plan's time plus 2 * `improve_s`; `greedy` is its
    first phase alone (10-15 % above the optimum, fastest with costs); `lama-first` ignores
    costs (up to 50 % above); `optimal` (A* with LM-cut) takes seconds from 10 deliveries on.
    """
    if config == "anytime":
        if not (math.isfinite(improve_s) and improve_s > 0.0):
            raise ValueError(f"improve_s must be positive and finite, got {improve_s}")
        return _anytime(improve_s)
    if config == "greedy":
        return "let(hff,ff(),eager_greedy([hff],preferred=[hff]))"
    if config == "lama-first":
        landmarks = "landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref=false)"
        return (
            f"let(hlm,eval_modify_costs({landmarks},cost_type=one),"
            "let(hff,eval_modify_costs(ff(),cost_type=one),"
            "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
        )
    if config == "optimal":
        return "astar(lmcut())"
    known = ", ".join(FAST_DOWNWARD_CONFIGS)
    raise ValueError(f"unknown Fast Downward config {config!r}; known: {known}")


FAST_DOWNWARD_CONFIGS = ("anytime", "greedy", "lama-first", "optimal")

_FD_UNSOLVABLE = {10: "proved unsolvable", 11: "proved unsolvable", 13: "no plan within bound"}
_FD_INCOMPLETE = 12
_FD_OUT_OF_MEMORY = {20, 22, 24}
_FD_OUT_OF_TIME = {21, 23}


def _fast_downward_bin_dir() -> Path:
    if importlib.util.find_spec("up_fast_downward") is None:
        raise PlannerUnavailableError("fast-downward needs the up-fast-downward package")
    root = importlib.resources.files("up_fast_downward").joinpath("downward/builds/release/bin")
    bin_dir = Path(str(root))
    if not (bin_dir / "downward").is_file():
        raise PlannerUnavailableError(f"up-fast-downward has no downward binary in {bin_dir}")
    return bin_dir


def _best_plan_file(plan_path: Path) -> Path | None:
    """The best complete plan file: `plan`, or the highest numbered `plan.N` of an anytime run.

    A plan file is complete once its closing '; cost = ...' line is written; one cut short by the
    deadline is skipped.
    """
    candidates = [plan_path]
    counter = 1
    while (numbered := plan_path.with_name(f"{plan_path.name}.{counter}")).exists():
        candidates.append(numbered)
        counter += 1
    for path in reversed(candidates):
        if path.exists() and _COST_LINE.match(_last_line(path)):
            return path
    return None


def _last_line(path: Path) -> str:
    lines = path.read_text().strip().splitlines()
    return lines[-1] if lines else ""


class FastDownwardPlanner(TaskPlanner):
    """Fast Downward from the up-fast-downward package: translator, then search binary.

    `config` is one of `FAST_DOWNWARD_CONFIGS` (see `fast_downward_search`). With `anytime`, a
    deadline that interrupts the search after a first plan still returns SOLVED with the best
    plan so far (and says so in `message`); TIMEOUT means no plan at all was found in time.
    """

    def __init__(self, config: str = "anytime", *, improve_s: float = 0.5) -> None:
        self.config = config
        self._search = fast_downward_search(config, improve_s=improve_s)
        self._bin_dir = _fast_downward_bin_dir()

    @property
    def name(self) -> str:
        return "fast-downward"

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:
        sas_path = files.workdir / "output.sas"
        # The translator bundled with the binary, as Fast Downward's own driver runs it.
        python_path = os.pathsep.join(
            p for p in (str(self._bin_dir), os.environ.get("PYTHONPATH")) if p
        )
        translate = run_until(
            [
                sys.executable,
                "-m",
                "fast_downward.translate",
                files.domain,
                files.problem,
                "--sas-file",
                sas_path,
            ],
            deadline_s=deadline_s,
            cwd=files.workdir,
            env={**os.environ, "PYTHONPATH": python_path, **_FIXED_HASH_SEED},
        )
        if translate.timed_out:
            return EngineOutcome(PlanStatus.TIMEOUT, message="timed out in the translator")
        if translate.returncode == 10:
            return EngineOutcome(PlanStatus.UNSOLVABLE, message="translator: proved unsolvable")
        if translate.returncode != 0:
            return EngineOutcome(PlanStatus.ERROR, message=_describe("translator", translate))
        plan_path = files.workdir / "plan"
        search = run_until(
            [
                self._bin_dir / "downward",
                "--search",
                self._search,
                "--internal-plan-file",
                plan_path,
            ],
            deadline_s=deadline_s,
            cwd=files.workdir,
            stdin_path=sas_path,
        )
        return self._search_outcome(search, plan_path)

    def _search_outcome(self, search: ProcessOutcome, plan_path: Path) -> EngineOutcome:
        code = search.returncode
        best = _best_plan_file(plan_path)
        if code == 0:
            if best is None:
                return EngineOutcome(PlanStatus.ERROR, message="search succeeded without a plan")
            return EngineOutcome(PlanStatus.SOLVED, best.read_text())
        if code is None or code in _FD_OUT_OF_TIME:
            if best is not None:
                msg = "stopped at the time limit; best plan so far"
                return EngineOutcome(PlanStatus.SOLVED, best.read_text(), msg)
            return EngineOutcome(PlanStatus.TIMEOUT, message="timed out in the search")
        if code in _FD_UNSOLVABLE:
            return EngineOutcome(PlanStatus.UNSOLVABLE, message=f"search: {_FD_UNSOLVABLE[code]}")
        if code == _FD_INCOMPLETE:
            msg = "search: no plan found (the search is incomplete)"
            return EngineOutcome(PlanStatus.UNSOLVABLE, message=msg)
        if code in _FD_OUT_OF_MEMORY:
            return EngineOutcome(PlanStatus.ERROR, message="search: out of memory")
        return EngineOutcome(PlanStatus.ERROR, message=_describe("search", search))


def _describe(component: str, outcome: ProcessOutcome) -> str:
    detail = _tail(outcome.stderr) or _tail(outcome.stdout)
    return f"{component} exited with code {outcome.returncode}: {detail}"


# --------------------------------------------------------------------------------------------
# pyperplan


def without_action_costs(problem: Problem) -> Problem:
    """A copy of `problem` with its action-cost metric and numeric fluents dropped.

    For STRIPS-only engines. Plans stay valid for the original problem (costs never appear in
    preconditions or effects of the domains here) but are no longer cost-optimized.
    """
    stripped = Problem(problem.name, problem.environment)
    defaults = problem.fluents_defaults
    for fluent in problem.fluents:
        if fluent.type.is_bool_type():
            stripped.add_fluent(fluent, default_initial_value=defaults.get(fluent))
    stripped.add_objects(problem.all_objects)
    stripped.add_actions(problem.actions)
    for fluent_exp, value in problem.explicit_initial_values.items():
        if fluent_exp.fluent().type.is_bool_type():
            stripped.set_initial_value(fluent_exp, value)
    for goal in problem.goals:
        stripped.add_goal(goal)
    for metric in problem.quality_metrics:
        if not isinstance(metric, MinimizeActionCosts):
            stripped.add_quality_metric(metric)
    return stripped


class PyperplanPlanner(TaskPlanner):
    """pyperplan (pure Python, STRIPS without action costs): slower, and blind to costs.

    The problem's action costs are dropped before planning, so the order of deliveries is not
    optimized. Useful as a dependency-light fallback and to cross-check Fast Downward.
    """

    def __init__(self, search: str = "gbf", heuristic: str = "hff") -> None:
        if importlib.util.find_spec("pyperplan") is None:
            raise PlannerUnavailableError("pyperplan is not installed (pip install pyperplan)")
        self.search = search
        self.heuristic = heuristic

    @property
    def name(self) -> str:
        return "pyperplan"

    def _prepare(self, problem: Problem) -> Problem:
        return without_action_costs(problem)

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:
        run = run_until(
            [
                sys.executable,
                "-m",
                "pyperplan",
                "-l",
                "warning",
                "-s",
                self.search,
                "-H",
                self.heuristic,
                files.domain,
                files.problem,
            ],
            deadline_s=deadline_s,
            cwd=files.workdir,
            env={**os.environ, **_FIXED_HASH_SEED},
        )
        if run.timed_out:
            return EngineOutcome(PlanStatus.TIMEOUT, message="timed out in pyperplan")
        if run.returncode != 0:
            return EngineOutcome(PlanStatus.ERROR, message=_describe("pyperplan", run))
        solution = files.problem.with_name(files.problem.name + ".soln")
        if not solution.exists():
            return EngineOutcome(PlanStatus.UNSOLVABLE, message="pyperplan found no plan")
        return EngineOutcome(PlanStatus.SOLVED, solution.read_text())


# --------------------------------------------------------------------------------------------
# Registry

_PLANNERS: Mapping[str, Callable[[], TaskPlanner]] = {
    "fast-downward": FastDownwardPlanner,
    "pyperplan": PyperplanPlanner,
}


def planner_names() -> tuple[str, ...]:
    """Every planner `make_planner` knows, installed or not."""
    return tuple(sorted(_PLANNERS))


def available_planners() -> tuple[str, ...]:
    """The planners whose engines are installed here."""
    found = []
    for name in planner_names():
        try:
            _PLANNERS[name]()
        except PlannerUnavailableError:
            continue
        found.append(name)
    return tuple(found)


def make_planner(name: str) -> TaskPlanner:
    """A planner by name. Unknown name: ValueError; known but not installed:
    PlannerUnavailableError."""
    factory = _PLANNERS.get(name)
    if factory is None:
        raise ValueError(f"unknown planner {name!r}; known: {', '.join(planner_names())}")
    return factory()
