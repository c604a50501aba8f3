"""A knowledge agent host that survives a restart.

After every call it appends the knowledge base's new journal entries and its reply to SQLite in
one transaction, before the reply leaves. A restarted host replays the journal, subscribes again
and answers a repeated call with the saved reply, so the run goes on as if nothing happened.
"""

from __future__ import annotations

import struct
from collections.abc import Callable

from activeobs.agents.knowledge import KnowledgeAgent
from activeobs.knowledge.base import KnowledgeBase
from activeobs.knowledge.decay import DecayModel
from activeobs.knowledge.store import KnowledgeStore
from activeobs.runtime.remote import AgentHost, HostRequest

_LAST_CALL = "last_call"
_LAST_REPLY = "last_reply"
_LAST_TIME = "last_time"
_LAST_TICK = "last_tick"  # stale beliefs up to this time were already reported


class DurableKnowledgeHost(AgentHost):
    def __init__(self, agent: KnowledgeAgent, store: KnowledgeStore) -> None:
        super().__init__(agent)
        self._knowledge = agent
        self._store = store
        self.resumed = False

    @classmethod
    def open(
        cls,
        make_agent: Callable[[KnowledgeBase | None], KnowledgeAgent],
        store: KnowledgeStore,
        decay: DecayModel,
    ) -> DurableKnowledgeHost:
        """A fresh host, or the previous one's successor if the store holds a journal."""
        kb = store.load(decay)
        host = cls(make_agent(kb), store)
        call = store.meta(_LAST_CALL)
        reply = store.meta(_LAST_REPLY)
        when = store.meta(_LAST_TIME)
        if kb is not None and call is not None and reply is not None and when is not None:
            host.resume(struct.unpack("<q", call)[0], reply, struct.unpack("<d", when)[0])
            host.resumed = True
            tick = store.meta(_LAST_TICK)
            if tick is not None:
                # The journal does not say which stale beliefs were reported: those due by the
                # last tick were, so the successor must not report them again.
                host._knowledge.kb.due_crossings(
                    struct.unpack("<d", tick)[0], host._knowledge.threshold
                )
        return host

    def checkpoint(self, request: HostRequest, reply: bytes) -> None:
        meta = {
            _LAST_CALL: struct.pack("<q", request.call_id),
            _LAST_REPLY: reply,
            _LAST_TIME: struct.pack("<d", self._clock.now_s()),
        }
        if request.kind == "tick":
            meta[_LAST_TICK] = struct.pack("<d", request.t_s)
        self._store.save(self._knowledge.kb, meta)
