"""The active scheme of Xiao, Yang and Mao (2023): pi_s and pi_o, decided in two stages and
scheduled in the slack of task deadlines."""

from __future__ import annotations

from activeobs.schemes.base import ObservationScheme, PreconditionGate


class ActiveScheme(ObservationScheme):
    name = "active"
    decides_offline = True
    searches_after_refuted_verify = True
    verifies_on_decay = True
    opportunistic = True
    uses_negative_knowledge = True
    replans_while_object_missing = True
    gate = PreconditionGate.CONFIDENT
