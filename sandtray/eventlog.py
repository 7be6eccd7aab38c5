"""The event log: the session's single source of truth, one JSON object per line.

Metrics, plots, replay and resume read this file and nothing else. Each line is written and flushed as
it happens, so a crash loses at most what the operating system had not yet written; ``fsync_every_s``
bounds that further for sessions with real people.
"""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

SCHEMA_VERSION = 1

Listener = Callable[[dict[str, Any]], None]


class EventLog:
    """Append-only, ordered, numbered events; optionally mirrored to ``path`` as JSON Lines."""

    def __init__(
        self,
        path: Path | None = None,
        *,
        fsync_every_s: float | None = None,
        keep: int | None = None,
        start_seq: int = 0,
    ) -> None:
        """``start_seq`` numbers on from an existing log (a resumed session appends to its file)."""
        self.path = path
        self._file = path.open("a", encoding="utf-8") if path is not None else None
        self._listeners: list[Listener] = []
        self._events: list[dict[str, Any]] = []
        self._keep = keep
        self._seq = start_seq
        self._lock = threading.Lock()
        self._fsync_every_s = fsync_every_s
        self._last_sync = 0.0

    @property
    def seq(self) -> int:
        """Number of events written so far (the next event's ``seq``)."""
        return self._seq

    def subscribe(self, listener: Listener) -> None:
        self._listeners.append(listener)

    def unsubscribe(self, listener: Listener) -> None:
        if listener in self._listeners:
            self._listeners.remove(listener)

    def append(self, type_: str, **fields: Any) -> dict[str, Any]:
        with self._lock:
            event = {"v": SCHEMA_VERSION, "seq": self._seq, "type": type_, **fields}
            self._seq += 1
            if self._file is not None:
                self._file.write(json.dumps(event, separators=(",", ":"), allow_nan=False) + "\n")
                self._file.flush()
                if self._fsync_every_s is not None:
                    now = time.monotonic()
                    if now - self._last_sync >= self._fsync_every_s:
                        os.fsync(self._file.fileno())
                        self._last_sync = now
            self._events.append(event)
            if self._keep is not None and len(self._events) > self._keep:
                del self._events[: len(self._events) - self._keep]
        for listener in list(self._listeners):
            listener(event)
        return event

    @property
    def events(self) -> list[dict[str, Any]]:
        return self._events

    def close(self) -> None:
        if self._file is not None:
            self._file.flush()
            os.fsync(self._file.fileno())
            self._file.close()
            self._file = None


def read_events(path: Path) -> Iterator[dict[str, Any]]:
    """The events of a log file, checking the schema version of each line."""
    with path.open(encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                event = json.loads(line)
            except json.JSONDecodeError as e:
                raise ValueError(f"{path}:{n}: not a JSON line ({e.msg})") from None
            if event.get("v") != SCHEMA_VERSION:
                raise ValueError(
                    f"{path}:{n}: schema version {event.get('v')!r}, expected {SCHEMA_VERSION}"
                )
            yield event
