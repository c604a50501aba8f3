"""The checks find what they are for: broken domains and backends give one ContractError that
names the plugin and each broken item; what is merely suspicious is a ContractWarning."""

from __future__ import annotations

import shutil
import warnings
from pathlib import Path

import pytest

from activeobs.core.errors import ActiveObsError, ContractError
from activeobs.domain.interface import Domain
from activeobs.domains.library.domain import LibraryDomain
from activeobs.domains.registry import domain_folder, make_domain
from activeobs.plugins import ContractWarning, check_backend, check_domain
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim
from activeobs.sim.registry import SimRegistry
from tests.contract.conftest import packaged_for, small_for


def library_copy(tmp_path: Path) -> Path:
    target = tmp_path / "library"
    shutil.copytree(
        domain_folder("library"), target, ignore=shutil.ignore_patterns("*.py", "__pycache__")
    )
    return target


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path.name}"
    path.write_text(text.replace(old, new, 1))


@pytest.fixture
def library() -> Scenario:
    return small_for("library")


def contract_error(domain: Path | str, scenario: Scenario) -> ContractError:
    with pytest.raises(ContractError) as caught:
        check_domain(domain, scenario)
    error = caught.value
    assert isinstance(error, ActiveObsError)
    assert error.plugin in str(error)
    return error


# -- domain folders the loader already refuses -------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "item", "expected"),
    [
        (
            "task_behaviors:\n",
            "task_behaviors:\n  dance: {skill: navigate, target: to, travel: [from, to]}\n",
            "task_behaviors.dance",
            "no such action in the PDDL domain",
        ),
        (
            "on: {object: b, place: p}",
            "on: {object: p, place: b}",
            "observables.on.object",
            "expected its first parameter ?b",
        ),
        (
            "args: {object: b, place: p}",
            "args: {object: x, place: p}",
            "task_behaviors.fetch",
            "no parameter ?x",
        ),
    ],
    ids=["behavior-not-in-pddl", "observable-object-not-first", "argument-not-a-parameter"],
)
def test_a_broken_domain_folder_is_named(
    tmp_path: Path, library: Scenario, old: str, new: str, item: str, expected: str
) -> None:
    folder = library_copy(tmp_path)
    edit(folder / "behaviors.yaml", old, new)
    error = contract_error(folder, library)
    assert str(folder) in error.plugin
    assert item in error.items()
    assert expected in str(error)


# -- what only the contract sees ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "item", "expected"),
    [
        # A navigation that does not take the robot where it goes.
        (
            ":effect (and (not (robot-at ?from)) (robot-at ?to)\n                 "
            "(increase (total-cost) (travel-cost ?from ?to))))\n\n  (:action goto_table",
            ":effect (and (not (robot-at ?from))\n                 "
            "(increase (total-cost) (travel-cost ?from ?to))))\n\n  (:action goto_table",
            "task_behaviors.goto_shelf.effects",
            "expected the effect robot-at(?to)",
        ),
        # A trip that pays the way back.
        (
            "(robot-at ?to)\n                 (increase (total-cost) (travel-cost ?from ?to))))\n\n"
            "  (:action fetch",
            "(robot-at ?to)\n                 (increase (total-cost) (travel-cost ?to ?from))))\n\n"
            "  (:action fetch",
            "task_behaviors.goto_table.cost",
            "expected the PDDL action to pay (travel-cost ?from ?to)",
        ),
        # A pick that does not need the robot at its place.
        (
            ":precondition (and (robot-at ?p) (on ?b ?p) (hand-empty))",
            ":precondition (and (on ?b ?p) (hand-empty))",
            "task_behaviors.fetch.preconditions",
            "expected the precondition robot-at(?p)",
        ),
    ],
    ids=["navigation-goes-nowhere", "trip-paid-backwards", "pick-from-afar"],
)
def test_a_domain_whose_pddl_breaks_the_contract(
    tmp_path: Path, library: Scenario, old: str, new: str, item: str, expected: str
) -> None:
    folder = library_copy(tmp_path)
    edit(folder / "domain.pddl", old, new)
    error = contract_error(folder, library)
    assert item in error.items(), error
    assert expected in str(error)


PLUGIN = '''
import msgspec

from activeobs.domains.pddl import PddlDomain
from activeobs.domain.specs import Observable
from activeobs.robot.skills import NavigateGoal


class Broken(PddlDomain):
    """Specs of its own that disagree with its PDDL."""

    @property
    def task_specs(self):
        specs = dict(super().task_specs)
        specs["fetch"] = msgspec.structs.replace(specs["fetch"], target="?x")
        specs["place"] = msgspec.structs.replace(specs["place"], parameters=())
        return specs

    @property
    def observables(self):
        on = super().observables["on"]
        return {"on": msgspec.structs.replace(on, object_type="table")}


class WrongGoals(PddlDomain):
    """Right specs, but every step is a trip to the first place."""

    def skill_goal(self, step):
        return NavigateGoal(place=self.scenario.world.places[0].name)
'''


def plugin_domain(tmp_path: Path, cls: str) -> Path:
    folder = library_copy(tmp_path)
    (folder / "plugins.py").write_text(PLUGIN)
    edit(
        folder / "behaviors.yaml",
        "plugin: activeobs.domains.library.domain:LibraryDomain",
        f"plugin: plugins.py:{cls}",
    )
    return folder


def test_a_plugins_own_specs_are_checked_against_its_pddl(
    tmp_path: Path, library: Scenario
) -> None:
    error = contract_error(plugin_domain(tmp_path, "Broken"), library)
    assert {
        "task_behaviors.fetch.target",
        "task_behaviors.place.parameters",
        "observables.on.object",
    } <= set(error.items()), error
    assert "expected a parameter of fetch (?b, ?p), got ?x" in str(error)
    assert "expected the type of ?b in the PDDL, book; got table" in str(error)


def test_skill_goals_of_the_wrong_kind_are_named_with_their_step(
    tmp_path: Path, library: Scenario
) -> None:
    error = contract_error(plugin_domain(tmp_path, "WrongGoals"), library)
    assert all(item.startswith("plan step contract.") for item in error.items()), error
    assert "fetch(book_1, shelf_1): expected a skill goal for pick" in str(error)


def test_scenario_keys_and_tasks_must_fit_the_domain(library: Scenario) -> None:
    odd = library.model_copy(
        update={"durations_s": {"dance": 3.0}, "tasks": ("on(book_1, shelf_2)",)}
    )
    error = contract_error("library", odd)
    assert error.items() == ("scenario durations_s.dance",), error
    # With the keys right, a goal no plan reaches (books go on tables) is the plan's problem.
    unreachable = library.model_copy(update={"tasks": ("on(book_1, shelf_2)",)})
    error = contract_error("library", unreachable)
    assert error.items() == ("plan",)
    assert "expected fast-downward to solve the scenario's initial state" in str(error)


def test_an_unknown_domain_or_another_kind_of_object(library: Scenario) -> None:
    error = contract_error("nowhere", library)
    assert error.items() == ("domain",)
    assert "known: hospital, library, warehouse" in str(error) or "library" in str(error)


def test_a_trip_that_costs_nothing_is_a_warning(tmp_path: Path, library: Scenario) -> None:
    folder = library_copy(tmp_path)
    edit(
        folder / "domain.pddl",
        "(robot-at ?to)\n                 (increase (total-cost) (travel-cost ?from ?to))))\n\n"
        "  (:action goto_table",
        "(robot-at ?to)))\n\n  (:action goto_table",
    )
    with pytest.warns(ContractWarning, match=r"goto_shelf\.cost: the PDDL action pays nothing"):
        check_domain(folder, library)


# -- backends ----------------------------------------------------------------------------------


class Drifting(WorldSim):
    """Each reset draws from a new seed, whatever it is given."""

    resets = 0

    def reset(self, seed: int | None = None) -> None:
        Drifting.resets += 1
        super().reset(seed=(seed or 0) + Drifting.resets)


class NoResume(WorldSim):
    """Accepts a resume and does nothing."""

    def resume(self, goal_id: str) -> None:
        pass


class Restless(WorldSim):
    """Keeps driving when asked to suspend (and says it suspended)."""

    def suspend(self, goal_id: str) -> None:
        self._goal(goal_id)  # an unknown goal still raises


def backend_error(factory: type[WorldSim], scenario: Scenario) -> ContractError:
    with pytest.raises(ContractError) as caught:
        check_backend(factory, scenario)
    assert factory.__qualname__ in caught.value.plugin
    return caught.value


def test_a_backend_whose_reset_does_not_reproduce(library: Scenario) -> None:
    error = backend_error(Drifting, library)
    assert "event_log_jsonl" in error.items()
    assert "expected the same log, byte for byte, from reset(seed) twice" in str(error)
    assert '"seed":' in str(error)  # the first line that differs is shown


def test_a_backend_whose_resume_does_nothing(library: Scenario) -> None:
    error = backend_error(NoResume, library)
    assert error.items() == ("resume",), error
    assert "expected the goal ACTIVE, got suspended" in str(error)


def test_a_backend_whose_suspend_does_not_stop(library: Scenario) -> None:
    error = backend_error(Restless, library)
    assert "suspend" in error.items()
    assert "expected the goal SUSPENDED, got active" in str(error)


def test_a_factory_that_fails_or_a_name_nobody_registered(library: Scenario) -> None:
    def broken(scenario: Scenario) -> WorldSim:
        raise RuntimeError("no license")

    with pytest.raises(ContractError, match=r"factory: .*RuntimeError: no license"):
        check_backend(broken, library)
    with pytest.raises(ContractError, match=r"unknown simulator 'gazebo'; known: world"):
        check_backend("gazebo", library)


def test_the_simulator_registry_loads_entries_lazily(library: Scenario) -> None:
    registry = SimRegistry({"lazy": "activeobs.sim.world_sim:WorldSim"})
    assert registry.names() == ("lazy",)
    assert isinstance(registry.make("lazy", library), WorldSim)
    registry.register("missing", "activeobs.sim.nowhere:Sim")
    with pytest.raises(ActiveObsError, match=r"simulator 'missing': cannot import"):
        registry.make("missing", library)
    with pytest.raises(ActiveObsError, match=r"unknown simulator 'gazebo'; known: lazy, missing"):
        registry.make("gazebo", library)


def test_the_packaged_plugins_raise_no_warning() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ContractWarning)
        check_domain("library", packaged_for("library"))


def test_a_built_domain_is_checked_for_its_own_scenario(library: Scenario) -> None:
    domain = make_domain(library)
    check_domain(domain, library)
    with pytest.raises(ContractError, match=r"scenario: expected the scenario the domain was"):
        check_domain(domain, packaged_for("library"))


def test_a_domain_that_is_not_read_from_pddl_is_refused(library: Scenario) -> None:
    class Elsewhere(LibraryDomain):
        pass

    class Plain(Domain):  # a Domain from elsewhere; what it would do does not matter here
        name = "plain"

    Plain.__abstractmethods__ = frozenset()
    fake = Plain()  # type: ignore[abstract]
    with pytest.raises(ContractError, match=r"(?s)domain 'plain'.*expected a PddlDomain"):
        check_domain(fake, library)
    check_domain(Elsewhere(make_domain(library).definition, library), library)
