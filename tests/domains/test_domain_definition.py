"""Domain directories: loading, the checks between PDDL and behaviors.yaml, other domains."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from unified_planning.model import Object

from activeobs.domains import DomainDefinition, DomainError
from activeobs.domains.library import library_domain_dir
from activeobs.planning import FastDownwardPlanner, PlanStatus
from activeobs.scenario import Scenario


def copy_library(tmp_path: Path) -> Path:
    target = tmp_path / "library"
    shutil.copytree(
        library_domain_dir(), target, ignore=shutil.ignore_patterns("*.py", "__pycache__")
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
    assert definition.behaviors.task_behaviors["fetch"].observable == ("on",)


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
        ("target: p\n", "target: shelf\n", "no parameter ?shelf"),
        ("duration: fetch_s", "duration: fetch_seconds", "no field fetch_seconds"),
        ("limit: place_s", "limit: place_limit_s", "no field place_limit_s"),
        ("observable: [on]", "observable: [under]", "no predicate under"),
        ("serves: [fetch]", "serves: [grab]", "no action grab"),
        (
            "travel: [from, to]\n    limit: goto_table_s",
            "travel: [from, to]\n    duration: place_s\n    limit: goto_table_s",
            "exactly one",
        ),
        ("  verify:\n    target: on", "  verify:\n    target: seen", "no predicate seen"),
        (
            "skill: scan\n    duration: scan_s\n    limit: verify_s",
            "skill: scan\n    limit: verify_s",
            "duration",
        ),
    ],
)
def test_mistakes_in_behaviors_yaml_are_reported(
    tmp_path: Path, old: str, new: str, message: str
) -> None:
    directory = copy_library(tmp_path)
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
task_behaviors:
  move: {skill: navigate, target: to, travel: [from, to], limit: goto_shelf_s, serves: [pick]}
  pick: {skill: fetch, target: r, duration: fetch_s, limit: fetch_s, observable: [stored]}
  hand-over: {skill: place, target: r, duration: place_s}
observation_behaviors:
  search: {target: stored, skill: scan, duration: scan_s, trigger: t, result: r}
"""


def test_another_domain_without_costs_loads_and_plans(
    tmp_path: Path, library_scenario: Scenario
) -> None:
    (tmp_path / "domain.pddl").write_text(HOSPITAL_PDDL)
    (tmp_path / "behaviors.yaml").write_text(HOSPITAL_YAML)
    hospital = DomainDefinition.load(tmp_path)
    assert (hospital.name, hospital.has_action_costs) == ("hospital", False)
    specs = hospital.task_specs(library_scenario)
    assert specs["pick"].observable_preconditions(("insulin", "pharmacy")) == (
        specs["pick"].preconditions[1].ground({"?m": "insulin", "?r": "pharmacy"}),
    )
    assert specs["hand-over"].max_duration_s is None

    problem = hospital.new_problem("ward")
    room, medicine = problem.user_type("room"), problem.user_type("medicine")
    pharmacy, ward, insulin = (
        Object("pharmacy", room),
        Object("ward", room),
        Object("insulin", medicine),
    )
    problem.add_objects([pharmacy, ward, insulin])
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
