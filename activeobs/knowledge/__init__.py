"""Knowledge with decaying confidence: beliefs, negative knowledge, staleness, a journal."""

from activeobs.knowledge.base import (
    Belief,
    ChangeKind,
    KnowledgeBase,
    KnowledgeChange,
    Source,
)
from activeobs.knowledge.decay import DecayModel, ExponentialDecay, NoDecay

__all__ = [
    "Belief",
    "ChangeKind",
    "DecayModel",
    "ExponentialDecay",
    "KnowledgeBase",
    "KnowledgeChange",
    "NoDecay",
    "Source",
]
