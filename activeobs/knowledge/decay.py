"""How the confidence in an observed fact decays with its age.

Objects are moved and people walk, so what the robot saw is less and less likely to still
hold. A decay model maps (initial confidence, age) to a confidence, per predicate. It is
pluggable: anything with these two methods works, as long as confidence stays in [0, 1], never
increases with age and equals the initial confidence at age 0 (negative ages count as 0).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol


class DecayModel(Protocol):
    def confidence(self, initial: float, age_s: float, predicate: str) -> float:
        """Confidence at `age_s` of a fact of `predicate` observed with `initial` confidence."""
        ...

    def age_at_threshold(self, initial: float, threshold: float, predicate: str) -> float | None:
        """The age from which confidence is below `threshold`: 0.0 if it already is at age 0,
        None if it never gets there."""
        ...


def _check_unit(name: str, value: float) -> None:
    if not 0.0 <= value <= 1.0:  # also rejects NaN
        raise ValueError(f"{name} must be in [0, 1], got {value}")


class ExponentialDecay:
    """confidence = initial * 2 ** (-age / half_life), with a half-life per predicate.

    An infinite half-life is a fact that never goes stale: the robot's own state, which it
    knows rather than observes.
    """

    def __init__(self, half_life_s: Mapping[str, float], default_half_life_s: float) -> None:
        for predicate, value in {**half_life_s, "(default)": default_half_life_s}.items():
            if not (value > 0.0):  # also rejects NaN; math.inf is "never"
                raise ValueError(f"half-life of {predicate} must be positive, got {value}")
        self._half_life_s = dict(half_life_s)
        self.default_half_life_s = default_half_life_s

    def half_life_s(self, predicate: str) -> float:
        return self._half_life_s.get(predicate, self.default_half_life_s)

    def confidence(self, initial: float, age_s: float, predicate: str) -> float:
        _check_unit("initial", initial)
        half_life_s = self.half_life_s(predicate)
        if age_s <= 0.0 or half_life_s == math.inf:
            return initial
        return initial * math.exp2(-age_s / half_life_s)

    def age_at_threshold(self, initial: float, threshold: float, predicate: str) -> float | None:
        _check_unit("initial", initial)
        if self.half_life_s(predicate) == math.inf:
            return 0.0 if initial < threshold else None  # never drops: below now, or never
        if initial <= threshold:
            # At threshold exactly, any age > 0 is below it: the crossing is now.
            return 0.0 if threshold > 0.0 else None
        half_life_s = self.half_life_s(predicate)
        if threshold <= 0.0 or half_life_s == math.inf:
            return None  # an exponential never reaches 0; a fact that never decays, never
        return half_life_s * math.log2(initial / threshold)


class NoDecay:
    """Confidence never changes: for facts that do not go stale (or to switch decay off)."""

    def confidence(self, initial: float, age_s: float, predicate: str) -> float:
        _check_unit("initial", initial)
        return initial

    def age_at_threshold(self, initial: float, threshold: float, predicate: str) -> float | None:
        _check_unit("initial", initial)
        return 0.0 if initial < threshold else None
