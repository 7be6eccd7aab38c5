"""Replay: rebuild a session's game from its log alone and check it against what was logged.

The game is deterministic given its inputs, so replaying the logged round layouts, child moves and
robot moves on the logged time step must land on exactly the logged state at every round end.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sandtray.eventlog import read_events
from sandtray.foodweb import FoodWeb, ItemSpec
from sandtray.game import GameRules, SandtrayGame
from sandtray.metrics import summarise


class ReplayError(ValueError):
    """The folder holds no usable log."""


@dataclass
class ReplayResult:
    summary: dict[str, Any]
    summary_matches: bool | None
    """Whether the recomputed summary equals ``summary.json`` (None: no summary.json)."""
    checked_states: int = 0
    mismatches: list[str] = field(default_factory=list)
    final: dict[str, Any] | None = None

    @property
    def ok(self) -> bool:
        return not self.mismatches and self.summary_matches is not False

    def report(self) -> str:
        lines = [f"replayed the game through {self.checked_states} logged round-end states"]
        if self.summary_matches is None:
            lines.append("no summary.json to compare with")
        else:
            lines.append(
                "summary.json: " + ("identical" if self.summary_matches else "DIFFERS from the log")
            )
        lines += [f"mismatch: {m}" for m in self.mismatches]
        lines.append("OK" if self.ok else "FAILED")
        return "\n".join(lines)


def game_from_start(event: dict[str, Any]) -> SandtrayGame:
    if "web" not in event or "rules" not in event:
        raise ReplayError("session_start holds no food web; this log cannot be replayed")
    items = tuple(
        ItemSpec(i["name"], i["kind"], i["species"], tuple(i["home"]), i["radius"])
        for i in event["web"]["items"]
    )
    web = FoodWeb(items=items, eats={a: frozenset(f) for a, f in event["web"]["eats"].items()})
    return SandtrayGame(web, rules=GameRules(**event["rules"]))


def _same(a: Any, b: Any) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def replay_game(events: list[dict[str, Any]]) -> Iterator[tuple[dict[str, Any], SandtrayGame]]:
    """The game as it was after each event of a log (one game, advanced in place): the logged
    round layouts, child moves and robot moves on the logged time step. ``events[0]`` is the
    ``session_start``."""
    start = events[0]
    game = game_from_start(start)
    dt = float(start["tick_s"])

    def advance(t: float) -> None:
        while game.t < t - 1e-9 and not game.over:
            game.step(dt)

    for ev in events[1:]:
        kind = ev["type"]
        if kind == "round_start":
            game.restore(ev["game"])
        elif kind == "child_move":
            advance(ev["t"])
            game.child_move(ev["animal"], ev["x"], ev["y"])
        elif kind == "game" and ev["kind"] == "move" and ev.get("by") == "robot":
            advance(ev["t"])
            game.robot_move(ev["items"][0], ev["x"], ev["y"])
        elif kind in ("round_end", "session_end"):
            advance(ev["t"])
        yield ev, game


def read_log(folder: Path) -> list[dict[str, Any]]:
    """The events of ``folder/events.jsonl``, or a ReplayError saying why there are none."""
    path = folder / "events.jsonl"
    if not path.is_file():
        raise ReplayError(f"{folder}: no events.jsonl here")
    try:
        events = list(read_events(path))
    except ValueError as e:
        raise ReplayError(str(e)) from None
    if not events or events[0]["type"] != "session_start":
        raise ReplayError(f"{path}: does not start with a session_start event")
    return events


def replay(folder: Path) -> ReplayResult:
    events = read_log(folder)
    result = ReplayResult(summary=summarise(events), summary_matches=None)
    for ev, game in replay_game(events):
        kind = ev["type"]
        if kind in ("round_end", "session_end"):
            result.checked_states += kind == "round_end"
            if not _same(game.snapshot(), ev["game"]):
                result.mismatches.append(
                    f"round {ev['round']}: replayed state differs from the logged {kind}"
                )
            if kind == "session_end":
                result.final = game.snapshot()
    summary_path = folder / "summary.json"
    if summary_path.is_file():
        result.summary_matches = _same(json.loads(summary_path.read_text()), result.summary)
    return result
