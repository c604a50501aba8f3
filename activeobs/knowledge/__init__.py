"""Knowledge with decaying confidence: beliefs, negative knowledge, staleness, a journal."""

from activeobs.knowledge.base import (
    Belief,
    ChangeKind,
    KnowledgeBase,
    KnowledgeChange,
    Source,
)
from activeobs.knowledge.decay import DecayModel, ExponentialDecay, NoDecay
from activeobs.knowledge.prior import from_scenario_prior

__all__ = [
    "Belief",
    "ChangeKind",
    "DecayModel",
    "ExponentialDecay",
    "KnowledgeBase",
    "KnowledgeChange",
    "NoDecay",
    "Source",
    "from_scenario_prior",
]
