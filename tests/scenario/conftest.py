"""A small version 2 scenario of the library domain, written out in block style (one value per
line), and ways to break it.

Tests edit its text, write it to a temporary file and check that the loader's message names that
file, the line of the edited value, its field path and what was expected.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.scenario import Scenario, parse_scenario

TINY_YAML = """\
schema_version: 2
name: tiny
seed: 3
domain: library
simulator: world
world:
  room:
    width_m: 6.0
    height_m: 4.0
  place_types:
    shelf:
      slots: 5
      occludes: true
      surface: face
  places:
    - name: shelf_a
      type: shelf
      center: [0.2, 2.0]
      size_m: [0.4, 1.2]
      face: east
    - name: shelf_b
      type: shelf
      center: [3.0, 3.8]
      size_m: [1.2, 0.4]
      face: south
    - name: table_a
      type: table
      center: [4.5, 1.0]
      size_m: [1.0, 0.6]
      face: north
robot:
  radius_m: 0.3
  start:
    x_m: 3.0
    y_m: 1.5
durations_s:
  verify: 8.0
objects:
  - name: book_a
    type: book
    marker_id: 1
    at: shelf_a
  - name: book_b
    type: book
    marker_id: 2
    at: shelf_b
knowledge:
  half_life_s:
    on: 300.0
  prior:
    - fact: on(book_a, shelf_a)
      confidence: 0.9
movers:
  events:
    - t_s: 0.0
      object: book_b
      from: shelf_b
      to: shelf_a
tasks:
  - on(book_a, table_a)
search_order: [shelf_b, shelf_a]
"""


@dataclass(frozen=True)
class Variant:
    """An edited copy of TINY_YAML on disk."""

    path: Path
    text: str

    def line_of(self, needle: str) -> int:
        """1-based line of the only line equal to `needle`, else of the only line containing it:
        the test's own oracle for line numbers."""
        lines = list(enumerate(self.text.splitlines(), start=1))
        hits = [n for n, line in lines if line == needle]
        if not hits:
            hits = [n for n, line in lines if needle in line]
        assert len(hits) == 1, f"{needle!r} is on lines {hits}"
        return hits[0]

    def problem(self, error: ScenarioError, line: int, field: str) -> str:
        """The one problem reported as `file:line: field: ...`; fails the test if absent."""
        prefix = f"{self.path}:{line}: {field}: "
        matches = [p for p in error.problems if p.startswith(prefix)]
        assert len(matches) == 1, f"no single problem starting {prefix!r} in {error.problems}"
        return matches[0]


def edit(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


@pytest.fixture
def make_variant(tmp_path: Path) -> Callable[..., Variant]:
    """make_variant((old, new), ...) writes TINY_YAML with each edit applied."""

    def make(*edits: tuple[str, str], name: str = "tiny.yaml") -> Variant:
        text = TINY_YAML
        for old, new in edits:
            text = edit(text, old, new)
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return Variant(path, text)

    return make


@pytest.fixture(scope="session")
def tiny_scenario() -> Scenario:
    return parse_scenario(TINY_YAML, "tiny.yaml")


@pytest.fixture(scope="session")
def tiny_yaml() -> str:
    return TINY_YAML
