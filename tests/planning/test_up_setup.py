"""unified-planning's engine layer is imported without ConfigSpace, which stays usable."""

from __future__ import annotations

import json
import subprocess
import sys

PROBE = """
import json, sys
from activeobs.scenario import load_scenario
load_scenario("library")
loaded = {m: m in sys.modules for m in ("unified_planning.engines", "ConfigSpace", "scipy.stats")}
from unified_planning.engines.engine import Engine
space = Engine.get_configuration_space()
import ConfigSpace
print(json.dumps({
    "loaded": loaded,
    "space": type(space).__module__ + "." + type(space).__name__,
    "real": isinstance(space, ConfigSpace.ConfigurationSpace),
    "module_file": getattr(ConfigSpace, "__file__", None) is not None,
}))
"""


def test_parsing_a_domain_defers_configspace_and_it_still_works_when_asked_for() -> None:
    # A fresh interpreter: this one may have imported ConfigSpace already.
    done = subprocess.run(
        [sys.executable, "-c", PROBE], capture_output=True, text=True, check=True, timeout=120
    )
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["loaded"] == {
        "unified_planning.engines": True,
        "ConfigSpace": False,
        "scipy.stats": False,
    }
    assert report["real"] and report["space"].startswith("ConfigSpace.")
    assert report["module_file"]  # the package itself, not the stand-in
