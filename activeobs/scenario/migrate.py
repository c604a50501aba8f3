"""Version 1 scenario files (the library-only format) to version 2.

Version 1 knew books, shelves and tables; version 2 knows the library domain's objects, places
and facts. The conversion is mechanical: furniture becomes places of type shelf or table, books
objects of type book, prior facts and tasks the facts on(book, place), readers movers, and the
named durations and limits those of the library's behaviors. `activeobs migrate OLD NEW` writes
the result; the loader refuses version 1 and says so.
"""

from __future__ import annotations

from typing import Any

from activeobs.core.errors import ScenarioError

# v1 durations field -> the library behaviors whose nominal duration it was.
_DURATIONS = {"scan_s": ("search", "verify"), "fetch_s": ("fetch",), "place_s": ("place",)}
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
# Version 1's defaults, which version 2 has no defaults for (they are the domain's).
_V1_DURATIONS = {"search": 8.0, "verify": 8.0, "fetch": 25.0, "place": 12.0}
_V1_LIMITS: dict[str, float | None] = {
    "goto_shelf": 70.0,
    "goto_table": 70.0,
    "fetch": 60.0,
    "place": 30.0,
    "verify": 15.0,
    "search": None,
}


def migrate_v1(data: dict[str, Any], source: str = "<scenario>") -> dict[str, Any]:
    """A version 2 scenario mapping for a version 1 one."""
    if data.get("schema_version", 1) != 1:
        raise ScenarioError(source, [f"{source}: not a version 1 scenario"])
    out: dict[str, Any] = {"schema_version": 2}
    for key in ("name", "description", "seed"):
        if key in data:
            out[key] = data[key]
    out["domain"] = "library"
    out["simulator"] = "world"
    world = dict(data.get("world", {}))
    places = []
    for item in world.pop("furniture", []):
        place = {k: v for k, v in item.items() if k != "kind"}
        place = {"name": place.pop("name"), "type": item.get("kind"), **place}
        places.append(place)
    world["place_types"] = _PLACE_TYPES
    world["places"] = places
    out["world"] = world
    for key in ("robot", "camera"):
        if key in data:
            out[key] = data[key]
    durations = dict(data.get("durations", {}))
    durations_s = dict(_V1_DURATIONS)
    for field, behaviors in _DURATIONS.items():
        if field in durations:
            for behavior in behaviors:
                durations_s[behavior] = durations[field]
    out["durations_s"] = durations_s
    limits_s = dict(_V1_LIMITS)
    for field, behavior in _LIMITS.items():
        if field in data.get("limits", {}):
            limits_s[behavior] = data["limits"][field]
    out["limits_s"] = limits_s
    simulation: dict[str, Any] = {}
    if "jitter_fraction" in durations:
        simulation["jitter_fraction"] = durations["jitter_fraction"]
    if "fetch_failed_s" in durations:
        simulation["absent_attempt_s"] = durations["fetch_failed_s"]
    if simulation:
        out["simulation"] = simulation
    if "faults" in data:
        out["faults"] = data["faults"]
    out["objects"] = [
        {"name": b["name"], "type": "book", "marker_id": b["marker_id"], "at": b["place"]}
        for b in data.get("books", [])
    ]
    knowledge = dict(data.get("knowledge", {}))
    knowledge["prior"] = [
        {
            "fact": f"on({p['book']}, {p['place']})",
            **{k: v for k, v in p.items() if k in ("confidence", "age_s")},
        }
        for p in knowledge.get("prior", [])
    ]
    out["knowledge"] = knowledge
    readers = dict(data.get("readers", {}))
    movers: dict[str, Any] = {}
    if "events" in readers:
        movers["events"] = [
            {"t_s": e["t_s"], "object": e["book"], "from": e["from"], "to": e["to"]}
            for e in readers["events"]
        ]
    if "stochastic" in readers:
        movers["stochastic"] = readers["stochastic"]
    if "spare_delivered" in readers:
        movers["spare_delivered"] = readers["spare_delivered"]
    if movers:
        out["movers"] = movers
    out["tasks"] = [f"on({t['book']}, {t['to']})" for t in data.get("tasks", [])]
    for key in ("search_order", "scheduling"):
        if key in data:
            out[key] = data[key]
    return out
