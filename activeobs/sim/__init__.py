"""The deterministic library simulator (virtual time) and the simulator registry."""

from activeobs.sim.backend import SimBackend
from activeobs.sim.ground_truth import GroundTruth
from activeobs.sim.library_sim import LibrarySim
from activeobs.sim.registry import make, register

__all__ = ["GroundTruth", "LibrarySim", "SimBackend", "make", "register"]
