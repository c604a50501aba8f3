"""Domain directories: loading, the checks between PDDL and behaviors.yaml, other domains."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from unified_planning.model import Object

from activeobs.domains import DomainDefinition, DomainError
from activeobs.domains.registry import domain_folder
from activeobs.planning import FastDownwardPlanner, PlanStatus


def copy_library(tmp_path: Path) -> Path:
    target = tmp_path / "library"
    shutil.copytree(
        domain_folder("library"), target, ignore=shutil.ignore_patterns("*.py", "__pycache__")
    )
    return target


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, f"{old!r} not in {path.name}"
    path.write_text(text.replace(old, new, 1))


def test_the_library_loads(definition: DomainDefinition) -> None:
    assert definition.name == "library"
    assert definition.has_action_costs
    assert sorted(a.name for a in definition.template.actions) == [
        "fetch",
        "goto_shelf",
        "goto_table",
        "place",
    ]
    # YAML 1.2 scalars: the predicate `on` written bare stays a string.
    assert list(definition.behaviors.observables) == ["on"]
    assert definition.observables["on"].object_type == "book"
    assert definition.observables["on"].place_type == "furniture"
    assert definition.is_a("shelf", "furniture") and not definition.is_a("book", "furniture")


def test_new_problems_are_independent(definition: DomainDefinition) -> None:
    first = definition.new_problem("a")
    second = definition.new_problem("b")
    first.add_object(Object("shelf_9", first.user_type("shelf")))
    assert [o.name for o in second.all_objects] == ["here"]
    assert [o.name for o in definition.template.all_objects] == ["here"]


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("  place:\n    skill: place", "  drop:\n    skill: place", "action place has no entry"),
        ("    target: p\n", "    target: shelf\n", "no parameter ?shelf"),
        ("skill: pick", "skill: grab", "unknown skill 'grab'"),
        ("args: {object: b, place: p}", "args: {object: b}", "pick needs place"),
        ("args: {object: b, place: t}", "args: {object: b, place: t, x: b}", "no argument 'x'"),
        ("cost: fetch-cost", "cost: fetch-price", "no function (fetch-price)"),
        ("on: {object: b, place: p}", "under: {object: b, place: p}", "no predicate under"),
        ("on: {object: b, place: p}", "on: {object: p, place: b}", "its first parameter ?b"),
        ("at: robot-at", "at: robot-in", "no predicate robot-in"),
        ("here: here", "here: there", "no constant there"),
        ('initial: ["hand-empty()"]', 'initial: ["hands-empty()"]', "no predicate hands-empty"),
        (
            "    travel: [from, to]\n    limit_s: 70.0\n  goto_table",
            "    travel: [from, to]\n    duration_s: 3.0\n    limit_s: 70.0\n  goto_table",
            "exactly one",
        ),
        ("  verify:\n    duration_s", "  verify:\n    targets: [seen]\n    duration_s", "seen"),
        ("  search:\n    duration_s: 8.0\n", "  search:\n", "duration_s"),
    ],
)
def test_mistakes_in_behaviors_yaml_are_reported(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    directory = copy_library(tmp_path)
    # Without the plugin line, the folder is a plain PddlDomain (no module of the package).
    edit(directory / "behaviors.yaml", "plugin: activeobs.domains.library.domain:LibraryDomain", "")
    edit(directory / "behaviors.yaml", old, new)
    with pytest.raises(DomainError, match=re.escape(message)) as caught:
        DomainDefinition.load(directory)
    assert str(directory) in str(caught.value)


def test_preconditions_beyond_literals_are_reported(tmp_path: Path) -> None:
    directory = copy_library(tmp_path)
    edit(
        directory / "domain.pddl",
        ":precondition (and (robot-at ?t) (holding ?b))",
        ":precondition (and (robot-at ?t) (or (holding ?b) (hand-empty)))",
    )
    with pytest.raises(DomainError, match="conjunction of literals"):
        DomainDefinition.load(directory)


def test_bad_pddl_is_reported(tmp_path: Path) -> None:
    directory = copy_library(tmp_path)
    edit(directory / "domain.pddl", "(:action fetch", "(:action fetch :bogus")
    with pytest.raises(DomainError, match=r"domain\.pddl"):
        DomainDefinition.load(directory)


HOSPITAL_PDDL = """
(define (domain hospital)
  (:requirements :strips :typing)
  (:types room medicine)
  (:constants pharmacy - room)
  (:predicates (robot-in ?r - room) (stored ?m - medicine ?r - room) (carrying ?m - medicine)
               (delivered ?m - medicine ?r - room))
  (:action move :parameters (?from ?to - room)
    :precondition (robot-in ?from)
    :effect (and (not (robot-in ?from)) (robot-in ?to)))
  (:action pick :parameters (?m - medicine ?r - room)
    :precondition (and (robot-in ?r) (stored ?m ?r))
    :effect (and (not (stored ?m ?r)) (carrying ?m)))
  (:action hand-over :parameters (?m - medicine ?r - room)
    :precondition (and (robot-in ?r) (carrying ?m))
    :effect (and (not (carrying ?m)) (delivered ?m ?r))))
"""

HOSPITAL_YAML = """
robot: {at: robot-in, here: pharmacy}
observables:
  stored: {object: m, place: r}
task_behaviors:
  move: {skill: navigate, target: to, travel: [from, to], limit_s: 70}
  pick: {skill: pick, target: r, args: {object: m, place: r}, duration_s: 20, limit_s: 60}
  hand-over: {skill: place, target: r, args: {object: m, place: r}, duration_s: 10}
observation_behaviors:
  search: {duration_s: 8, trigger: t, result: r}
"""


def test_another_domain_without_costs_loads_and_plans(
    tmp_path: Path,
) -> None:
    (tmp_path / "domain.pddl").write_text(HOSPITAL_PDDL)
    (tmp_path / "behaviors.yaml").write_text(HOSPITAL_YAML)
    hospital = DomainDefinition.load(tmp_path)
    assert (hospital.name, hospital.has_action_costs) == ("hospital", False)
    specs = hospital.task_specs({"pick": 30.0}, {"hand-over": 25.0})
    assert specs["pick"].observable_preconditions(("insulin", "pharmacy")) == (
        specs["pick"].preconditions[1].ground({"?m": "insulin", "?r": "pharmacy"}),
    )
    # A scenario's durations and limits override the file's, by behavior name.
    assert (specs["pick"].nominal_duration_s, specs["pick"].max_duration_s) == (30.0, 60.0)
    assert (specs["hand-over"].nominal_duration_s, specs["hand-over"].max_duration_s) == (
        10.0,
        25.0,
    )

    problem = hospital.new_problem("ward")
    room, medicine = problem.user_type("room"), problem.user_type("medicine")
    pharmacy = problem.object("pharmacy")
    ward, insulin = Object("ward", room), Object("insulin", medicine)
    problem.add_objects([ward, insulin])
    problem.set_initial_value(problem.fluent("robot-in")(ward), True)
    problem.set_initial_value(problem.fluent("stored")(insulin, pharmacy), True)
    problem.add_goal(problem.fluent("delivered")(insulin, ward))
    result = FastDownwardPlanner().solve(problem, 30.0)
    assert result.status is PlanStatus.SOLVED, result.message
    assert [(a.name, a.args) for a in result.actions] == [
        ("move", ("ward", "pharmacy")),
        ("pick", ("insulin", "pharmacy")),
        ("move", ("pharmacy", "ward")),
        ("hand-over", ("insulin", "ward")),
    ]
