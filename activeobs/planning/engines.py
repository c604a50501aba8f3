"""Task planners behind one interface, each a thin adapter around an existing engine.

A `TaskPlanner` takes a unified_planning `Problem` and a time budget and returns a `PlanResult`.
The adapters write the problem as PDDL with unified_planning's `PDDLWriter` (`ProblemWriter`, the
same text faster), run the engine as a child process (see `activeobs.planning.process`) and map
the plan back through the writer's name map. They do not go through unified_planning's engine
wrappers because those cannot guarantee what a robot needs from a planner call:

- a hard deadline that leaves no planner process behind: the wrappers signal Fast Downward's
  driver script without waiting for it, and its children outlive it as zombies when PID 1 does
  not reap them (the case in most containers); pyperplan's wrapper ignores the timeout;
- Fast Downward search configurations that use action costs (the wrapper's default,
  `lama-first`, ignores them) and anytime searches that write one plan file per improvement;
- a translator kept warm between calls (`activeobs.planning.process.WarmModuleRunner`): its
  Python start-up was most of a small replan.

Error policy: `solve` never raises because of the engine. A crash, an unexpected exit code or
an unreadable plan come back as `PlanStatus.ERROR` with the engine's own message. `solve` raises
`ValueError` for a bad call (a non-positive or infinite timeout) and lets exceptions from
unified_planning while writing the problem propagate: those are bugs in the problem, not
engine failures.
"""

from __future__ import annotations

import atexit
import importlib.resources
import importlib.util
import math
import os
import re
import sys
import tempfile
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from unified_planning.io import PDDLWriter
from unified_planning.io.pddl_writer import (  # the writer's own helpers, for ProblemWriter
    ConverterToPDDLString,
    ObjectsExtractor,
    _get_pddl_name,
)
from unified_planning.model import Problem
from unified_planning.model.metrics import (
    MinimizeActionCosts,
    MinimizeSequentialPlanLength,
)

from activeobs.core.errors import ActiveObsError
from activeobs.planning.process import ChildProcess, ProcessOutcome, WarmModuleRunner, run_until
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
        writer = ProblemWriter(problem)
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

    def warm_up(self) -> None:
        """Start now what the first `solve` would wait for (default: nothing). Plans do not
        change: only when the waiting happens."""
        return None  # engines without a helper process have nothing to start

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


class ProblemWriter(PDDLWriter):  # type: ignore[misc]  # unified_planning is untyped
    """unified_planning's `PDDLWriter`, with the same problem text written faster when it can.

    The writer lists `Problem.initial_values`, which builds every ground fluent to find their
    defaults: 70 % of writing a problem of 100 deliveries (0.4 s). When no fluent has a default
    other than false (none of them is written), the explicitly set values, in their order, give
    the same text. Other problems (true or numeric defaults, HTN, timed effects, trajectory
    constraints, a metric other than action costs or plan length) take the writer's own path.
    The fast path mirrors `PDDLWriter._write_problem` of unified-planning 1.x; a test compares
    both texts.
    """

    def _write_problem(self, out: IO[str]) -> None:
        problem = self.problem
        metrics = problem.quality_metrics
        if not (
            type(problem) is Problem
            and not problem.timed_effects
            and not problem.trajectory_constraints
            and all(
                isinstance(m, MinimizeActionCosts | MinimizeSequentialPlanLength) for m in metrics
            )
            and len(metrics) <= 1
            and all(
                v.is_bool_constant() and not v.bool_constant_value()
                for v in problem.fluents_defaults.values()
            )
        ):
            super()._write_problem(out)
            return
        name = "pddl" if problem.name is None else _get_pddl_name(problem, self.pddl_keywords)
        out.write(f"(define (problem {name}-problem)\n")
        out.write(f" (:domain {name}-domain)\n")
        if self.domain_objects is None:
            self._populate_domain_objects(ObjectsExtractor())
        assert self.domain_objects is not None
        if problem.user_types:
            out.write(" (:objects")
            for user_type in problem.user_types:
                constants = self.domain_objects.get(user_type, set())
                objects = [
                    o for o in problem.all_objects if o.type == user_type and o not in constants
                ]
                if objects:
                    names = " ".join(self._get_mangled_name(o) for o in objects)
                    out.write(f"\n   {names} - {self._get_mangled_name(user_type)}")
            out.write("\n )\n")
        convert = ConverterToPDDLString(problem.environment, self._get_mangled_name).convert
        out.write(" (:init")
        for fluent, value in problem.explicit_initial_values.items():
            if value.is_true():
                out.write(f"\n              {convert(fluent)}")
            elif not value.is_false():
                out.write(f"\n              (= {convert(fluent)} {convert(value)})")
        if metrics:
            out.write("\n              (= (total-cost) 0)")
        out.write("\n )\n")
        goals: list[str] = []
        for goal in (g.simplify() for g in problem.goals):
            goals.extend(map(convert, goal.args) if goal.is_and() else [convert(goal)])
        goal_text = "\n           ".join(goals)
        out.write(f" (:goal (and \n           {goal_text}\n        )\n )\n")
        if metrics:
            out.write(" (:metric minimize (total-cost))\n")
        out.write(")\n")


# --------------------------------------------------------------------------------------------
# Fast Downward

# FF on unit costs, as lama-first uses it: the number of actions to the goal, blind to costs.
_UNIT_FF = "eval_modify_costs(ff(),cost_type=one)"
_LANDMARKS = (
    "eval_modify_costs(landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref=false),cost_type=one)"
)
_LAMA_FIRST = "lazy_greedy([hone,hlm],preferred=[hone,hlm],cost_type=one,reopen_closed=false)"


def _unit_greedy() -> str:
    """Greedy best-first search on unit-cost FF (`hone`), ties broken by the real cost so far.

    Among states as many actions from the goal, the cheapest reached is expanded first, which
    picks cheap deliveries as a nearest-neighbour tour would: measured on synthetic delivery
    problems (benchmarks/bench_planning.py), plans cost 4-6 % above the best known where
    lama-first's cost 40-70 % more, found as fast (the heuristic is the same), while greedy
    search on the real costs takes 100x longer from 30 objects on.
    """
    queues = "alt([tiebreaking([hone,g()]),tiebreaking([hone,g()],pref_only=true)])"
    return f"eager({queues},preferred=[hone])"


def _improvements(improve_s: float) -> list[str]:
    """Weighted A* with FF on the real costs, w = 3 then 2, each bounded by the best plan so far
    (the iterated search passes it on) and limited to `improve_s` of CPU time."""
    return [f"eager_wastar([hff],preferred=[hff],w={w},max_time={improve_s:g})" for w in (3, 2)]


def _anytime(improve_s: float) -> str:
    """Greedy best-first search with FF on the real action costs for a first plan, then
    `_improvements`."""
    phases = ",".join(["eager_greedy([hff],preferred=[hff])", *_improvements(improve_s)])
    return f"let(hff,ff(),iterated([{phases}],repeat_last=false))"


def _unit_first(improve_s: float, *, lama: bool = False) -> str:
    """`_unit_greedy` (or lama-first's search) for a first plan, then `_improvements`."""
    first = _LAMA_FIRST if lama else _unit_greedy()
    phases = ",".join([first, *_improvements(improve_s)])
    search = f"iterated([{phases}],repeat_last=false)"
    if lama:
        search = f"let(hlm,{_LANDMARKS},{search})"
    return f"let(hone,{_UNIT_FF},let(hff,ff(),{search}))"


_IMPROVE_S = {"unit-first": 0.1, "anytime": 0.5}
# The share of the time left after translating that the unit-first search has for its first
# plan alone, before lama-first starts beside it (see FastDownwardPlanner).
_FIRST_SHARE = 0.5
_RACE_POLL_S = 0.01  # how often the race looks for a plan file


def fast_downward_search(config: str, *, improve_s: float | None = None) -> str:
    """The `--search` argument of Fast Downward's search binary for a named configuration.

    Measured on synthetic delivery problems (benchmarks/bench_planning.py):

    - `unit-first` (the default): `_unit_greedy` for a first plan, as fast as lama-first's and
      4-6 % above the best known cost where lama-first's are 10-70 % above, then weighted A* on
      the real costs (w = 3, then 2) bounded by it, `improve_s` (0.1 s) of CPU time each. Up to
      about 10 deliveries these end on their own, with the optimum or close to it; from about
      15 on they rarely find a cheaper plan, and cost `2 * improve_s` per call.
    - `anytime` (the default before): greedy search with FF on the real costs, then the same
      weighted A* phases, `improve_s` (0.5 s) each. Good plans up to 10 deliveries; its first
      phase takes minutes from 30 on.
    - `greedy`: the first phase of `anytime` alone.
    - `lama-first`: lama's first search, blind to costs (40-70 % above the best known).
    - `optimal`: A* with LM-cut; seconds from 8 deliveries on.
    """
    if config not in FAST_DOWNWARD_CONFIGS:
        known = ", ".join(FAST_DOWNWARD_CONFIGS)
        raise ValueError(f"unknown Fast Downward config {config!r}; known: {known}")
    if improve_s is None:
        improve_s = _IMPROVE_S.get(config, 0.5)
    if not (math.isfinite(improve_s) and improve_s > 0.0):
        raise ValueError(f"improve_s must be positive and finite, got {improve_s}")
    if config == "unit-first":
        return _unit_first(improve_s)
    if config == "anytime":
        return _anytime(improve_s)
    if config == "greedy":
        return "let(hff,ff(),eager_greedy([hff],preferred=[hff]))"
    if config == "lama-first":
        return f"let(hlm,{_LANDMARKS},let(hone,{_UNIT_FF},{_LAMA_FIRST}))"
    return "astar(lmcut())"


FAST_DOWNWARD_CONFIGS = ("unit-first", "anytime", "greedy", "lama-first", "optimal")

_FD_UNSOLVABLE = {10: "proved unsolvable", 11: "proved unsolvable", 13: "no plan within bound"}
_FD_INCOMPLETE = 12
_FD_OUT_OF_MEMORY = {20, 22, 24}
_FD_OUT_OF_TIME = {21, 23}
_FD_PHASE_CUT = "Time limit reached"  # a search phase stopped at its max_time


def _fast_downward_bin_dir() -> Path:
    if importlib.util.find_spec("up_fast_downward") is None:
        raise PlannerUnavailableError("fast-downward needs the up-fast-downward package")
    root = importlib.resources.files("up_fast_downward").joinpath("downward/builds/release/bin")
    bin_dir = Path(str(root))
    if not (bin_dir / "downward").is_file():
        raise PlannerUnavailableError(f"up-fast-downward has no downward binary in {bin_dir}")
    return bin_dir


def _plan_files(plan_path: Path) -> list[Path]:
    """`plan` and the numbered `plan.N` an iterated search writes, in order, those that exist."""
    found = [plan_path] if plan_path.exists() else []
    counter = 1
    while (numbered := plan_path.with_name(f"{plan_path.name}.{counter}")).exists():
        found.append(numbered)
        counter += 1
    return found


def _best_plan_file(plan_path: Path) -> Path | None:
    """The best complete plan file: `plan`, or the highest numbered `plan.N` of an anytime run.

    A plan file is complete once its closing '; cost = ...' line is written; one cut short by the
    deadline is skipped.
    """
    for path in reversed(_plan_files(plan_path)):
        if _COST_LINE.match(_last_line(path)):
            return path
    return None


def _last_line(path: Path) -> str:
    lines = path.read_text().strip().splitlines()
    return lines[-1] if lines else ""


def _translator_env(bin_dir: Path) -> dict[str, str]:
    # The translator bundled with the binary, as Fast Downward's own driver runs it.
    python_path = os.pathsep.join(p for p in (str(bin_dir), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": python_path, **_FIXED_HASH_SEED}


_TRANSLATE = "fast_downward.translate"
_warm_lock = threading.Lock()
_warm_translators: dict[Path, WarmModuleRunner] = {}


def _warm_translator(bin_dir: Path) -> WarmModuleRunner:
    """The process's translator server for `bin_dir`, shared by every planner (started on its
    first call, ended at exit)."""
    with _warm_lock:
        runner = _warm_translators.get(bin_dir)
        if runner is None:
            if not _warm_translators:
                atexit.register(close_warm_translators)
            runner = WarmModuleRunner(
                _TRANSLATE,
                python=sys.executable,
                env=_translator_env(bin_dir),
                preload=(f"{_TRANSLATE}.main", f"{_TRANSLATE}.__main__"),
            )
            _warm_translators[bin_dir] = runner
        return runner


def close_warm_translators() -> None:
    """End the warm translator servers of this process (the next warm call starts one again)."""
    with _warm_lock:
        runners = list(_warm_translators.values())
    for runner in runners:
        runner.close()


class FastDownwardPlanner(TaskPlanner):
    """Fast Downward from the up-fast-downward package: translator, then search binary.

    `config` is one of `FAST_DOWNWARD_CONFIGS` (see `fast_downward_search`); `improve_s`
    overrides the CPU-time limit of each improvement phase of `unit-first` and `anytime`.
    A deadline that interrupts a search after a first plan still returns SOLVED with the best
    plan so far (and says so in `message`); TIMEOUT means no plan at all was found in time.

    `unit-first` does not bet the first plan on its own first search: if that has no plan
    when half the time left after translating has passed (a wall-clock checkpoint), lama-first
    starts beside it (then the same improvement phases), and the first of the two to have a
    plan goes on while the other is killed. The first plan is missed only where lama-first
    would need more than the other half. (On every problem measured, the first search was
    about as fast as lama-first, or faster.)

    With `warm` (the default) the translator runs in this process's translator server
    (`WarmModuleRunner`), forked from an interpreter that has imported it once, with
    PYTHONHASHSEED=0 as before: the same output, 60 ms sooner. The server is idle between calls;
    a call's translator child never outlives the call. `warm=False` starts the translator with
    a new interpreter on every call.

    Determinism: the same problem gives the same plan, on every call and in every process, as
    long as no search phase is stopped by a time limit: the translator runs with a fixed hash
    seed, the searches have no randomness, and a phase that ends on its own (a plan found, no
    state left under the bound) does the same work every time. The improvement phases' limits
    are CPU time, which the machine's load does not stretch, but a phase that would find a
    plan just at its limit may find it on one call and not on the next. Up to about 10
    deliveries the phases end on their own; from about 15 on they run to their limits and find
    nothing (`message` counts the phases stopped at their limits). Past the checkpoint above,
    which search wins is a race. The call's deadline is wall time: a deadline that cuts a
    search returns the best plan so far (`message` says so).
    """

    def __init__(
        self, config: str = "unit-first", *, improve_s: float | None = None, warm: bool = True
    ) -> None:
        self.config = config
        self._search = fast_downward_search(config, improve_s=improve_s)
        self._fallback: str | None = None
        if config == "unit-first":
            improve = _IMPROVE_S[config] if improve_s is None else improve_s
            self._fallback = _unit_first(improve, lama=True)
        self._bin_dir = _fast_downward_bin_dir()
        self.warm = warm

    @property
    def name(self) -> str:
        return "fast-downward"

    def warm_up(self) -> None:
        if self.warm:
            _warm_translator(self._bin_dir).start()

    def _translate(self, files: PddlFiles, sas_path: Path, deadline_s: float) -> ProcessOutcome:
        argv: list[str | Path] = [files.domain, files.problem, "--sas-file", sas_path]
        if self.warm:
            outcome = _warm_translator(self._bin_dir).try_run(
                argv, deadline_s=deadline_s, cwd=files.workdir
            )
            if outcome is not None:
                return outcome
            # Another thread's call holds the server: translate cold rather than wait.
        return run_until(
            [sys.executable, "-m", _TRANSLATE, *argv],
            deadline_s=deadline_s,
            cwd=files.workdir,
            env=_translator_env(self._bin_dir),
        )

    def _run(self, files: PddlFiles, *, deadline_s: float) -> EngineOutcome:
        sas_path = files.workdir / "output.sas"
        translate = self._translate(files, sas_path, deadline_s)
        if translate.timed_out:
            return EngineOutcome(PlanStatus.TIMEOUT, message="timed out in the translator")
        if translate.returncode == 10:
            return EngineOutcome(PlanStatus.UNSOLVABLE, message="translator: proved unsolvable")
        if translate.returncode != 0:
            return EngineOutcome(PlanStatus.ERROR, message=_describe("translator", translate))
        plan_path = files.workdir / "plan"
        if self._fallback is None:
            search = run_until(
                self._search_cmd(self._search, plan_path),
                deadline_s=deadline_s,
                cwd=files.workdir,
                stdin_path=sas_path,
            )
            return self._search_outcome(search, plan_path)
        return self._race(files, sas_path, plan_path, deadline_s)

    def _search_cmd(self, search: str, plan_path: Path) -> list[str | Path]:
        downward = self._bin_dir / "downward"
        return [downward, "--search", search, "--internal-plan-file", plan_path]

    def _search_child(self, search: str, sas_path: Path, plan_path: Path) -> ChildProcess:
        return ChildProcess(
            self._search_cmd(search, plan_path),
            cwd=plan_path.parent,
            stdin_path=sas_path,
            stdout_path=plan_path.with_name(f"{plan_path.name}.stdout"),
            stderr_path=plan_path.with_name(f"{plan_path.name}.stderr"),
        )

    def _race(
        self, files: PddlFiles, sas_path: Path, plan_path: Path, deadline_s: float
    ) -> EngineOutcome:
        """The unit-first search; past its checkpoint without a plan, lama-first beside it:
        the first of the two with a plan (or an answer) goes on, the other is killed."""
        assert self._fallback is not None
        now_s = time.monotonic()
        checkpoint_s = now_s + _FIRST_SHARE * (deadline_s - now_s)
        fallback_path = files.workdir / "fallback-plan"
        with self._search_child(self._search, sas_path, plan_path) as first:
            if first.wait(checkpoint_s) or _plan_files(plan_path):
                first.wait(deadline_s)
                first.close()
                return self._search_outcome(first.outcome(), plan_path)
            with self._search_child(self._fallback, sas_path, fallback_path) as fallback:
                winner: ChildProcess | None = None
                while winner is None and time.monotonic() < deadline_s:
                    if first.done() or _plan_files(plan_path):
                        winner = first
                    elif fallback.done() or _plan_files(fallback_path):
                        winner = fallback
                    else:
                        time.sleep(_RACE_POLL_S)
                if winner is None:  # the deadline: neither has a plan
                    return EngineOutcome(PlanStatus.TIMEOUT, message="timed out in the search")
                (fallback if winner is first else first).close()
                winner.wait(deadline_s)
                winner.close()
        if winner is first:
            return self._search_outcome(first.outcome(), plan_path)
        outcome = self._search_outcome(fallback.outcome(), fallback_path)
        note = "lama-first's plan: the first search had none by its checkpoint"
        message = f"{note}; {outcome.message}" if outcome.message else note
        return EngineOutcome(outcome.status, outcome.plan_text, message)

    def _search_outcome(self, search: ProcessOutcome, plan_path: Path) -> EngineOutcome:
        code = search.returncode
        best = _best_plan_file(plan_path)
        if best is not None and (code in (0, _FD_INCOMPLETE) or code in _FD_OUT_OF_TIME):
            # An iterated search that ends on a phase finding nothing exits with 12.
            cuts = search.stdout.count(_FD_PHASE_CUT)
            plans = len(_plan_files(plan_path))
            msg = f"best of {plans} plans" if plans > 1 else ""
            if cuts:
                msg += f"{'; ' if msg else ''}{cuts} phase(s) stopped at their time limit"
            return EngineOutcome(PlanStatus.SOLVED, best.read_text(), msg)
        if code == 0:
            return EngineOutcome(PlanStatus.ERROR, message="search succeeded without a plan")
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


def _router() -> TaskPlanner:
    """The OR-Tools delivery router, with Fast Downward for what it cannot express."""
    from activeobs.planning.routing import DeliveryRouter

    return DeliveryRouter(FastDownwardPlanner())


_PLANNERS: Mapping[str, Callable[[], TaskPlanner]] = {
    "fast-downward": FastDownwardPlanner,
    "ortools-routing": _router,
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
