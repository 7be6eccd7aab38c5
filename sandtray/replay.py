"""Replay: rebuild a session's game from its log alone and check it against what was logged.

The game is deterministic given its inputs, so replaying the logged round layouts, child moves and
robot moves on the logged time step must land on exactly the logged state at every round end.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sandtray.eventlog import SCHEMA_VERSION
from sandtray.foodweb import FoodWeb, ItemSpec
from sandtray.game import GameRules, SandtrayGame
from sandtray.metrics import summarise
from scenarios.schema import MAX_ROUND_S, MIN_TICK_S


class ReplayError(ValueError):
    """The folder holds no usable log."""


@dataclass
class ReplayResult:
    summary: dict[str, Any] | None
    """The summary recomputed from the log (None: the log is too damaged to summarise)."""
    summary_matches: bool | None
    """Whether the recomputed summary equals ``summary.json`` (None: no summary.json)."""
    checked_states: int = 0
    mismatches: list[str] = field(default_factory=list)
    final: dict[str, Any] | None = None
    memory_checked: bool = False
    """Whether the learner's memory was rebuilt from the log and agreed with every rating."""

    @property
    def ok(self) -> bool:
        return not self.mismatches and self.summary_matches is not False

    def report(self) -> str:
        lines = [f"replayed the game through {self.checked_states} logged round-end states"]
        if self.memory_checked:
            lines.append("memory: rebuilt from the log, every rating agrees")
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
    """The game a ``session_start`` event describes; a ValueError if it describes none."""
    if "web" not in event or "rules" not in event:
        raise ReplayError("session_start holds no food web; this log cannot be replayed")
    try:
        items = tuple(
            ItemSpec(
                str(i["name"]),
                i["kind"],
                str(i["species"]),
                (float(i["home"][0]), float(i["home"][1])),
                float(i["radius"]),
            )
            for i in event["web"]["items"]
        )
        eats = {str(a): frozenset(map(str, f)) for a, f in event["web"]["eats"].items()}
        web = FoodWeb(items=items, eats=eats)
        rules = GameRules(**event["rules"])
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        raise ReplayError(f"session_start: the food web or rules cannot be read ({e})") from None
    limit = rules.max_duration_s
    if limit is None or not (0 < limit <= MAX_ROUND_S):
        raise ReplayError(
            f"session_start: rules.max_duration_s must be in (0, {MAX_ROUND_S:g}] s, got {limit!r}"
        )
    return SandtrayGame(web, rules=rules)


def log_tick(event: dict[str, Any]) -> float:
    """The ``tick_s`` of a ``session_start`` event, checked: what a replay steps the game by."""
    tick = event.get("tick_s")
    if isinstance(tick, bool) or not isinstance(tick, int | float) or not MIN_TICK_S <= tick <= 1:
        raise ReplayError(
            f"session_start: tick_s must be a number in [{MIN_TICK_S:g}, 1], got {tick!r}"
        )
    return float(tick)


def _one_line(e: BaseException) -> str:
    """An exception raised by tampered input, as a short phrase on one line."""
    text = " ".join(f"{type(e).__name__}: {e}".split())
    return text if len(text) <= 200 else text[:197] + "..."


def _same(a: Any, b: Any) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def read_checked(path: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """The events of a log up to its first structural fault, and that fault (``line N: ...``).

    Structure: every line is a JSON object of this schema version, numbered ``seq`` 0, 1, 2, ...
    with no gap, repeat or swap, in non-decreasing round and, within a round, non-decreasing time;
    the first is ``session_start`` and the last ``session_end``.
    """
    events: list[dict[str, Any]] = []
    try:
        raw_lines = path.read_bytes().split(b"\n")
    except OSError as e:
        raise ReplayError(f"{path}: cannot read: {e.strerror}") from None
    if raw_lines and raw_lines[-1] == b"":
        raw_lines.pop()
    elif raw_lines:
        return events, [f"line {len(raw_lines)}: the last line has no end (a torn write)"]
    rnd, t = 0, -math.inf
    for n, raw in enumerate(raw_lines, 1):
        try:
            event = json.loads(raw)
        except (ValueError, RecursionError):
            return events, [f"line {n}: not a JSON line"]
        if not isinstance(event, dict):
            return events, [f"line {n}: not a JSON object"]
        if event.get("v") != SCHEMA_VERSION:
            return events, [
                f"line {n}: schema version {event.get('v')!r}, expected {SCHEMA_VERSION}"
            ]
        seq = event.get("seq")
        if seq != len(events):
            return events, [
                f"line {n}: seq {seq!r} where {len(events)} was expected "
                "(a line is missing, repeated or out of order)"
            ]
        kind, ev_round, ev_t = event.get("type"), event.get("round"), event.get("t")
        if n == 1 and kind != "session_start":
            return events, ["line 1: the log does not start with a session_start event"]
        if n > 1 and kind == "session_start":
            return events, [f"line {n}: a second session_start"]
        if events and events[-1]["type"] == "session_end":
            return events, [f"line {n}: an event after session_end"]
        if not isinstance(ev_round, int) or isinstance(ev_round, bool) or ev_round < rnd:
            return events, [f"line {n}: round {ev_round!r} after round {rnd} (out of order)"]
        if not isinstance(ev_t, int | float) or isinstance(ev_t, bool) or not math.isfinite(ev_t):
            return events, [f"line {n}: t must be a finite number, got {ev_t!r}"]
        if ev_round > rnd or kind == "round_start":
            t = -math.inf
        if ev_t < t - 1e-9 and kind != "resumed":
            return events, [f"line {n}: t {ev_t} after t {t} in round {rnd} (out of order)"]
        if ev_t > MAX_ROUND_S + 1.0:
            return events, [f"line {n}: t {ev_t} is beyond any round ({MAX_ROUND_S:g} s at most)"]
        rnd, t = ev_round, max(t, float(ev_t))
        events.append(event)
    if not events:
        raise ReplayError(f"{path}: the log is empty")
    if events[-1]["type"] != "session_end":
        return events, [
            f"line {len(events)}: the log ends before session_end (cut short, or still running)"
        ]
    return events, []


def _check_memory(events: list[dict[str, Any]], game: SandtrayGame) -> str | None:
    """Rebuild the learner from the log and check every rating against it (None: it agrees)."""
    from sandtray.actions import ActionCatalogue
    from sandtray.resume import ResumeError, rebuild_memory

    start = events[0]
    try:
        from sandtray.cli.wiring import new_learner
        from scenarios.schema import Scenario

        scenario = Scenario.model_validate(start["settings"])
        fresh = new_learner(scenario, int(start["n_features"]), int(start["n_actions"]))
        catalogue = ActionCatalogue(game.web)
        rebuilt = rebuild_memory(Path("/nonexistent"), events, fresh=fresh, catalogue=catalogue)
    except ResumeError as e:
        return str(e).replace(f"{Path('/nonexistent') / 'events.jsonl'}:", "line ")
    except Exception as e:  # a tampered session_start: name it, never a traceback
        return f"line 1: the logged settings cannot rebuild the memory ({_one_line(e)})"
    end = events[-1]
    if end.get("memory_instances") != len(rebuilt.learner):
        return (
            f"line {len(events)}: session_end says {end.get('memory_instances')!r} instances, "
            f"the ratings logged make {len(rebuilt.learner)}"
        )
    return None


def replay_game(events: list[dict[str, Any]]) -> Iterator[tuple[dict[str, Any], SandtrayGame]]:
    """The game as it was after each event of a log (one game, advanced in place): the logged
    round layouts, child moves and robot moves on the logged time step. ``events[0]`` is the
    ``session_start``. An event the game cannot take is a ReplayError naming its line."""
    start = events[0]
    game = game_from_start(start)
    dt = log_tick(start)

    def advance(t: float) -> None:
        while game.t < t - 1e-9 and not game.over:
            game.step(dt)

    for ev in events[1:]:
        kind = ev["type"]
        try:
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
        except Exception as e:  # a tampered event: name its line, never a traceback
            raise ReplayError(
                f"line {ev['seq'] + 1}: a {kind} event the game cannot take ({_one_line(e)})"
            ) from None
        yield ev, game


def _read_session_log(folder: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """``folder/events.jsonl`` up to its first structural fault, and the faults (see
    :func:`read_checked`); a ReplayError if there is no log or it does not start a session."""
    path = folder / "events.jsonl"
    if not path.is_file():
        raise ReplayError(f"{folder}: no events.jsonl here")
    events, faults = read_checked(path)
    if not events or events[0].get("type") != "session_start":
        raise ReplayError(f"{path}: does not start with a session_start event")
    return events, faults


def read_log(folder: Path) -> list[dict[str, Any]]:
    """The events of ``folder/events.jsonl`` up to its first structural fault (what the tablet's
    replay shows), or a ReplayError saying why there are none."""
    return _read_session_log(folder)[0]


def replay(folder: Path) -> ReplayResult:
    """Check a session folder: the log's structure, the game, the memory and summary.json."""
    events, faults = _read_session_log(folder)
    result = ReplayResult(summary=None, summary_matches=None, mismatches=list(faults))
    start = events[0]
    try:
        board = game_from_start(start)
        log_tick(start)
    except ReplayError as e:
        result.mismatches.append(f"line 1: {e}")
        return result
    try:
        result.summary = summarise(events)
    except Exception as e:  # the log is untrusted input: a tampered field is a finding
        result.mismatches.append(f"the summary cannot be computed from the log ({_one_line(e)})")
    try:
        for ev, game in replay_game(events):
            kind = ev["type"]
            if kind in ("round_end", "session_end"):
                result.checked_states += kind == "round_end"
                if not _same(game.snapshot(), ev["game"]):
                    result.mismatches.append(
                        f"line {ev['seq'] + 1}: round {ev['round']}: replayed state differs from "
                        f"the logged {kind}"
                    )
                if kind == "session_end":
                    result.final = game.snapshot()
    except ReplayError as e:
        result.mismatches.append(str(e))
        return result
    if not faults and start.get("memory_instances") in (0, None):
        problem = _check_memory(events, board)
        if problem is None:
            result.memory_checked = True
        else:
            result.mismatches.append(problem)
    summary_path = folder / "summary.json"
    if summary_path.is_file():
        try:
            logged = json.loads(summary_path.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            logged = None
        result.summary_matches = result.summary is not None and _same(logged, result.summary)
    return result
