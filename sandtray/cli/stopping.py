"""A service manager's stop (``SIGTERM``, also what ``kill`` sends) ends a long-running command the
way Ctrl-C does: the command's own ``KeyboardInterrupt`` handling records the round as interrupted,
writes the log and the summary and lets go of the session folder. Without it the process would
die at once, mid-round, with nothing of that written."""

from __future__ import annotations

import signal
from types import FrameType


def _interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def stop_on_sigterm() -> None:
    """From now on, SIGTERM raises ``KeyboardInterrupt`` in the main thread."""
    signal.signal(signal.SIGTERM, _interrupt)
