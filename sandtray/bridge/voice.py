"""The robot's voice: espeak-ng to the speakers or into sound files, or silence.

A :class:`Voice` says one utterance and returns when it has been said, so a body is done with an
action only once its words are out; ``stop`` cuts it short (from another thread).
"""

from __future__ import annotations

import shutil
import subprocess
import threading
import time
import wave
from pathlib import Path
from typing import Protocol

#: The espeak-ng voice and words per minute (a child-friendly pace).
VOICE = "en"
SPEED_WPM = 150


class Voice(Protocol):
    def say(self, text: str, execution: int) -> None:
        """Say ``text`` (the utterance of execution ``execution``); return once it is said."""

    def stop(self) -> None:
        """Stop talking now."""


class SilentVoice:
    """Says nothing, at once (a body whose speech is elsewhere, or none)."""

    def say(self, text: str, execution: int) -> None:
        pass

    def stop(self) -> None:
        pass


def espeak_path() -> str:
    """espeak-ng's executable, or a ``FileNotFoundError`` that says how to get it."""
    found = shutil.which("espeak-ng")
    if found is None:
        raise FileNotFoundError(
            "espeak-ng is not installed (apt-get install espeak-ng); or use --speech none"
        )
    return found


class EspeakVoice:
    """espeak-ng: aloud through the speakers, or, with ``folder``, into one WAV file per utterance
    (``say-SEQ.wav``), taking as long as the sound lasts, as if it were played."""

    def __init__(
        self, *, folder: Path | None = None, voice: str = VOICE, speed_wpm: int = SPEED_WPM
    ) -> None:
        self.program = espeak_path()
        self.folder = folder
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
        self.voice = voice
        self.speed_wpm = speed_wpm
        self._process: subprocess.Popen[bytes] | None = None
        self._stopped = threading.Event()
        self._lock = threading.Lock()
        self.said: list[tuple[str, Path | None, float]] = []
        """Every utterance: its text, its file (None: the speakers) and its seconds."""

    def say(self, text: str, execution: int) -> None:
        self._stopped.clear()
        start = time.monotonic()
        out = None if self.folder is None else self.folder / f"say-{execution}.wav"
        command = [self.program, "-v", self.voice, "-s", str(self.speed_wpm)]
        command += ["-w", str(out)] if out is not None else []
        with self._lock:
            self._process = subprocess.Popen(
                [*command, "--", text], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
        self._process.wait()
        if out is not None and out.exists() and not self._stopped.is_set():
            # the file is written at once: wait as long as it would play
            left = _seconds(out) - (time.monotonic() - start)
            self._stopped.wait(max(0.0, left))
        self.said.append((text, out, time.monotonic() - start))

    def stop(self) -> None:
        self._stopped.set()
        with self._lock:
            if self._process is not None and self._process.poll() is None:
                self._process.terminate()


def _seconds(path: Path) -> float:
    try:
        with wave.open(str(path)) as w:
            return w.getnframes() / float(w.getframerate() or 1)
    except (OSError, EOFError, wave.Error):
        return 0.0
