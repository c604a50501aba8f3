"""What a process imports: zenoh only where used; an agent's process only its agent's needs."""

from __future__ import annotations

import json
import subprocess
import sys

import msgspec
import pytest

from activeobs.distributed.spec import LaunchSpec
from activeobs.scenario.schema import Scenario


def test_nothing_outside_the_transport_imports_zenoh() -> None:
    code = (
        "import sys\n"
        "import activeobs.cli.main, activeobs.experiments.run, activeobs.distributed.launcher\n"
        "import activeobs.distributed.agent_process, activeobs.runtime.remote\n"
        "print('zenoh' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# Builds one agent's host as its process does; says which watched modules it imported and of
# which watched classes objects now exist (what it built).
_PROBE = """
import gc, json, sys
import msgspec
from activeobs.distributed.agent_process import make_host
from activeobs.distributed.spec import LaunchSpec
spec = msgspec.json.decode(open(sys.argv[1], "rb").read(), type=LaunchSpec)
host = make_host(spec, sys.argv[2])
modules = [m for m in sys.argv[3].split(",") if m in sys.modules]
kinds = []
for name in sys.argv[4].split(","):
    module, _, kind = name.rpartition(".")
    if module in sys.modules:
        cls = getattr(sys.modules[module], kind)
        if any(isinstance(o, cls) for o in gc.get_objects()):
            kinds.append(kind)
print(json.dumps({"modules": modules, "built": kinds}))
"""
PLANNING = ("unified_planning", "activeobs.domains.pddl", "activeobs.planning.engines")
MAP = ("activeobs.world.paths", "activeobs.agents.map_services")
SIMULATOR, DOMAIN, PLANNER = "WorldSim", "PddlDomain", "TaskPlanner"
MAP_SERVICES, PATHS, FLOOR_PLAN = "FloorPlanServices", "PathPlanner", "FloorPlan"
CLASSES = (
    "activeobs.sim.world_sim.WorldSim",
    "activeobs.domains.pddl.PddlDomain",
    "activeobs.planning.engines.TaskPlanner",
    "activeobs.agents.map_services.FloorPlanServices",
    "activeobs.world.paths.PathPlanner",
    "activeobs.world.floorplan.FloorPlan",
)
# One agent of each kind (a fresh interpreter each: about a second of CPU apiece).
NO_MAP = ("knowledge", "observation_decision")
NAVIGATION = ("task_exec.goto_shelf",)
AT_PLACES = ("task_exec.fetch",)  # acts at a place: where places are, not the paths there
MAPPED = ("scheduler", "observation_exec.search")
EVERY = (*NO_MAP, *NAVIGATION, *AT_PLACES, *MAPPED, "task_decision")


@pytest.fixture(scope="module")
def probed(
    library_scenario: Scenario, tmp_path_factory: pytest.TempPathFactory
) -> dict[str, dict[str, list[str]]]:
    """For each agent, what building its host in a fresh process imported and built."""
    folder = tmp_path_factory.mktemp("imports")
    spec = LaunchSpec(
        library_scenario.model_dump_json(by_alias=True),
        "active",
        library_scenario.seed,
        store_dir=str(folder / "store"),
        run_id="imports",
    )
    spec_path = folder / "spec.json"
    spec_path.write_bytes(msgspec.json.encode(spec))
    args = [str(spec_path), ",".join((*PLANNING, *MAP)), ",".join(CLASSES)]
    probes = {  # in parallel: one interpreter each
        name: subprocess.Popen(
            [sys.executable, "-c", _PROBE, args[0], name, *args[1:]],
            stdout=subprocess.PIPE,
            text=True,
        )
        for name in EVERY
    }
    found = {}
    for name, probe in probes.items():
        out, _ = probe.communicate(timeout=120)
        assert probe.returncode == 0, name
        found[name] = json.loads(out)
    return found


def test_an_agent_process_builds_its_agent_and_nothing_else(
    probed: dict[str, dict[str, list[str]]],
) -> None:
    for name in EVERY:
        assert SIMULATOR not in probed[name]["built"], name
    for name in NO_MAP:  # the domain (observables, search places), no map and no planner
        assert set(probed[name]["built"]) <= {DOMAIN}, name
    for name in AT_PLACES:
        assert set(probed[name]["built"]) == {DOMAIN, FLOOR_PLAN}, name
    for name in MAPPED:
        assert {MAP_SERVICES, PATHS} <= set(probed[name]["built"]), name  # the probe sees
        assert PLANNER not in probed[name]["built"], name  # the domain, for its navigations
    assert {DOMAIN, PLANNER, MAP_SERVICES} <= set(probed["task_decision"]["built"])


def test_an_agent_process_imports_only_what_its_agent_needs(
    probed: dict[str, dict[str, list[str]]],
) -> None:
    # Every agent reads the domain (unified_planning parses its PDDL); only task_decision
    # plans, and only the agents that drive or look build the map.
    planner = {"activeobs.planning.engines"}
    for name in (*NO_MAP, *NAVIGATION, *AT_PLACES):
        assert not set(probed[name]["modules"]) & (planner | set(MAP)), name
    for name in (*NO_MAP, *NAVIGATION):
        assert set(probed[name]["built"]) <= {DOMAIN}, name
    for name in MAPPED:
        assert not set(probed[name]["modules"]) & planner, name
    assert planner <= set(probed["task_decision"]["modules"])
