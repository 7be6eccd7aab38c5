"""The event vocabulary is one definition: the session writes only its types, and the docs list
exactly them."""

from __future__ import annotations

import re
from pathlib import Path

from sandtray.cli import main
from sandtray.eventlog import read_events
from sandtray.events import EVENTS, ROBOT_EVENTS

DOCS = Path(__file__).resolve().parents[2] / "docs" / "session.md"


def test_the_docs_table_of_events_lists_exactly_the_vocabulary() -> None:
    text = DOCS.read_text()
    table = text[text.index("| `session_start` |") :].split("\n\n")[0]
    documented = set()
    for row in table.splitlines():
        documented |= set(re.findall(r"`([a-z_]+)`", row.split("|")[1]))
    assert documented == set(EVENTS)
    assert set(EVENTS) >= ROBOT_EVENTS


def test_a_session_writes_only_events_of_the_vocabulary(tmp_path: Path) -> None:
    for condition in ("supervised", "autonomous"):
        out = tmp_path / condition
        argv = ["simulate", "--out", str(out), "--quiet", "--rounds", "1"]
        assert main([*argv, "--condition", condition, "--memory", str(tmp_path / "m.npz")]) == 0
        kinds = {e["type"] for e in read_events(out / "events.jsonl")}
        assert kinds <= set(EVENTS), kinds - set(EVENTS)
        assert {"session_start", "round_start", "round_end", "session_end", "execute"} <= kinds
