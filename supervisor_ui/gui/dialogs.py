"""The questions the tablet asks (which item was meant, a confirmation), and their lifetime.

A question holds the robot while it is open (:meth:`~supervisor_ui.gui.controls.TabletControls.
open_dialog`): the supervisor reading it must not have a proposal run behind it. It belongs to the
moment it was asked in: when the round changes, when the seat moves to another browser or when it
is left open too long, it closes without doing anything, and a press on it that arrives after that
(the finger was already on its way) does nothing either. Only the server closes a viser modal, so
what is open here is what the page shows.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(eq=False)
class Dialog:
    """One open question on one browser's page."""

    client: int
    title: str
    modal: Any
    """viser's modal handle (its type lives in a private viser module)."""
    live: bool = True


class Dialogs:
    """The questions open on the tablet's pages (at most one per page in practice)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._open: list[Dialog] = []

    def add(self, dialog: Dialog) -> None:
        with self._lock:
            self._open.append(dialog)

    def answered(self, dialog: Dialog) -> bool:
        """A press on one of ``dialog``'s buttons: True (and the dialog closes) only for the first
        press while it is open; a press that comes after it closed counts for nothing."""
        with self._lock:
            if not dialog.live:
                return False
            dialog.live = False
            self._open.remove(dialog)
        _close(dialog)
        return True

    def close(self, keep: Callable[[Dialog], bool] = lambda d: False) -> list[Dialog]:
        """Close every open question but those ``keep`` spares, without acting; the closed ones."""
        with self._lock:
            gone = [d for d in self._open if not keep(d)]
            for d in gone:
                d.live = False
            self._open = [d for d in self._open if d.live]
        for d in gone:
            _close(d)
        return gone

    @property
    def open(self) -> bool:
        with self._lock:
            return bool(self._open)


def _close(dialog: Dialog) -> None:
    with contextlib.suppress(Exception):  # the browser left: its modal went with it
        dialog.modal.close()
