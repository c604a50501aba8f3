"""The outputs docs/domains.md shows are what the tool prints.

A fenced block of the doc right after a line `<!-- checked: NAME -->` is the output of the case
NAME below: each of its runs copies `examples/tidy_home` to a fresh `my_home`, makes its edits
(each `old` text must be in its file once), runs `activeobs validate|run my_home/scenario.yaml`
from the folder that holds `my_home`, and checks the exit code. The block is the runs' outputs,
one after another, with the absolute folder written `/…/`: stderr for a user error (exit code 2),
stdout for `validate` that passes, and the last line (`why: ...`) for a run that fails (exit
code 1). Only outputs that do not depend on the planner's timing are tagged.

When the tool's wording changes, this fails with the output to paste into the doc.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / "docs" / "domains.md"
TEMPLATE = REPO / "examples" / "tidy_home"

Edit = tuple[str, str, str]  # a file of my_home, a text in it once, what replaces it


@dataclass(frozen=True)
class Run:
    edits: tuple[Edit, ...] = ()
    command: str = "validate"
    code: int = 2


PUT_AWAY = """  put_away:
    skill: place
    target: b
    args: {object: t, place: b}
    duration_s: 8.0
    limit_s: 20.0
    cost: put-cost
"""
SKILL = ("behaviors.yaml", "skill: navigate", "skill: navigation")
OBJECT_FIRST = ("behaviors.yaml", "lies: {object: t, place: s}", "lies: {object: s, place: t}")
PLUGIN = "plugin: tidy.py:TidyHome"
ROUTER = ("scenario.yaml", "simulator: world", "simulator: world\nplanner: ortools-routing")

CASES: dict[str, tuple[Run, ...]] = {
    "ok": (Run(code=0),),
    "unknown-key": (Run((("behaviors.yaml", "    duration_s: 12.0 ", "    duration: 12.0 "),)),),
    "behaviors-checks": (
        Run((SKILL,)),
        Run((("behaviors.yaml", "skill: pick", "skill: scan"),)),
        Run((("behaviors.yaml", PUT_AWAY, ""),)),
        Run((OBJECT_FIRST,)),
    ),
    "two-problems": (Run((SKILL, OBJECT_FIRST)),),
    "pddl": (
        Run(
            (
                (
                    "domain.pddl",
                    "    (hand-empty))\n  (:functions",
                    "    (hand-empty)\n  (:functions",
                ),
            )
        ),
        Run((("domain.pddl", "location toy - object", "location toy go - object"),)),
    ),
    "no-folder": (Run((("scenario.yaml", "domain: .  ", "domain: ../my_hom  "),)),),
    "scenario-fields": (
        Run(
            (
                (
                    "scenario.yaml",
                    "durations_s: {pick_up: 12.0, put_away: 8.0}",
                    "durations_s: {pickup: 12.0, put_away: 8.0, go: 10.0}",
                ),
                ("scenario.yaml", "    box: {slots: 4", "    crate: {slots: 4"),
                ("scenario.yaml", "  - lies(ball, box_living)", "  - lies(ball, sofa)"),
                ("scenario.yaml", '{fact: "lies(ball, rug)"', '{fact: "holding(ball)"'),
            )
        ),
    ),
    "object-type": (
        Run((("scenario.yaml", "{name: ball, type: toy", "{name: ball, type: spot"),)),
    ),
    "plugins": (
        Run((("behaviors.yaml", PLUGIN, "plugin: tidy.py:Tidy"),)),
        Run((("tidy.py", "class TidyHome(PddlDomain):", "class TidyHome:"),)),
        Run(
            (
                (
                    "tidy.py",
                    "from activeobs.domains.pddl import PddlDomain\n",
                    "from activeobs.domains.pddl import PddlDomain\nimport tidy_helpers\n",
                ),
            )
        ),
        Run((("behaviors.yaml", PLUGIN, "plugin: tidy:TidyHome"),)),
    ),
    "run-no-start": (
        Run(
            (
                (
                    "domain.pddl",
                    ":parameters (?from - location ?to - spot)",
                    ":parameters (?from - spot ?to - spot)",
                ),
            ),
            command="run",
            code=1,
        ),
    ),
    "routing-refused": (Run((ROUTER,)),),
    "routing-swapped": (
        Run(
            (
                (
                    "behaviors.yaml",
                    PLUGIN,
                    f"routing: {{goal: lies, pick: put_away, drop: pick_up}}\n{PLUGIN}",
                ),
            )
        ),
    ),
}

TAGGED = re.compile(r"^<!-- checked: ([\w-]+) -->\n```[^\n]*\n(.*?)^```$", re.MULTILINE | re.DOTALL)


def tagged_blocks() -> dict[str, str]:
    blocks: dict[str, str] = {}
    for match in TAGGED.finditer(DOC.read_text(encoding="utf-8")):
        name, block = match.groups()
        assert name not in blocks, f"{name} is tagged twice in {DOC}"
        blocks[name] = block.rstrip("\n")
    return blocks


def activeobs_command() -> list[str]:
    script = Path(sys.executable).parent / "activeobs"
    if script.is_file():
        return [str(script)]
    found = shutil.which("activeobs")
    return [found] if found is not None else [sys.executable, "-m", "activeobs.cli"]


def output_of(run: Run, parent: Path) -> str:
    folder = parent / "my_home"
    shutil.copytree(TEMPLATE, folder, ignore=shutil.ignore_patterns("__pycache__"))
    for name, old, new in run.edits:
        path = folder / name
        text = path.read_text(encoding="utf-8")
        assert text.count(old) == 1, f"{old!r} is not once in {name}"
        path.write_text(text.replace(old, new), encoding="utf-8")
    result = subprocess.run(
        [*activeobs_command(), run.command, "my_home/scenario.yaml"],
        capture_output=True,
        text=True,
        cwd=parent,
        env={**os.environ, "COLUMNS": "200"},
        timeout=300,
    )
    assert result.returncode == run.code, result.stdout + result.stderr
    if run.code == 2:
        out = result.stderr
    elif run.code == 1:
        out = result.stdout.splitlines()[-1]
    else:
        out = result.stdout
    for absolute in {str(parent.resolve()), str(parent)}:
        out = out.replace(absolute + os.sep, "/…/")
    return out.rstrip("\n")


def test_every_tag_has_a_case_and_every_case_a_tag() -> None:
    assert sorted(tagged_blocks()) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_doc_shows_what_the_tool_prints(name: str, tmp_path: Path) -> None:
    block = tagged_blocks().get(name)
    assert block is not None, f"no block tagged <!-- checked: {name} --> in {DOC}"
    outputs = [output_of(run, tmp_path / str(i)) for i, run in enumerate(CASES[name])]
    printed = "\n".join(outputs)
    assert block == printed, f"docs/domains.md, block {name}: the tool now prints\n{printed}"
