"""One writer per session folder: an OS lock that dies with the process holding it.

Two processes appending to one ``events.jsonl`` (say ``serve --resume DIR`` while DIR's server is
still alive) interleave their ``seq`` numbers and leave a log nobody can resume. Every command that
writes a session folder therefore holds ``fcntl.flock`` on ``DIR/.sandtray.lock`` from before it
touches anything in DIR until it is done. The kernel drops the lock when the holder exits, however
it exits (``kill -9`` included), so a crash never leaves a stale lock behind; the file itself stays
(removing it would race with a process that just opened it) and only records the holder's pid for
the error message.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
from pathlib import Path
from types import TracebackType

LOCK_NAME = ".sandtray.lock"


class FolderBusy(ValueError):
    """Another process is writing the folder (or the folder cannot be locked at all)."""


class FolderLock:
    """An exclusive, non-blocking lock on one session folder (created if missing)."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self._fd: int | None = None
        path = folder / LOCK_NAME
        self._created = not folder.exists()
        try:
            folder.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as e:
            raise FolderBusy(f"{folder}: cannot write here: {e.strerror or e}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            holder = _read_pid(fd)
            os.close(fd)
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise FolderBusy(f"{folder}: cannot lock the folder: {e.strerror}") from None
            who = f"process {holder}" if holder else "another process"
            raise FolderBusy(
                f"{folder}: {who} is writing this session folder; stop it first, or use another folder"
            ) from None
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except OSError:
            pass  # the pid is only for the message; the lock itself is held
        self._fd = fd

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self) -> None:
        """Let go of the folder. A folder this lock created and nothing else was written to (the
        command failed before it began) is removed again, so a failed start leaves nothing."""
        if self._fd is None:
            return
        if self._created:
            with contextlib.suppress(OSError):
                if [p.name for p in self.folder.iterdir()] == [LOCK_NAME]:
                    (self.folder / LOCK_NAME).unlink()
                    self.folder.rmdir()
        os.close(self._fd)  # closing the descriptor drops the flock
        self._fd = None

    def __enter__(self) -> FolderLock:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.release()


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
        return int(text) if text.isdigit() else None
    except OSError:
        return None
