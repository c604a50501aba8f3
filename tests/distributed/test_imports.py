"""zenoh is an optional extra: only activeobs.transport imports it, and only when used."""

from __future__ import annotations

import subprocess
import sys


def test_nothing_outside_the_transport_imports_zenoh() -> None:
    code = (
        "import sys\n"
        "import activeobs.cli.main, activeobs.experiments.run, activeobs.distributed.launcher\n"
        "import activeobs.distributed.agent_process, activeobs.runtime.remote\n"
        "print('zenoh' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
