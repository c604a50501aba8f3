"""Observation schemes as plugins over the same agents: active, and later the baselines."""

from activeobs.schemes.base import ObservationScheme, PreconditionGate
from activeobs.schemes.registry import available_schemes, get_scheme, register_scheme

__all__ = [
    "ObservationScheme",
    "PreconditionGate",
    "available_schemes",
    "get_scheme",
    "register_scheme",
]
