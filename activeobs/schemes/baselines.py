"""The baselines of the paper's evaluation, and the oracle lower bound.

- reactive (the ROSPlan style): plan and dispatch; observe only when a task behavior fails or its
  precondition is missing at dispatch, then search in the scenario's order and replan.
- accompanying (the AutoRobot style): verify each behavior's preconditions right before it runs
  (at the object's place, before picking it up); on inconsistency, search in the same order.
- oracle: starts knowing every object's true place; never needs to observe. The lower bound.
"""

from __future__ import annotations

from activeobs.schemes.base import ObservationScheme, PreconditionGate


class ReactiveScheme(ObservationScheme):
    name = "reactive"
    decides_offline = False
    searches_after_refuted_verify = True
    verifies_on_decay = False
    opportunistic = False
    uses_negative_knowledge = False
    gate = PreconditionGate.MISSING


class AccompanyingScheme(ObservationScheme):
    name = "accompanying"
    decides_offline = False
    searches_after_refuted_verify = True
    verifies_on_decay = False
    opportunistic = False
    uses_negative_knowledge = False
    gate = PreconditionGate.VERIFY


class OracleScheme(ObservationScheme):
    name = "oracle"
    decides_offline = False
    verifies_on_decay = False
    opportunistic = False
    reads_ground_truth = True
    replans_while_object_missing = True
    gate = PreconditionGate.MISSING
