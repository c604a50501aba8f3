"""The core packages know no domain: no word of the library domain appears in them.

Every .py file of the core packages is tokenized; identifiers, string literals (docstrings
included), and comments are checked. The rules:

- Words. Each token is cut into words: on every character that is not a letter (so `_`, digits,
  `.`, `-` and spaces all separate words) and at camelCase boundaries. A word is reported when
  it is, ignoring case, one of `LIBRARY_WORDS` (book, shelf, table, fetch, library and their
  forms). So `goto_shelf`, `goto_table`, `table_4`, `BookShelf`, `task/fetch/command` and "the
  table" are reported; so would be a generic-sounding `travel_table_s` or `length_table` (name
  such things `..._matrix` or `..._map`). Words that merely contain one are not: `fetchone`,
  `immutable`, `executable`, `bookkeeping`.
- Predicate and behavior names. A string literal whose value is exactly "on" or "place" is
  reported, and so is a quoted 'on' or "place" inside a string or comment (a docstring example
  such as value_of("on", ...)). The *word* place is not reported: places (where objects lie)
  are a concept of the framework, and `PlaceGoal` is the robot's generic put-down skill.

`ALLOWED` lists the exceptions, each by file and exact spelling, with the reason.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from collections.abc import Collection
from pathlib import Path

from tests.architecture.packages import CORE_PACKAGES, REPO

LIBRARY_WORDS = frozenset(
    {
        "book",
        "books",
        "bookshelf",
        "bookshelves",
        "shelf",
        "shelves",
        "table",
        "tables",
        "fetch",
        "fetches",
        "fetched",
        "fetching",
        "library",
        "libraries",
    }
)
LIBRARY_LITERALS = frozenset({"on", "place"})
# (file relative to the checkout, spelling as written in the source) -> why it is allowed.
ALLOWED: dict[tuple[str, str], str] = {
    ("activeobs/runtime/durable.py", "TABLE"): "the SQL keyword of CREATE TABLE in the schema",
    ("activeobs/robot/skills.py", '"place"'): (
        "the wire tag of PlaceGoal, the robot's generic put-down skill (the pair of pick); "
        "a name of the robot interface, not of a domain's behavior"
    ),
}

_RUN = re.compile(r"[A-Za-z]+")
_WORD = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+")
_QUOTED = re.compile(r"""(["'])(on|place)\1""")


def _words(text: str) -> list[str]:
    """`text` cut into words at non-letters and camelCase boundaries ("goToShelf_2" -> go, To,
    Shelf; "HTTPServer" -> HTTP, Server)."""
    return [w for run in _RUN.findall(text) for w in _WORD.findall(run)]


def _literal(token: str) -> object:
    try:
        return ast.literal_eval(token)
    except (ValueError, SyntaxError):
        return None  # an f-string: its words are still checked


def _hits(source: str) -> list[tuple[int, str, str]]:
    """(line, spelling, shown) of every library name in `source`: `spelling` is the word or
    literal as written, `shown` the identifier, or the piece of text between spaces, it is in."""
    hits: list[tuple[int, str, str]] = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in (tokenize.NAME, tokenize.STRING, tokenize.COMMENT):
            continue
        if tok.type == tokenize.STRING and _literal(tok.string) in LIBRARY_LITERALS:
            hits.append((tok.start[0], tok.string, tok.string))
            continue
        for offset, text in enumerate(tok.string.split("\n")):
            line = tok.start[0] + offset
            for piece in [text] if tok.type == tokenize.NAME else text.split():
                hits.extend((line, w, piece) for w in _words(piece) if w.lower() in LIBRARY_WORDS)
                if tok.type != tokenize.NAME:
                    hits.extend((line, m.group(0), piece) for m in _QUOTED.finditer(piece))
    return hits


def domain_names(
    source: str, path: str, allowed: Collection[tuple[str, str]] = ALLOWED
) -> list[str]:
    """`path:line: token` for every library name in `source` that `allowed` does not allow."""
    found: list[str] = []
    for line, spelling, shown in _hits(source):
        report = f"{path}:{line}: {shown}"
        if (path, spelling) not in allowed and report not in found:
            found.append(report)
    return found


def core_files() -> list[Path]:
    files: list[Path] = []
    for package in CORE_PACKAGES:
        root = REPO / "activeobs" / package
        assert (root / "__init__.py").is_file(), f"core package {package} is missing"
        files.extend(sorted(root.rglob("*.py")))
    return files


def test_core_packages_name_no_library_words() -> None:
    found: list[str] = []
    for file in core_files():
        path = file.relative_to(REPO).as_posix()
        found.extend(domain_names(file.read_text(encoding="utf-8"), path))
    assert not found, "library names in the core packages:\n" + "\n".join(found)


def test_every_exception_is_still_needed() -> None:
    """An exception that no longer matches anything is removed, not kept as a loophole."""
    used: set[tuple[str, str]] = set()
    for file in core_files():
        path = file.relative_to(REPO).as_posix()
        if any(allowed_path == path for allowed_path, _ in ALLOWED):
            hits = _hits(file.read_text(encoding="utf-8"))
            used.update((path, spelling) for _, spelling, _ in hits)
    assert set(ALLOWED) <= used, f"unused exceptions: {sorted(set(ALLOWED) - used)}"


def test_checker_reports_library_names() -> None:
    snippet = (
        "# Walk to the table first.\n"
        "def goto_shelf_2(bookShelf: str) -> str:\n"
        '    """Then fetch it,\n'
        '    from the LIBRARY."""\n'
        '    agent = "task_exec.goto_shelf"\n'
        '    pred, kind = "on", "place"\n'
        "    return value_of(f\"'on'\", agent)  # a fetchone() and an immutable place are fine\n"
    )
    assert domain_names(snippet, "snippet.py", allowed={}) == [
        "snippet.py:1: table",
        "snippet.py:2: goto_shelf_2",
        "snippet.py:2: bookShelf",
        "snippet.py:3: fetch",
        'snippet.py:4: LIBRARY."""',
        'snippet.py:5: "task_exec.goto_shelf"',
        'snippet.py:6: "on"',
        'snippet.py:6: "place"',
        "snippet.py:7: f\"'on'\"",
    ]
    assert domain_names(snippet, "snippet.py", allowed={("snippet.py", "table"): "a test"}) == [
        "snippet.py:2: goto_shelf_2",
        "snippet.py:2: bookShelf",
        "snippet.py:3: fetch",
        'snippet.py:4: LIBRARY."""',
        'snippet.py:5: "task_exec.goto_shelf"',
        'snippet.py:6: "on"',
        'snippet.py:6: "place"',
        "snippet.py:7: f\"'on'\"",
    ]
