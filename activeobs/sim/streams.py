"""Seeded random streams of one simulation run.

One seed gives independent streams, one per source of randomness, so that (for example) a scheme
that scans more often does not change what the movers do under the same seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy as np

T = TypeVar("T")


@dataclass(frozen=True)
class RandomStreams:
    movers: np.random.Generator
    sensing: np.random.Generator
    durations: np.random.Generator
    faults: np.random.Generator

    @classmethod
    def from_seed(cls, seed: int) -> RandomStreams:
        # Spawned children depend only on their index: adding a stream keeps the others.
        movers, sensing, durations, faults = np.random.SeedSequence(seed).spawn(4)
        return cls(
            np.random.default_rng(movers),
            np.random.default_rng(sensing),
            np.random.default_rng(durations),
            np.random.default_rng(faults),
        )


def pick(items: Sequence[T], u: float) -> T:
    """The item a uniform draw `u` in [0, 1) selects. Always one draw, unlike `integers`."""
    return items[min(int(u * len(items)), len(items) - 1)]
