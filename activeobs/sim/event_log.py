"""The simulator's append-only event log, serialised byte-for-byte reproducibly."""

from __future__ import annotations

import json
import math
from typing import Any

LogRecord = dict[str, Any]

FLOAT_DIGITS = 6


def _normalise(value: Any) -> Any:
    """Round floats to FLOAT_DIGITS (and -0.0 to 0.0) so the text does not depend on noise."""
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"cannot log a non-finite number: {value}")
        return round(value, FLOAT_DIGITS) + 0.0
    if isinstance(value, dict):
        return {str(k): _normalise(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_normalise(v) for v in value]
    return value


class EventLog:
    def __init__(self) -> None:
        self._records: list[LogRecord] = []

    def append(self, event: str, t_s: float, **fields: Any) -> None:
        self._records.append({"event": event, "t_s": t_s, **fields})

    def add(self, record: LogRecord) -> None:
        """Append a record that already carries its `event` and `t_s`."""
        if "event" not in record or "t_s" not in record:
            raise ValueError(f"a log record needs 'event' and 't_s': {record}")
        self._records.append(dict(record))

    def records(self) -> list[LogRecord]:
        """A copy of every record, in the order they happened."""
        return [dict(r) for r in self._records]

    def __len__(self) -> int:
        return len(self._records)

    def to_jsonl(self) -> str:
        """One JSON object a line: sorted keys, compact separators, floats rounded."""
        lines = (
            json.dumps(_normalise(r), sort_keys=True, separators=(",", ":"), allow_nan=False)
            for r in self._records
        )
        return "".join(line + "\n" for line in lines)
