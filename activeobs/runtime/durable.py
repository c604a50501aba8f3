"""Hosts that survive being killed: every call a host handled, journaled in SQLite.

A host appends each call (the request and the reply, as sent) in one SQLite transaction before
its reply leaves. Its successor opens the same journal and replays the calls, in order, through
a fresh agent: handlers are deterministic, so the agent ends in its predecessor's state (what
it publishes during the replay is discarded, and every replayed reply must equal the journaled
one, or the successor refuses to serve). It then answers a repeat of the last call with the
saved reply, and carries on. No agent needs code of its own for this.

One journal per agent and run: a journal written for another run (another `run_id`) is emptied
when opened. The connection uses SQLite's exclusive locking mode and holds the lock for as long
as the host lives, so a second live process for the same agent cannot take the journal over
(`JournalBusyError`); the operating system releases the lock when the holder dies, even by
SIGKILL. Commits are handed to the operating system but not synced to disk (`synchronous=OFF`,
WAL mode): a killed process loses nothing (about 10 us per call); an operating system crash may
lose or damage the journal, and the whole run with it.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from pathlib import Path

from activeobs.core.errors import ActiveObsError
from activeobs.runtime.agent import Agent
from activeobs.runtime.remote import AgentHost

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS calls (
    call_id INTEGER PRIMARY KEY, request BLOB NOT NULL, reply BLOB NOT NULL
);
"""


class JournalBusyError(ActiveObsError):
    """Another live process holds the journal: the agent is served already."""


class CallJournal:
    """The calls one agent's hosts handled in one run, in an SQLite file."""

    def __init__(self, path: Path, *, run_id: str, agent: str, busy_timeout_s: float = 5.0) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        # Calls reach a host on its transport's threads, one at a time (the server serializes).
        self._db = sqlite3.connect(
            path, timeout=busy_timeout_s, isolation_level=None, check_same_thread=False
        )
        try:
            # Exclusive mode first: then WAL keeps its index in memory, and the lock stays ours.
            self._db.execute("PRAGMA locking_mode=EXCLUSIVE")
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=OFF")  # safe against a killed process, not a crash
            self._db.execute("BEGIN EXCLUSIVE")  # take the lock now, not at the first write
            self._db.executescript(_SCHEMA)  # commits, keeping the lock (exclusive mode)
        except sqlite3.OperationalError as exc:
            self._db.close()
            if "locked" in str(exc):
                raise JournalBusyError(
                    f"{path}: the journal of agent {agent!r} is held by another process: is "
                    "that agent running already?"
                ) from None
            raise
        row = self._db.execute("SELECT value FROM meta WHERE key = 'run_id'").fetchone()
        if row is None or row[0] != run_id:
            with self._db:
                self._db.execute("BEGIN")
                self._db.execute("DELETE FROM calls")  # another run's calls
                self._db.executemany(
                    "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
                    [("run_id", run_id), ("agent", agent)],
                )
        self.agent = agent

    def __len__(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM calls").fetchone()[0])

    def calls(self) -> Iterator[tuple[int, bytes, bytes]]:
        """The journaled calls, in order: (call_id, request, reply)."""
        for call_id, request, reply in self._db.execute(
            "SELECT call_id, request, reply FROM calls ORDER BY call_id"
        ):
            yield int(call_id), bytes(request), bytes(reply)

    def append(self, call_id: int, request: bytes, reply: bytes) -> None:
        # One statement in autocommit mode: one transaction, written when this returns.
        self._db.execute(
            "INSERT INTO calls (call_id, request, reply) VALUES (?, ?, ?)",
            (call_id, request, reply),
        )

    def close(self) -> None:
        self._db.close()


def durable_host(agent: Agent, journal: CallJournal) -> AgentHost:
    """A host for `agent` that journals every call; if the journal holds calls already (its
    predecessor was killed), the host replays them first and carries on from there.
    Raises `ReplayError` if the agent does not come back to the same replies."""
    host = AgentHost(agent, journal)
    for call_id, request, reply in journal.calls():
        host.replay(call_id, request, reply)
    return host
