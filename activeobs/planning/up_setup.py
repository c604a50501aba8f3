"""Import unified-planning's engine layer without its 0.6 s import of ConfigSpace.

Every unified-planning environment imports `unified_planning.engines`, whose `engine` module
imports `ConfigSpace.ConfigurationSpace` (and through it scipy.stats) only to type and build an
engine's configuration space for automatic tuning, which activeobs never asks for. Parsing a
domain would otherwise cost that import in every process, a third of the default experiment's
fixed cost.

`import_engines()` imports the engine layer with a stand-in `ConfigSpace` module in place for
the length of that import only: the stand-in's `ConfigurationSpace` builds a real one (importing
ConfigSpace then), and a later `import ConfigSpace` anywhere gets the real package.
"""

from __future__ import annotations

import sys
import types
from typing import Any

_MODULE = "ConfigSpace"


class DeferredConfigurationSpace:
    """Stands for `ConfigSpace.ConfigurationSpace` in unified-planning's engine module:
    calling it imports ConfigSpace and returns a real `ConfigurationSpace`."""

    def __new__(cls, *args: Any, **kwargs: Any) -> Any:
        from ConfigSpace import ConfigurationSpace

        return ConfigurationSpace(*args, **kwargs)


def import_engines() -> None:
    """Import `unified_planning.engines` (once per process), deferring ConfigSpace."""
    if "unified_planning.engines" in sys.modules:
        return
    if _MODULE in sys.modules:  # already paid for: nothing to defer
        import unified_planning.engines

        return
    stand_in = types.ModuleType(_MODULE)
    stand_in.ConfigurationSpace = DeferredConfigurationSpace  # type: ignore[attr-defined]
    sys.modules[_MODULE] = stand_in
    try:
        import unified_planning.engines  # noqa: F401
    finally:
        if sys.modules.get(_MODULE) is stand_in:
            del sys.modules[_MODULE]
