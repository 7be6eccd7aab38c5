"""How commands end when things go wrong around them: nobody connects, the folder is taken, the
port is taken, a signal comes. Each ends in one line with a non-zero exit and leaves its session
folder whole (and resumable), in a real process."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from sandtray.cli.wiring import build_session
from sandtray.eventlog import EventLog, read_events
from sandtray.folderlock import FolderLock
from sandtray.resume import Durability, resume_session
from scenarios.catalog import load_scenario

CLI = [sys.executable, "-c", "import sys; from sandtray.cli import main; sys.exit(main())"]
ENV = {**os.environ, "COLUMNS": "200"}
SMOKE = Path(__file__).resolve().parents[2] / "studies" / "smoke.toml"


def sandtray(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=timeout, env=ENV)


def one_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr
    return lines[0]


def interrupted_session(folder: Path, ticks: int = 300) -> None:
    """A supervised session stopped (as if killed) after ``ticks`` ticks of its first round."""
    scenario, path = load_scenario("default")
    folder.mkdir()
    log = EventLog(folder / "events.jsonl")
    session = build_session(scenario, scenario_file=path, log=log)
    durability = Durability(folder, session)
    session.start()
    for _ in range(ticks):
        assert session.tick()
        durability(session)
    durability.syncer.stop()
    log.close()


def test_a_resumed_lockstep_serve_gives_up_when_no_supervisor_comes(tmp_path: Path) -> None:
    folder = tmp_path / "session"
    interrupted_session(folder)
    twin = tmp_path / "twin"
    shutil.copytree(folder, twin)
    before = list(read_events(folder / "events.jsonl"))
    started = time.monotonic()
    done = sandtray(
        "serve", "--api-port", "0", "--quiet", "--lockstep", "--wait-timeout", "1",
        "--resume", str(folder),
    )  # fmt: skip
    assert done.returncode != 0
    line = one_line(done.stderr)
    assert "no lockstep supervisor connected within 1 s" in line
    assert f"sandtray serve --resume {folder} --lockstep" in line
    assert time.monotonic() - started < 30  # it gave up instead of waiting for ever
    after = list(read_events(folder / "events.jsonl"))
    assert after[: len(before)] == before
    assert {e["type"] for e in after[len(before) :]} <= {"resumed"}  # nothing was played alone
    # the folder resumes just as it would have before the attempt
    points = []
    for f in (twin, folder):
        resumed = resume_session(f, restore=False)
        points.append((resumed.point.round, resumed.point.game, len(resumed.session.learner)))
        resumed.log.close()
        resumed.lock.release()
    assert points[0] == points[1]


def test_a_second_study_on_the_same_folder_is_refused(tmp_path: Path) -> None:
    out = tmp_path / "study"
    first = subprocess.Popen(
        [*CLI, "study", str(SMOKE), "--out", str(out), "--seeds", "1-40", "--workers", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    try:
        deadline = time.monotonic() + 60
        while not (out / "study.json").exists():
            assert first.poll() is None and time.monotonic() < deadline, "the first study ended"
            time.sleep(0.05)
        done = sandtray("study", str(SMOKE), "--out", str(out), "--seeds", "1-40")
        assert first.poll() is None  # the first was still running when the second was refused
        assert done.returncode == 2
        line = one_line(done.stderr)
        assert f"process {first.pid} is writing" in line and str(out) in line
    finally:
        first.send_signal(signal.SIGINT)
        first.wait(60)
    with FolderLock(out) as lock:  # the lock went with the first study
        assert lock.held
