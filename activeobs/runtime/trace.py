"""The run trace: every message, every behavior event and every decision, as JSON lines.

One line per message: {"t": virtual seconds, "topic": ..., "from": ..., "msg": {...}}. A trace
is enough to retell a run; `timeline` turns one into text a person can read.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import msgspec

from activeobs.runtime.messages import Envelope

_ENCODER = msgspec.json.Encoder(order="deterministic")


class TraceRecorder:
    """Collects trace lines in memory; the caller writes them where it wants."""

    def __init__(self, *, include_feedback: bool = True) -> None:
        self._lines: list[bytes] = []
        self._include_feedback = include_feedback

    def __call__(self, envelope: Envelope) -> None:
        if not self._include_feedback and envelope.topic == "robot/feedback":
            return
        record = {
            "t": round(envelope.t_s, 6),
            "seq": envelope.seq,
            "topic": envelope.topic,
            "from": envelope.sender,
            "msg": envelope.payload,
        }
        self._lines.append(_ENCODER.encode(record))

    def __len__(self) -> int:
        return len(self._lines)

    def to_bytes(self) -> bytes:
        return b"".join(line + b"\n" for line in self._lines)

    def records(self) -> list[dict[str, Any]]:
        return [json.loads(line) for line in self._lines]


def read_trace(path: Path) -> Iterator[dict[str, Any]]:
    with path.open("rb") as handle:
        for number, line in enumerate(handle, start=1):
            if not line.strip():
                continue
            try:
                yield json.loads(line)
            except json.JSONDecodeError as exc:
                raise ValueError(f"{path}:{number}: not a JSON trace line ({exc.msg})") from None


def timeline(records: Iterable[dict[str, Any]], *, decisions: bool = True) -> list[str]:
    """Behavior starts, suspends, resumes, ends and failures, and decisions with reasons."""
    lines: list[str] = []
    for rec in records:
        msg = rec["msg"]
        kind = msg.get("type")
        t = f"{rec['t']:8.1f} s"
        if kind == "behavior_event":
            label = f"{msg['name']}({', '.join(msg['args'])})"
            reason = f"  - {msg['reason']}" if msg.get("reason") else ""
            marker = "TASK" if msg["category"] == "task" else "OBS "
            lines.append(f"{t}  {marker} {msg['event']:<8} {label}{reason}")
        elif kind == "decision" and decisions:
            lines.append(f"{t}  DECIDE  [{msg['agent']}] {msg['what']}  - {msg['reason']}")
        elif kind == "run_finished":
            verdict = "succeeded" if msg["success"] else "FAILED"
            lines.append(f"{t}  RUN {verdict}: {msg['reason']}")
    return lines
