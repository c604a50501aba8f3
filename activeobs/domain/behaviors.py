"""Behavior specifications and instances.

A task behavior alpha = <mu preconditions, xi effects> with a maximum execution time.
An observation behavior beta = <rho trigger, sigma target, tau result>.
"""

from __future__ import annotations

from enum import StrEnum

import msgspec

from activeobs.domain.facts import Fact


class ObservationKind(StrEnum):
    SEARCH = "search"  # pi_s: the precondition is missing; look wherever it can be
    VERIFY = "verify"  # pi_o: the precondition is known but stale; look where it points


class TaskStep(msgspec.Struct, frozen=True):
    """One task behavior of a planned sequence.

    `preconditions` lists the observable facts the behavior needs (for picking an object up:
    at(object, place)). A precondition whose place is unknown has `None` in `place` and
    `missing` names the object: the plan could only be completed up to that fact, so pi_s must
    find it first.
    """

    step_id: str
    behavior: str  # a task behavior name of the domain
    args: tuple[str, ...]
    preconditions: tuple[Fact, ...] = ()
    missing: tuple[str, ...] = ()  # objects whose location the step needs and nobody knows
    estimate_s: float = 0.0
    max_duration_s: float | None = None
    target_place: str | None = None  # where the robot must be (navigation goal, pick-up place)


class ObservationGoal(msgspec.Struct, frozen=True):
    """An observation behavior decided by the observation decision agent.

    verify: `target` is the fact to check, `places` is where it points (one place).
    search: `target` has the sought object and `places` are the candidates, in order; the
    places of `fallback` come after all of them.
    """

    obs_id: str
    kind: ObservationKind
    target: Fact
    places: tuple[str, ...]
    for_step: str | None = None  # the task step whose precondition this serves
    blocking: bool = False  # the next task behavior cannot start until this is done
    reason: str = ""
    # search: skip places where a recent observation says the object is not. A repeated
    # search does not, since a noisy camera may have missed it there.
    trust_negatives: bool = True
    # search: where to look once every place of `places` is covered (less likely places).
    fallback: tuple[str, ...] = ()
