"""Layering: which packages may import which.

Imports are read with `ast` from every .py file, wherever they are (module level, inside a
function, under `if TYPE_CHECKING:`), absolute or relative. `from a.b import c` counts as an
import of `a.b` and, if that is allowed, of `a.b.c` (c may be a module). The rules:

- `activeobs.planning` does not import `activeobs.domains`;
- `activeobs.runtime` does not import `activeobs.agents`;
- `activeobs.knowledge` does not import `activeobs.scenario`;
- no core package imports a concrete domain (a package under `activeobs/domains/`, such as
  `activeobs.domains.library`).

Imports by name at run time (`importlib.import_module("...")`) are not seen here; the name
test (test_no_domain_names.py) catches a concrete domain's name in a string.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

from tests.architecture.packages import CORE_PACKAGES, REPO

PACKAGE = REPO / "activeobs"
# (importing package, imported package it must not reach)
FORBIDDEN = (
    ("activeobs.planning", "activeobs.domains"),
    ("activeobs.runtime", "activeobs.agents"),
    ("activeobs.knowledge", "activeobs.scenario"),
)


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def module_name(file: Path) -> str:
    parts = list(file.relative_to(REPO).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(
    source: str, module: str, *, is_package: bool = False
) -> Iterator[tuple[int, str, tuple[str, ...]]]:
    """(line, imported module, the names it imports from it) of every import statement in
    `source`, the source of `module` (`is_package`: of a package's __init__). Relative imports
    are resolved against `module`."""
    package = module if is_package else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, ()
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = parts[: len(parts) - (node.level - 1)]
                target = ".".join([*base, node.module] if node.module else base)
            else:
                target = node.module or ""
            yield node.lineno, target, tuple(a.name for a in node.names if a.name != "*")


def concrete_domains() -> tuple[str, ...]:
    found = tuple(
        f"activeobs.domains.{d.name}"
        for d in sorted((PACKAGE / "domains").iterdir())
        if (d / "__init__.py").is_file()
    )
    assert "activeobs.domains.library" in found
    return found


def violations(source: str, module: str, *, is_package: bool = False) -> list[str]:
    """`module:line: imports x` for every import the rules forbid in `source`."""
    rules = [(importer, imported) for importer, imported in FORBIDDEN if _within(module, importer)]
    if any(_within(module, f"activeobs.{p}") for p in CORE_PACKAGES):
        rules.extend((module, domain) for domain in concrete_domains())
    found: list[str] = []
    for line, target, names in sorted(imports(source, module, is_package=is_package)):
        # `from a.b import c` reaches a.b, and a.b.c if c is a module.
        for reached in (target, *(f"{target}.{name}" for name in names)):
            if any(_within(reached, imported) for _, imported in rules):
                found.append(f"{module}:{line}: imports {reached}")
                break
    return found


def test_layers() -> None:
    found: list[str] = []
    for package in CORE_PACKAGES:
        root = PACKAGE / package
        assert (root / "__init__.py").is_file(), f"core package {package} is missing"
        for file in sorted(root.rglob("*.py")):
            source = file.read_text(encoding="utf-8")
            found.extend(
                violations(source, module_name(file), is_package=file.name == "__init__.py")
            )
    assert not found, "imports across layers:\n" + "\n".join(found)


def test_scanner_sees_every_kind_of_import() -> None:
    snippet = (
        "import os\n"
        "from activeobs.domain.facts import Fact\n"
        "\n"
        "def plan() -> None:\n"
        "    from activeobs.domains.library.domain import LibraryDomain\n"
        "    if True:\n"
        "        import activeobs.domains.pddl\n"
        "\n"
        "class C:\n"
        "    def m(self) -> None:\n"
        "        from ..domains import library\n"
    )
    assert violations(snippet, "activeobs.planning.engines") == [
        "activeobs.planning.engines:5: imports activeobs.domains.library.domain",
        "activeobs.planning.engines:7: imports activeobs.domains.pddl",
        "activeobs.planning.engines:11: imports activeobs.domains",
    ]
    # Outside planning only the concrete domain is forbidden.
    assert violations(snippet, "activeobs.sim.world_sim") == [
        "activeobs.sim.world_sim:5: imports activeobs.domains.library.domain",
        "activeobs.sim.world_sim:11: imports activeobs.domains.library",
    ]
    assert violations("from . import agents\n", "activeobs.runtime", is_package=True) == []
    assert violations("from .. import agents\n", "activeobs.runtime.durable") == [
        "activeobs.runtime.durable:1: imports activeobs.agents"
    ]
    # The rules do not apply outside their packages.
    assert violations(snippet, "activeobs.domains.registry") == []
