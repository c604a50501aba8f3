"""What the architecture tests look at: the repository, and the packages of the core (every
package but the concrete domains, the scenarios and the edges: CLI, experiments, viz)."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CORE_PACKAGES = (
    "agents",
    "knowledge",
    "schemes",
    "runtime",
    "domain",
    "planning",
    "sim",
    "world",
    "robot",
    "core",
    "transport",
    "distributed",
)
