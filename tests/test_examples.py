"""Every script in examples/ runs as a user would run it, and does what its docstring says."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(name: str, *args: str, timeout: float = 120) -> str:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=EXAMPLES.parent,
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return done.stdout


def test_every_example_has_a_test() -> None:
    tested = {"01_headless_session.py", "02_child_model.py", "03_supervisor.py"}
    tested |= {"04_remote_client.py", "05_check_child.py", "06_check_supervisor.py"}
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_a_headless_session_writes_its_log_and_figures() -> None:
    out = run("01_headless_session.py", "--rounds", "1")
    assert re.search(r"round 1: \d+ proposals, acceptance \d\.\d\d, \d+ unique eatings", out)
    log = Path(out.strip().splitlines()[-1].removeprefix("log: "))
    assert log.is_file() and log.read_text().count("\n") > 100


def test_a_child_model_of_ones_own_plays_and_learns() -> None:
    out = run("02_child_model.py", "--rounds", "2")
    eatings = [int(n) for n in re.findall(r"round \d: (\d+) unique eatings", out)]
    assert len(eatings) == 2 and min(eatings) > 0
    pre, post = map(float, re.search(r"knowledge: pre ([\d.]+), post ([\d.]+)", out).groups())  # type: ignore[union-attr]
    assert post > pre


def test_a_supervisor_of_ones_own_teaches_and_refuses() -> None:
    out = run("03_supervisor.py", "--rounds", "1")
    m = re.search(
        r"round 1: (\d+) proposals, (\d+) accepted, (\d+) cancelled, (\d+) commanded", out
    )
    assert m is not None
    proposals, accepted, cancelled, commanded = map(int, m.groups())
    assert commanded > 0 and accepted > 0 and accepted + cancelled <= proposals


def test_a_remote_client_supervises_over_the_websocket() -> None:
    out = run("04_remote_client.py")
    m = re.search(
        r"(\d+) proposals answered: (\d+) do it, (\d+) not now; \d+ too late; (\d+) errors", out
    )
    assert m is not None, out
    proposals, do_it, skip, errors = map(int, m.groups())
    assert proposals > 0 and do_it + skip == proposals and errors == 0


def test_a_child_model_is_checked_and_its_mistake_named_in_one_line() -> None:
    out = run("05_check_child.py").splitlines()
    assert out[0].startswith("Wanderer conforms as a child: the same log twice from seed 7")
    assert re.fullmatch(
        r"caught: CarelessWanderer: two sessions of seed 7 differ from event .*", out[1]
    )
    assert len(out) == 2


def test_a_teacher_bot_is_checked_and_its_mistake_named_in_one_line() -> None:
    out = run("06_check_supervisor.py").splitlines()
    assert out[0].startswith("Hungriest conforms as a supervisor: the same log twice from seed 7")
    assert re.fullmatch(
        r"caught: HastyHungriest: poll\(\) returned Select\(.*\(Select\), not a list of commands",
        out[1],
    )
    assert len(out) == 2
