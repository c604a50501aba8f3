"""A durable journal of the knowledge base in SQLite (Python's built-in sqlite3).

The knowledge base is an append-only journal of changes, so persisting it means appending the
new entries. A restarted knowledge agent replays the journal and has every fact, with its
observation time and confidence, as before: no fact and no confidence history is lost.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import msgspec

from activeobs.knowledge.base import KnowledgeBase, KnowledgeChange
from activeobs.knowledge.decay import DecayModel

_SCHEMA = """
CREATE TABLE IF NOT EXISTS journal (seq INTEGER PRIMARY KEY, entry BLOB NOT NULL);
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value BLOB NOT NULL);
"""
_ENCODER = msgspec.msgpack.Encoder()
_DECODER = msgspec.msgpack.Decoder(KnowledgeChange)


class KnowledgeStore:
    def __init__(self, path: Path) -> None:
        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        # Calls reach a host on its transport's threads, one at a time (the host serializes them).
        self._db = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.executescript(_SCHEMA)
        row = self._db.execute("SELECT COUNT(*) FROM journal").fetchone()
        self._written = int(row[0])

    def load(self, decay: DecayModel) -> KnowledgeBase | None:
        """The base as last saved, or None for an empty store."""
        rows = self._db.execute("SELECT entry FROM journal ORDER BY seq").fetchall()
        if not rows:
            return None
        records = [msgspec.to_builtins(_DECODER.decode(r[0])) for r in rows]
        return KnowledgeBase.from_records(records, decay)

    def save(self, kb: KnowledgeBase, meta: dict[str, bytes] | None = None) -> None:
        """Append what the journal lacks, and `meta`, in one transaction."""
        new = kb.history_since(self._written)
        with self._db:
            self._db.execute("BEGIN")
            self._db.executemany(
                "INSERT INTO journal (seq, entry) VALUES (?, ?)",
                [(self._written + i, _ENCODER.encode(c)) for i, c in enumerate(new)],
            )
            for key, value in (meta or {}).items():
                self._db.execute(
                    "INSERT INTO meta (key, value) VALUES (?, ?) "
                    "ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                    (key, value),
                )
        self._written += len(new)

    def meta(self, key: str) -> bytes | None:
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return None if row is None else bytes(row[0])

    def close(self) -> None:
        self._db.close()
