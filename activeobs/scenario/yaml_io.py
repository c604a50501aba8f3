"""Strict YAML reading for scenario files.

PyYAML implements YAML 1.1, whose implicit typing surprises people: `on`, `off`, `yes`, `no`
become booleans (and `on` is a predicate name here), `010` is octal 8, `1:30` is the integer 90,
`2024-01-02` is a date and `1e3` is a string. `StrictLoader` uses the YAML 1.2 core schema
instead: only `true`/`false` (also `True`/`TRUE`, `False`/`FALSE`) are booleans, `null`/`~`/empty
is null, integers are decimal, `0o17` or `0x1f`, floats include `1e3`, `.inf` and `.nan`; every
other plain scalar is a string. Merge keys (`<<`) are not supported.

`read_yaml` also rejects duplicate mapping keys (PyYAML silently keeps the last one) and records
the line of every value so that later errors can say `library.yaml:42`. It parses with libyaml
when PyYAML has it (several times faster on a large file; the same scalars, since the resolvers
above are PyYAML's), and with PyYAML's own parser otherwise.
"""

from __future__ import annotations

import re
from collections.abc import Hashable, Mapping
from dataclasses import dataclass, field

import yaml
from yaml.constructor import ConstructorError
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from activeobs.core.errors import ScenarioError
from activeobs.scenario.problems import Loc, format_loc

# Aliases can expand a small file into a huge tree; indexing stops at this many entries (a world
# of 5,000 places and as many objects has about 150,000).
MAX_ENTRIES = 400_000
# Shown values and keys are cut to this many characters: a huge key makes a short message.
MAX_SHOWN_CHARS = 60

_BOOL_TRUE = frozenset({"true", "True", "TRUE"})
_BOOL_FALSE = frozenset({"false", "False", "FALSE"})
_DIGITS = list("0123456789")


# The tag of a plain scalar depends on its text alone: scenario files repeat few texts ("table",
# "south", "0.5"), so each is resolved once (up to this many).
_PLAIN_TAGS: dict[str, str] = {}
_MAX_CACHED_TAGS = 20_000


class StrictLoader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 core schema scalars (see the module docstring)."""

    # A fresh table: none of the YAML 1.1 implicit resolvers are inherited.
    yaml_implicit_resolvers = {}  # noqa: RUF012 (PyYAML's own class-level table)

    def resolve(self, kind: type[Node], value: object, implicit: tuple[bool, bool]) -> str:
        if kind is ScalarNode and implicit[0] and isinstance(value, str):
            tag = _PLAIN_TAGS.get(value)
            if tag is None:
                tag = str(super().resolve(kind, value, implicit))  # type: ignore[no-untyped-call]
                if len(_PLAIN_TAGS) < _MAX_CACHED_TAGS:
                    _PLAIN_TAGS[value] = tag
            return tag
        return str(super().resolve(kind, value, implicit))  # type: ignore[no-untyped-call]


class StrictDumper(yaml.SafeDumper):
    """SafeDumper that quotes exactly the strings StrictLoader would not read back as strings."""

    yaml_implicit_resolvers = {}  # noqa: RUF012 (PyYAML's own class-level table)


def _add_implicit_resolver(tag: str, regexp: re.Pattern[str], first: list[str]) -> None:
    for cls in (StrictLoader, StrictDumper):
        cls.add_implicit_resolver(tag, regexp, first)


_add_implicit_resolver(
    "tag:yaml.org,2002:bool",
    re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
    list("tTfF"),
)
_add_implicit_resolver(
    "tag:yaml.org,2002:int",
    re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
    [*_DIGITS, "-", "+"],
)
_add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
        r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
    ),
    [*_DIGITS, "-", "+", "."],
)
_add_implicit_resolver(
    "tag:yaml.org,2002:null",
    re.compile(r"^(?:~|null|Null|NULL|)$"),
    ["~", "n", "N", ""],
)


def _scalar_text(loader: yaml.SafeLoader, node: Node) -> str:
    if not isinstance(node, ScalarNode):
        raise ConstructorError(
            None, None, f"expected a scalar, found {type(node).__name__}", node.start_mark
        )
    return str(loader.construct_scalar(node))


def _construct_bool(loader: yaml.SafeLoader, node: Node) -> bool:
    text = _scalar_text(loader, node)
    if text in _BOOL_TRUE:
        return True
    if text in _BOOL_FALSE:
        return False
    raise ConstructorError(None, None, f"expected true or false, got {text!r}", node.start_mark)


def _construct_int(loader: yaml.SafeLoader, node: Node) -> int:
    text = _scalar_text(loader, node)
    sign, digits = (-1, text[1:]) if text.startswith("-") else (1, text.removeprefix("+"))
    try:
        if digits.startswith("0o"):
            return sign * int(digits[2:], 8)
        if digits.startswith("0x"):
            return sign * int(digits[2:], 16)
        return sign * int(digits, 10)
    except ValueError:
        raise ConstructorError(
            None, None, f"expected an integer, got {text!r}", node.start_mark
        ) from None


def _construct_float(loader: yaml.SafeLoader, node: Node) -> float:
    text = _scalar_text(loader, node)
    lowered = text.lower()
    if lowered in {".inf", "+.inf"}:
        return float("inf")
    if lowered == "-.inf":
        return float("-inf")
    if lowered == ".nan":
        return float("nan")
    try:
        return float(text)
    except ValueError:
        raise ConstructorError(
            None, None, f"expected a number, got {text!r}", node.start_mark
        ) from None


StrictLoader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)
StrictLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)
StrictLoader.add_constructor("tag:yaml.org,2002:float", _construct_float)

_LoaderClass: type[StrictLoader] = StrictLoader
if getattr(yaml, "__with_libyaml__", False):
    from yaml._yaml import CParser

    class _CStrictLoader(CParser, StrictLoader):
        """StrictLoader's resolvers and constructors on libyaml's parser."""

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            yaml.constructor.SafeConstructor.__init__(self)
            yaml.resolver.Resolver.__init__(self)

    _LoaderClass = _CStrictLoader


def shorten(text: str, limit: int = MAX_SHOWN_CHARS) -> str:
    """`text`, cut to `limit` characters with "..." when longer."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


@dataclass(frozen=True)
class YamlDocument:
    """Parsed data plus the 1-based line where each field path starts."""

    source: str
    data: object
    lines: Mapping[Loc, int] = field(default_factory=dict)

    def line_of(self, loc: Loc) -> int | None:
        """Line of `loc`, or of its nearest ancestor present in the file (a missing key)."""
        for end in range(len(loc), -1, -1):
            line = self.lines.get(loc[:end])
            if line is not None:
                return line
        return None


class _Indexer:
    """Walks the node tree once: line of every path, and every duplicate key."""

    def __init__(self, loader: StrictLoader, source: str) -> None:
        self._loader = loader
        self._source = source
        self.lines: dict[Loc, int] = {}
        self.problems: list[tuple[int, str]] = []  # (line, text), sorted before reporting
        self._too_large = False

    def walk(self, node: Node, loc: Loc, active: frozenset[int]) -> None:
        if len(self.lines) >= MAX_ENTRIES:
            if not self._too_large:
                self._too_large = True
                self.problems.append(
                    (
                        0,
                        f"{self._source}: the document expands to more than {MAX_ENTRIES} "
                        "entries (through aliases?)",
                    )
                )
            return
        self.lines.setdefault(loc, node.start_mark.line + 1)
        if id(node) in active:  # a recursive alias: the structure refers to itself
            return
        inner = active | {id(node)}
        if isinstance(node, SequenceNode):
            for index, item in enumerate(node.value):
                self.walk(item, (*loc, index), inner)
        elif isinstance(node, MappingNode):
            first_line: dict[Hashable, int] = {}
            for key_node, value_node in node.value:
                key = self._key(key_node)
                if key is None:
                    continue
                line = key_node.start_mark.line + 1
                if key in first_line:
                    where = format_loc((*loc, key)) if isinstance(key, str | int) else repr(key)
                    self.problems.append(
                        (
                            line,
                            f"{self._source}:{line}: {shorten(where)}: duplicate key "
                            f"{shorten(repr(key))} (first given at line {first_line[key]})",
                        )
                    )
                    continue
                first_line[key] = line
                if isinstance(key, str | int):
                    self.lines[(*loc, key)] = line
                    self.walk(value_node, (*loc, key), inner)

    def _key(self, key_node: Node) -> Hashable | None:
        if not isinstance(key_node, ScalarNode):
            return None  # PyYAML itself rejects unhashable keys when constructing
        key: object = self._loader.construct_object(key_node)
        return key if isinstance(key, Hashable) else None


def dump_yaml(data: object) -> str:
    """YAML text that `read_yaml` reads back as `data` (keys in insertion order)."""
    # allow_unicode=False: PyYAML emits some line-break characters raw otherwise (they fold).
    return yaml.dump(data, Dumper=StrictDumper, sort_keys=False, allow_unicode=False)


def read_yaml(text: str, source: str) -> YamlDocument:
    """Parse one YAML document with `StrictLoader`.

    Raises ScenarioError (naming `source` and the line) on a syntax error, a duplicate key or a
    value the strict schema cannot construct. An empty document gives `data=None`.
    """
    bad = yaml.reader.Reader.NON_PRINTABLE.search(text)
    if bad is not None:  # the reader's own check, made here: libyaml counts bytes, not lines
        line = text.count("\n", 0, bad.start()) + 1
        problem = (
            f"{source}:{line}: not valid YAML: unacceptable character #x{ord(bad.group()):04x}"
        )
        raise ScenarioError(source, [problem])
    try:
        loader = _LoaderClass(text)
    except yaml.reader.ReaderError as exc:  # the reader checks characters up front
        line = text.count("\n", 0, exc.position) + 1
        problem = f"{source}:{line}: not valid YAML: unacceptable character #x{exc.character:04x}"
        raise ScenarioError(source, [problem]) from None
    try:
        node = loader.get_single_node()
        if node is None:
            return YamlDocument(source, None, {})
        indexer = _Indexer(loader, source)
        indexer.walk(node, (), frozenset())
        if indexer.problems:
            raise ScenarioError(source, [text for _, text in sorted(indexer.problems)])
        data: object = loader.construct_document(node)
        return YamlDocument(source, data, indexer.lines)
    except yaml.MarkedYAMLError as exc:
        if "maximum nesting depth" in str(exc.problem):  # libyaml's own limit
            raise ScenarioError(source, [f"{source}: not valid YAML: nested too deeply"]) from None
        raise ScenarioError(source, [_describe_yaml_error(exc, source)]) from None
    except yaml.YAMLError as exc:  # errors without a position
        raise ScenarioError(
            source, [f"{source}: not valid YAML: {shorten(str(exc), 200)}"]
        ) from None
    except RecursionError:  # PyYAML composes and constructs recursively
        raise ScenarioError(source, [f"{source}: not valid YAML: nested too deeply"]) from None
    finally:
        loader.dispose()


def _describe_yaml_error(exc: yaml.MarkedYAMLError, source: str) -> str:
    mark = exc.problem_mark or exc.context_mark
    where = f"{source}:{mark.line + 1}:{mark.column + 1}" if mark is not None else source
    parts = [p for p in (exc.context, exc.problem) if p]
    detail = "; ".join(parts) if parts else "not valid YAML"
    return f"{where}: not valid YAML: {detail}"
