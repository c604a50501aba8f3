"""Strict YAML: YAML 1.2 booleans and numbers, duplicate keys rejected, line numbers kept."""

from __future__ import annotations

import math

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.core.errors import ScenarioError
from activeobs.scenario.yaml_io import dump_yaml, read_yaml

YAML_11_BOOLEANS = ["on", "off", "On", "OFF", "yes", "no", "Yes", "NO", "y", "n", "Y", "N"]


@pytest.mark.parametrize("word", YAML_11_BOOLEANS)
def test_yaml_11_boolean_words_are_strings(word: str) -> None:
    document = read_yaml(f"{word}: {word}\nlist: [{word}]\n", "t.yaml")
    assert document.data == {word: word, "list": [word]}


@pytest.mark.parametrize(
    ("text", "value"),
    [("true", True), ("false", False), ("True", True), ("FALSE", False)],
)
def test_true_and_false_are_booleans(text: str, value: bool) -> None:
    assert read_yaml(f"a: {text}\n", "t.yaml").data == {"a": value}


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("010", 10),  # YAML 1.1: octal 8
        ("-7", -7),
        ("0o17", 15),
        ("0x1f", 31),
        ("1e3", 1000.0),  # YAML 1.1: the string "1e3"
        ("2.5", 2.5),
        (".5", 0.5),
        ("-.inf", -math.inf),
        ("1:30", "1:30"),  # YAML 1.1: the integer 90
        ("2024-01-02", "2024-01-02"),  # YAML 1.1: a date
        ("~", None),
        ("null", None),
        ("", None),
        ("shelf_1", "shelf_1"),
    ],
)
def test_yaml_12_core_scalars(text: str, value: object) -> None:
    assert read_yaml(f"a: {text}\n", "t.yaml").data == {"a": value}


def test_explicit_bool_tag_is_strict_too() -> None:
    with pytest.raises(ScenarioError) as caught:
        read_yaml("a: !!bool yes\n", "t.yaml")
    expected = "t.yaml:1:4: not valid YAML: expected true or false, got 'yes'"
    assert caught.value.problems == [expected]


def test_duplicate_keys_are_all_reported_in_file_order() -> None:
    text = "a: 1\nb:\n  c: 1\n  c: 2\na: 3\n"
    with pytest.raises(ScenarioError) as caught:
        read_yaml(text, "dup.yaml")
    assert caught.value.problems == [
        "dup.yaml:4: b.c: duplicate key 'c' (first given at line 3)",
        "dup.yaml:5: a: duplicate key 'a' (first given at line 1)",
    ]


def test_syntax_error_names_file_line_and_column() -> None:
    with pytest.raises(ScenarioError) as caught:
        read_yaml("a: 1\nb: [1, 2\nc: 3\n", "bad.yaml")
    (problem,) = caught.value.problems
    assert problem.startswith("bad.yaml:3:")
    assert "not valid YAML" in problem


def test_control_character_names_its_line() -> None:
    with pytest.raises(ScenarioError) as caught:
        read_yaml("a: 1\nb: \x07\n", "bad.yaml")
    assert caught.value.problems == ["bad.yaml:2: not valid YAML: unacceptable character #x0007"]


def test_line_of_falls_back_to_the_nearest_ancestor() -> None:
    document = read_yaml("top:\n  items:\n    - {x: 1}\n    - x: 2\n      y: 3\n", "t.yaml")
    assert document.line_of(("top", "items", 1, "y")) == 5
    assert document.line_of(("top", "items", 0, "x")) == 3
    assert document.line_of(("top", "items", 1, "missing")) == 4
    assert document.line_of(("nowhere",)) == 1


def test_empty_document_has_no_data() -> None:
    assert read_yaml("# only a comment\n", "t.yaml").data is None


def test_recursive_alias_does_not_hang() -> None:
    document = read_yaml("a: &x [1, *x]\n", "t.yaml")
    assert isinstance(document.data, dict)
    assert document.line_of(("a", 1)) == 1


def test_absurd_nesting_is_an_error_not_a_crash() -> None:
    with pytest.raises(ScenarioError) as caught:
        read_yaml("a: " + "[" * 1000 + "]" * 1000 + "\n", "deep.yaml")
    assert caught.value.problems == ["deep.yaml: not valid YAML: nested too deeply"]


def test_alias_bomb_is_refused() -> None:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 7)]
    with pytest.raises(ScenarioError) as caught:
        read_yaml("\n".join(lines) + "\n", "bomb.yaml")
    assert "more than" in caught.value.problems[0]


# Strings of letters and '_' cannot be numbers; safe_dump quotes the YAML 1.1 booleans among them.
_names = st.text(alphabet="abcdefghijklmnopqrstuvwxyzONYF_", min_size=1, max_size=8)
_leaves = (
    st.none()
    | st.booleans()
    | st.integers(-(10**6), 10**6)
    | st.floats(allow_nan=False, width=64)
    | _names
)
_documents = st.recursive(
    _leaves,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(_names, inner, max_size=4),
    max_leaves=20,
)


def _paths(value: object, prefix: tuple[str | int, ...] = ()) -> list[tuple[str | int, ...]]:
    found = [prefix]
    if isinstance(value, dict):
        for key, item in value.items():
            found += _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            found += _paths(item, (*prefix, index))
    return found


@settings(max_examples=80, deadline=None)
@given(st.dictionaries(_names, _documents, min_size=1, max_size=5))
def test_round_trip_and_every_value_has_a_line(data: dict[str, object]) -> None:
    for flow in (False, True):
        text = yaml.safe_dump(data, default_flow_style=flow, sort_keys=False)
        document = read_yaml(text, "t.yaml")
        assert document.data == data
        n_lines = len(text.splitlines())
        for path in _paths(data):
            line = document.lines.get(path)
            assert line is not None, path
            assert 1 <= line <= n_lines


_any_leaves = (
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=12)
)
_any_documents = st.recursive(
    _any_leaves,
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.text(min_size=1, max_size=8), inner, max_size=4)
    ),
    max_leaves=20,
)


@settings(max_examples=100, deadline=None)
@given(_any_documents)
def test_dump_yaml_round_trips_any_text(data: object) -> None:
    # Any string, including "on", "1e3", "010" and "null", comes back as that string.
    assert read_yaml(dump_yaml(data), "t.yaml").data == data
