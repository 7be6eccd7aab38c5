"""The ``sandtray`` command in a real process, as a user runs it: the exit code and what it says on
stderr (a wide terminal, so that a one-line error stays one line)."""

from __future__ import annotations

import os
import subprocess
import sys

#: ``sandtray`` with this interpreter (the test's venv), whatever is on PATH.
CLI = [sys.executable, "-c", "import sys; from sandtray.cli import main; sys.exit(main())"]
ENV = {**os.environ, "COLUMNS": "200"}


def sandtray(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, env=ENV)


def one_line(stderr: str) -> str:
    """The single line of an error, which must not be a traceback."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]
