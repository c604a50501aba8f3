"""Version 1 scenario files (the library-only format) to version 2.

Version 1 knew books, shelves and tables; version 2 knows the library domain's objects, places
and facts. The conversion is mechanical: furniture becomes places of type shelf or table, books
objects of type book, prior facts and tasks the facts on(book, place), readers movers, and the
named durations and limits those of the library's behaviors. Where version 1 left something to
a default that version 2 reads differently, the result spells version 1's meaning out (the
search order, where random readers put books). `activeobs migrate OLD NEW` writes the result;
the loader refuses version 1 and says so.

Only the sections that change shape are checked here (a key version 1 did not have would be
lost in the conversion, so it is an error); the sections carried over as they are (`robot`,
`camera`, `faults`, `scheduling`, `world.room`, `world.walls`) are checked by the version 2
schema when the result is loaded.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from activeobs.core.errors import ScenarioError
from activeobs.scenario.problems import Loc, Problem, did_you_mean, format_loc
from activeobs.scenario.yaml_io import YamlDocument

# v1 durations field -> the library behaviors whose nominal duration it was.
_DURATIONS = {"scan_s": ("search", "verify"), "fetch_s": ("fetch",), "place_s": ("place",)}
# v1 durations fields that are the simulator's in version 2.
_SIMULATION = {"jitter_fraction": "jitter_fraction", "fetch_failed_s": "absent_attempt_s"}
_LIMITS = {
    "goto_shelf_s": "goto_shelf",
    "goto_table_s": "goto_table",
    "fetch_s": "fetch",
    "place_s": "place",
    "verify_s": "verify",
    "search_s": "search",
}
_PLACE_TYPES = {
    "shelf": {"slots": 5, "occludes": True, "surface": "face"},
    "table": {"slots": 3, "occludes": False, "surface": "top"},
}
# Version 1's defaults, written out: version 2 takes defaults from the domain, which may change.
_V1_DURATIONS = {"search": 8.0, "verify": 8.0, "fetch": 25.0, "place": 12.0}
_V1_LIMITS: dict[str, float | None] = {
    "goto_shelf": 70.0,
    "goto_table": 70.0,
    "fetch": 60.0,
    "place": 30.0,
    "verify": 15.0,
    "search": None,
}

# The keys of each version 1 mapping this module reshapes.
_TOP = (
    "schema_version",
    "name",
    "description",
    "seed",
    "world",
    "robot",
    "camera",
    "durations",
    "faults",
    "limits",
    "books",
    "knowledge",
    "readers",
    "tasks",
    "search_order",
    "scheduling",
)
_WORLD = ("room", "walls", "furniture")
_FURNITURE = ("name", "kind", "center", "size_m", "face", "occludes", "slots")
_DURATION_KEYS = ("scan_s", "fetch_s", "fetch_failed_s", "place_s", "jitter_fraction")
_BOOK = ("name", "marker_id", "place")
_KNOWLEDGE = ("threshold", "default_half_life_s", "half_life_s", "prior")
_PRIOR = ("book", "place", "confidence", "age_s")
_READERS = ("events", "stochastic", "spare_delivered")
_EVENT = ("t_s", "book", "from", "to")
_STOCHASTIC = ("rate_per_s", "places", "until_s")
_TASK = ("book", "to")

# Keys only one of the two versions has, to tell them apart when schema_version is left out.
_V1_ONLY = ("durations", "limits", "books", "readers")
_V2_ONLY = ("domain", "simulator", "durations_s", "limits_s", "simulation", "objects", "movers")


def version_1_keys(data: Mapping[Any, Any]) -> list[str]:
    """The keys of `data` that only version 1 has, as field paths."""
    found = [key for key in _V1_ONLY if key in data]
    world = data.get("world")
    if isinstance(world, Mapping) and "furniture" in world:
        found.append("world.furniture")
    return found


def _version_2_keys(data: Mapping[Any, Any]) -> list[str]:
    found = [key for key in _V2_ONLY if key in data]
    world = data.get("world")
    if isinstance(world, Mapping):
        found += [f"world.{key}" for key in ("places", "place_types") if key in world]
    return found


class _Reader:
    """Reads the version 1 mappings, collecting every problem instead of stopping."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def mapping(self, value: object, loc: Loc, keys: Sequence[str]) -> dict[str, Any] | None:
        """The known keys of a mapping (the others are problems); None for a non-mapping."""
        if not isinstance(value, Mapping):
            shown = "a list" if isinstance(value, list) else repr(value)
            self.problems.append(
                Problem(loc, f"expected a mapping with keys: {', '.join(keys)}, got {shown}")
            )
            return None
        for key in value:
            if key not in keys:
                self.problems.append(
                    Problem(
                        (*loc, str(key)),
                        f"unknown version 1 key {key!r} (expected one of: {', '.join(keys)})"
                        + did_you_mean(str(key), keys),
                    )
                )
        return {k: v for k, v in value.items() if k in keys}

    def required(self, record: Mapping[str, Any], loc: Loc, keys: Sequence[str]) -> bool:
        missing = [key for key in keys if key not in record]
        for key in missing:
            self.problems.append(Problem(loc, f"required key {key!r} is missing"))
        return not missing

    def items(self, value: object, loc: Loc) -> list[Any]:
        if value is None:
            return []
        if not isinstance(value, list):
            self.problems.append(Problem(loc, f"expected a list, got {value!r}"))
            return []
        return value

    def records(
        self, value: object, loc: Loc, keys: Sequence[str], required: Sequence[str]
    ) -> list[dict[str, Any]]:
        """The well-formed mappings of a list of them (the others are problems)."""
        out = []
        for index, item in enumerate(self.items(value, loc)):
            record = self.mapping(item, (*loc, index), keys)
            if record is not None and self.required(record, (*loc, index), required):
                out.append(record)
        return out

    def section(self, data: Mapping[str, Any], key: str, keys: Sequence[str]) -> dict[str, Any]:
        if key not in data or data[key] is None:
            return {}
        return self.mapping(data[key], (key,), keys) or {}


def migrate_v1(
    data: Mapping[str, Any],
    source: str = "<scenario>",
    *,
    document: YamlDocument | None = None,
) -> dict[str, Any]:
    """A version 2 scenario mapping for a version 1 one.

    Raises ScenarioError, one line per problem, for a file that is not version 1 and for keys
    the conversion would lose or needs. Pass the YAML `document` for line numbers.
    """
    version = data.get("schema_version", 1)
    if version != 1 or isinstance(version, bool):
        found = Problem(
            ("schema_version",),
            f"expected a version 1 scenario, got schema_version {version!r}; only version 1 "
            "files need migrating",
        )
        raise ScenarioError(source, [_render(found, source, document)])
    if "schema_version" not in data and _version_2_keys(data):
        found = Problem(
            (),
            f"expected a version 1 scenario, but {', '.join(_version_2_keys(data))} are version "
            "2 keys; only version 1 files need migrating",
        )
        raise ScenarioError(source, [_render(found, source, document)])
    reader = _Reader()
    top = reader.mapping(data, (), _TOP) or {}
    reader.required(top, (), ("name", "world", "robot", "books", "tasks"))
    out = _convert(top, reader)
    if reader.problems:
        raise ScenarioError(source, _render_all(reader.problems, source, document))
    return out


def _convert(data: Mapping[str, Any], reader: _Reader) -> dict[str, Any]:
    out: dict[str, Any] = {"schema_version": 2}
    for key in ("name", "description", "seed"):
        if key in data:
            out[key] = data[key]
    out["domain"] = "library"
    out["simulator"] = "world"

    world = reader.section(data, "world", _WORLD)
    raw_furniture = world.pop("furniture", None)
    furniture = reader.records(raw_furniture, ("world", "furniture"), _FURNITURE, ("name", "kind"))
    for index, item in enumerate(raw_furniture if isinstance(raw_furniture, list) else []):
        # The one value the conversion decides by: it picks the place type.
        kind = item.get("kind") if isinstance(item, Mapping) else None
        if kind is not None and (not isinstance(kind, str) or kind not in _PLACE_TYPES):
            kinds = list(_PLACE_TYPES)
            reader.problems.append(
                Problem(
                    ("world", "furniture", index, "kind"),
                    f"expected one of: {', '.join(kinds)}, got {kind!r}"
                    + (did_you_mean(kind, kinds) if isinstance(kind, str) else ""),
                )
            )
    world["place_types"] = _PLACE_TYPES
    world["places"] = [
        {"name": item["name"], "type": item["kind"]}
        | {k: v for k, v in item.items() if k not in ("name", "kind")}
        for item in furniture
    ]
    out["world"] = world
    shelves = [item["name"] for item in furniture if item["kind"] == "shelf"]
    for key in ("robot", "camera"):
        if key in data:
            out[key] = data[key]

    durations = reader.section(data, "durations", _DURATION_KEYS)
    durations_s = dict(_V1_DURATIONS)
    for field, behaviors in _DURATIONS.items():
        if field in durations:
            durations_s |= dict.fromkeys(behaviors, durations[field])
    out["durations_s"] = durations_s
    limits = reader.section(data, "limits", tuple(_LIMITS))
    out["limits_s"] = _V1_LIMITS | {
        behavior: limits[field] for field, behavior in _LIMITS.items() if field in limits
    }
    simulation = {new: durations[old] for old, new in _SIMULATION.items() if old in durations}
    if simulation:
        out["simulation"] = simulation
    if "faults" in data:
        out["faults"] = data["faults"]

    out["objects"] = [
        {"name": b["name"], "type": "book", "marker_id": b["marker_id"], "at": b["place"]}
        for b in reader.records(data.get("books"), ("books",), _BOOK, _BOOK)
    ]
    knowledge = reader.section(data, "knowledge", _KNOWLEDGE)
    if "prior" in knowledge:
        knowledge["prior"] = [
            {"fact": f"on({p['book']}, {p['place']})"}
            | {k: v for k, v in p.items() if k in ("confidence", "age_s")}
            for p in reader.records(
                knowledge["prior"], ("knowledge", "prior"), _PRIOR, ("book", "place")
            )
        ]
    if knowledge:
        out["knowledge"] = knowledge
    movers = _movers(reader.section(data, "readers", _READERS), shelves, reader)
    if movers:
        out["movers"] = movers
    out["tasks"] = [
        f"on({t['book']}, {t['to']})"
        for t in reader.records(data.get("tasks"), ("tasks",), _TASK, _TASK)
    ]
    # Version 1 searched every shelf when search_order was empty, then the tables; version 2
    # searches every place that can hold the book, in file order.
    out["search_order"] = data.get("search_order") or shelves
    if "scheduling" in data:
        out["scheduling"] = data["scheduling"]
    return out


def _movers(readers: Mapping[str, Any], shelves: list[str], reader: _Reader) -> dict[str, Any]:
    movers: dict[str, Any] = {}
    if "events" in readers:
        movers["events"] = [
            {"t_s": e["t_s"], "object": e["book"], "from": e["from"], "to": e["to"]}
            for e in reader.records(readers["events"], ("readers", "events"), _EVENT, _EVENT)
        ]
    if readers.get("stochastic") is not None:
        stochastic = (
            reader.mapping(readers["stochastic"], ("readers", "stochastic"), _STOCHASTIC) or {}
        )
        # Version 1 readers put books on shelves only, unless told; version 2 movers put an
        # object on any place that can hold it, tables too.
        movers["stochastic"] = stochastic | {"places": stochastic.get("places") or shelves}
    if "spare_delivered" in readers:
        movers["spare_delivered"] = readers["spare_delivered"]
    return movers


def _render(problem: Problem, source: str, document: YamlDocument | None) -> str:
    line = document.line_of(problem.loc) if document is not None else None
    where = f"{source}:{line}" if line is not None else source
    return f"{where}: {format_loc(problem.loc)}: {problem.message}"


def _render_all(problems: list[Problem], source: str, document: YamlDocument | None) -> list[str]:
    """One line per problem, in file order when the lines are known."""

    def line(problem: Problem) -> int:
        found = document.line_of(problem.loc) if document is not None else None
        return found or 0

    return [_render(p, source, document) for p in sorted(problems, key=line)]
