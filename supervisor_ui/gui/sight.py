"""The page shows it: a round trip that tells the server a browser has drawn what was sent before.

viser handles a page's messages in order, so when the page answers a read of its local storage it
has handled every message sent before the read (the panel, the proposal): what they show is on its
screen. The kitchen page starts its windows' countdown then (``Seen``), asking from its render
thread after a frame. (The Sandtray tablet's page says what it has painted itself, through
:mod:`supervisor_ui.gui.pagescript`; the kitchen page paints no proposal card to report.)
"""

from __future__ import annotations

import contextlib
import itertools
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import viser

#: How long a page may take to confirm it shows a frame before it is asked again.
SIGHT_TIMEOUT_S = 5.0


class SightProbe:
    """Asks pages to answer once they show a frame, off the render thread (a slow page never
    holds a frame up). Answers of one page count in the order they were asked: one that comes
    after a later question's answer is dropped, so an older frame can never be taken for a newer."""

    def __init__(self, *, name: str, timeout_s: float = SIGHT_TIMEOUT_S, workers: int = 4) -> None:
        self.timeout_s = timeout_s
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix=name)
        self._seq = itertools.count(1)
        self._last: dict[int, int] = {}
        self._lock = threading.Lock()

    def ask(
        self,
        client: viser.ClientHandle,
        on_shown: Callable[[], None],
        *,
        on_lost: Callable[[], None] | None = None,
    ) -> None:
        """After the messages sent so far, ask ``client``'s page to answer: ``on_shown()`` runs (on
        a pool thread) once it has; ``on_lost()`` if the page left or did not answer in time."""
        seq = next(self._seq)
        with contextlib.suppress(RuntimeError):  # stopped: the server is going away
            self._pool.submit(self._round_trip, client, seq, on_shown, on_lost)

    def _round_trip(
        self,
        client: viser.ClientHandle,
        seq: int,
        on_shown: Callable[[], None],
        on_lost: Callable[[], None] | None,
    ) -> None:
        try:
            client.local_storage.get_item("sandtray-sight", timeout=self.timeout_s)
        except (RuntimeError, TimeoutError):
            if on_lost is not None:
                on_lost()  # gone, or too slow: the caller asks again next frame
            return
        with self._lock:
            if seq < self._last.get(client.client_id, 0):
                return
            self._last[client.client_id] = seq
        on_shown()

    def stop(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
