"""The run trace: every message, every behavior event and every decision, as JSON lines.

One line per message: {"t": virtual seconds, "seq": ..., "topic": ..., "from": ..., "msg": {...}},
and a closing record last: topic `trace/end`, msg {"type": "trace_end", "records": N,
"outcome": ..., "end_s": ...}, N the number of lines before it. A trace without its closing
record, or whose count disagrees, is incomplete: the run was cut short or the file was cut.
A trace is enough to retell a run; `timeline` turns one into text a person can read.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from activeobs.runtime.messages import Envelope, Payload

_ENCODER = msgspec.json.Encoder(order="deterministic")

TRACE_END_TOPIC = "trace/end"
TRACE_END_SENDER = "trace"
# A trace line deeper than this is not one the recorder wrote (the deepest has about 8 levels).
MAX_DEPTH = 64


class TraceEnd(msgspec.Struct, frozen=True, tag="trace_end"):
    """The closing record's message: how many records came before it, and how the run ended."""

    records: int
    outcome: str
    end_s: float


class TraceRecord(msgspec.Struct, frozen=True):
    """One line of a trace, as written: the schema `activeobs trace` checks each line against."""

    t: float
    seq: int
    topic: str
    sender: str = msgspec.field(name="from")
    msg: Payload | TraceEnd


_RECORD_DECODER = msgspec.json.Decoder(TraceRecord)


class TraceError(ValueError):
    """A file that is not a run trace: the message names the file and the line."""


class TraceRecorder:
    """Collects trace lines in memory; the caller writes them where it wants. `close` adds the
    closing record; `to_bytes` gives the lines, closed or not."""

    def __init__(self, *, include_feedback: bool = True) -> None:
        self._lines: list[bytes] = []
        self._include_feedback = include_feedback
        self._end: bytes | None = None
        self._last_seq = -1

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
        self._last_seq = envelope.seq

    def close(self, end_s: float, outcome: str) -> None:
        """Add the closing record: the run ended at `end_s` with `outcome`."""
        end = TraceEnd(len(self._lines), str(outcome), round(end_s, 6))
        record = {
            "t": round(end_s, 6),
            "seq": self._last_seq + 1,
            "topic": TRACE_END_TOPIC,
            "from": TRACE_END_SENDER,
            "msg": end,
        }
        self._end = _ENCODER.encode(record)

    def __len__(self) -> int:
        return len(self._lines)

    def to_bytes(self) -> bytes:
        lines = self._lines if self._end is None else [*self._lines, self._end]
        return b"".join(line + b"\n" for line in lines)

    def records(self, types: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """The message records, without the closing record; with `types`, only (at least)
        those whose message has one of these type tags: the caller checks `msg["type"]`."""
        lines = self._lines
        if types is not None:
            # A tag inside a string value has its quotes escaped, so this keeps every record
            # of those types, and a few more at most (a nested message of that type).
            tags = re.compile(b"|".join(re.escape(b'"type":' + _ENCODER.encode(t)) for t in types))
            lines = [line for line in lines if tags.search(line)]
        # One decode of our own lines as a JSON array, faster than one per line.
        decoded: list[dict[str, Any]] = msgspec.json.decode(b"[" + b",".join(lines) + b"]")
        return decoded


@dataclass(frozen=True)
class Trace:
    """A trace file read and checked line by line: its message records (as dicts) and its
    closing record, if it has one."""

    path: Path
    records: list[dict[str, Any]]
    end: TraceEnd | None

    @property
    def complete(self) -> bool:
        return self.end is not None and self.end.records == len(self.records)

    def incomplete_reason(self) -> str | None:
        """Why the trace is not whole (one line naming the file), or None when it is."""
        if self.end is None:
            return (
                f"{self.path}: incomplete trace: {len(self.records)} record(s) and no closing "
                "record (the run was cut short, or the file was cut)"
            )
        if self.end.records != len(self.records):
            return (
                f"{self.path}: incomplete trace: the closing record counts {self.end.records} "
                f"record(s), the file holds {len(self.records)}"
            )
        return None


def _depth(value: object, limit: int) -> int:
    """The nesting depth of `value`, counted up to `limit` + 1."""
    if limit < 0:
        return 1
    if isinstance(value, dict):
        return 1 + max((_depth(v, limit - 1) for v in value.values()), default=0)
    if isinstance(value, list):
        return 1 + max((_depth(v, limit - 1) for v in value), default=0)
    return 0


def _kind(value: object) -> str:
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    return "a number"


def _check_line(line: bytes, where: str) -> dict[str, Any]:
    """The record on one line, as a dict; TraceError for a line that is not a trace record."""
    try:
        value: object = json.loads(line)
    except RecursionError:
        raise TraceError(f"{where}: not a trace record: nested too deeply") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        reason = exc.msg if isinstance(exc, json.JSONDecodeError) else "not UTF-8"
        raise TraceError(f"{where}: not a JSON trace line ({reason})") from None
    if not isinstance(value, dict):
        raise TraceError(
            f"{where}: not a trace record: expected an object with t, seq, topic, from and "
            f"msg, got {_kind(value)}"
        )
    if _depth(value, MAX_DEPTH) > MAX_DEPTH:
        raise TraceError(f"{where}: not a trace record: nested deeper than {MAX_DEPTH} levels")
    try:
        record = _RECORD_DECODER.decode(line)
    except msgspec.ValidationError as exc:
        raise TraceError(f"{where}: not a trace record: {exc}") from None
    except msgspec.DecodeError as exc:  # what json read, msgspec may not (NaN, huge numbers)
        raise TraceError(f"{where}: not a trace record: {exc}") from None
    if not math.isfinite(record.t):
        raise TraceError(f"{where}: not a trace record: t is not a finite number")
    return value


def load_trace(path: Path) -> Trace:
    """Read and check a trace file: every line must be a trace record (TraceError names the
    first that is not, with its line number), and a closing record may only come last."""
    try:
        data = path.read_bytes()
    except IsADirectoryError:
        raise TraceError(f"{path}: a folder, not a trace file") from None
    except OSError as exc:
        raise TraceError(f"{path}: cannot read: {exc.strerror}") from None
    records: list[dict[str, Any]] = []
    end: TraceEnd | None = None
    for number, line in enumerate(data.splitlines(), start=1):
        if not line.strip():
            continue
        where = f"{path}:{number}"
        if end is not None:
            raise TraceError(f"{where}: a record after the closing record")
        value = _check_line(line, where)
        msg = value["msg"]
        if msg.get("type") == "trace_end":
            end = msgspec.convert(msg, TraceEnd)
            continue
        records.append(value)
    if not records and end is None:
        raise TraceError(f"{path}: empty: not a run trace (no record)")
    return Trace(path, records, end)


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
