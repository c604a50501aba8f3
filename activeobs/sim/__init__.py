"""The deterministic world simulator (virtual time) and the simulator registry."""

from activeobs.sim.backend import SimBackend
from activeobs.sim.ground_truth import GroundTruth
from activeobs.sim.registry import make, register
from activeobs.sim.world_sim import WorldSim

__all__ = ["GroundTruth", "SimBackend", "WorldSim", "make", "register"]
