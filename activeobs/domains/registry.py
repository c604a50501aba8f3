"""Domains by name, or from a folder anywhere.

A registered domain is a package folder holding `domain.pddl` and `behaviors.yaml`; any other
folder with those two files is a domain too (`domain: path/to/folder` in a scenario). A domain
whose behaviors.yaml names a `plugin` (`module:Class`, or `file.py:Class` for a file in the
folder) is built by that `PddlDomain` subclass; otherwise by `PddlDomain` itself.
"""

from __future__ import annotations

import importlib.util
import traceback
from functools import cache
from importlib.resources import files
from pathlib import Path
from typing import TYPE_CHECKING

from activeobs.core.errors import ActiveObsError
from activeobs.core.registry import Registry, load_entry
from activeobs.domains.definition import BEHAVIORS_FILE, DomainDefinition
from activeobs.scenario.schema import Scenario

if TYPE_CHECKING:  # planning is imported only when a domain is made
    from activeobs.domains.pddl import PddlDomain

# Name -> the package whose folder holds the domain's files.
DOMAINS: Registry[str] = Registry(
    "domain",
    {
        "library": "activeobs.domains.library",
        "warehouse": "activeobs.domains.warehouse",
        "hospital": "activeobs.domains.hospital",
    },
    lazy=False,
)


def register_domain(name: str, package_or_folder: str | Path, *, replace: bool = False) -> None:
    """Register a domain: a package name, or a folder holding its files."""
    DOMAINS.register(name, str(package_or_folder), replace=replace)


def domain_names() -> tuple[str, ...]:
    return DOMAINS.names()


def domain_folder(spec: str) -> Path:
    """The folder of a registered domain (by name) or of a folder given as a path."""
    if spec in DOMAINS:
        entry = DOMAINS.get(spec)
        folder = Path(entry)
        if not folder.is_dir():
            try:
                folder = Path(str(files(entry)))
            except ModuleNotFoundError:
                raise ActiveObsError(f"domain {spec!r}: no package or folder {entry}") from None
        return folder
    folder = Path(spec)
    if folder.is_dir() and (folder / BEHAVIORS_FILE).is_file():
        return folder.resolve()
    known = ", ".join(domain_names())
    raise ActiveObsError(
        f"unknown domain {spec!r}: neither a registered domain ({known}) nor a folder with "
        f"{BEHAVIORS_FILE} and domain.pddl"
    )


@cache
def _definition_at(folder: str) -> DomainDefinition:
    return DomainDefinition.load(Path(folder))


def load_definition(spec: str) -> DomainDefinition:
    """The parsed and checked definition of a domain (parsed once per process)."""
    return _definition_at(str(domain_folder(spec)))


def domain_class(definition: DomainDefinition) -> type[PddlDomain]:
    from activeobs.domains.pddl import PddlDomain

    plugin = definition.behaviors.plugin
    if plugin is None:
        return PddlDomain
    what = f"{definition.path / BEHAVIORS_FILE}: plugin"
    module, _, attribute = plugin.partition(":")
    if module.endswith(".py"):
        cls = _class_in_file(str(definition.path / module), attribute, what)
    else:
        cls = load_entry(plugin, what=what)
    if not (isinstance(cls, type) and issubclass(cls, PddlDomain)):
        raise ActiveObsError(f"{what}: {plugin} is not a PddlDomain subclass")
    return cls


@cache
def _class_in_file(file: str, attribute: str, what: str) -> object:
    """`attribute` of a Python file, executed once per process. A file that raises is the
    user's mistake: one line naming it and the error, not a traceback."""
    path = Path(file)
    spec = importlib.util.spec_from_file_location(f"activeobs_plugin_{path.stem}", path)
    if spec is None or spec.loader is None or not path.is_file():
        raise ActiveObsError(f"{what}: no file {path}")
    loaded = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(loaded)
    except Exception as exc:  # any error of the user's file, reported with where it came from
        lines = [f.lineno for f in traceback.extract_tb(exc.__traceback__) if f.filename == file]
        where = f"{path}:{lines[-1]}" if lines else str(path)
        message = f"{what}: {where} fails to load: {type(exc).__name__}: {exc}"
        raise ActiveObsError(message) from None
    if not hasattr(loaded, attribute):
        raise ActiveObsError(f"{what}: {path} has no {attribute}")
    return getattr(loaded, attribute)


def make_domain(scenario: Scenario) -> PddlDomain:
    """The scenario's domain, for that scenario."""
    definition = load_definition(scenario.domain)
    return domain_class(definition)(definition, scenario)
