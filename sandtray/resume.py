"""Durability and crash recovery: what survives a ``kill -9`` and how a session takes up again.

**What is durable, and when.** The event log is written and flushed line by line, so a killed
process loses nothing it logged: the lines are in the operating system's hands. :class:`Syncer`
fsyncs the log every ``every_s`` (100 ms by default), which bounds what a power cut can take to the
last 100 ms. The learner's memory is the log's too: every reward event carries its action, reward,
mask and (directly or through its proposal) the state, so the memory can be rebuilt from the log
alone. :class:`Checkpointer` saves the memory atomically at most once a second
(``memory/memory-<seq>-<digest>.npz`` = the memory after every event before ``seq``, ``digest`` a
hash of event ``seq - 1``), so a resume only has to re-apply the rewards logged since the newest
checkpoint. The log is the single source of truth: a checkpoint past the log's end (a power cut
took the end of the log) or whose event is not the log's (the log then went on differently) is
deleted, never used; the checkpoint used must hold the threshold and the instances the log rated
before it, and every rating re-applied must give the instance id and threshold the log recorded,
or the resume is refused with the line where they part.

**Resuming** (:func:`resume_session`): read the log (a torn last line from a crash mid-write is cut
off), rebuild the learner (newest usable checkpoint + the reward, remove and reset events after it;
see above), replay the current round's
game and feature context to the last logged moment, and continue the same log with a ``resumed``
event. What the crash left open is settled in the log: a proposal on screen is withdrawn, an action
in progress is interrupted. Ticks after the last logged event are not in the log, so the round
continues from the last logged moment (at most one tick of game time earlier than the crash).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from partial_state import PartialStateLearner
from sandtray.actions import ActionCatalogue, RobotAction
from sandtray.eventlog import SCHEMA_VERSION, EventLog
from sandtray.features import FeatureContext
from sandtray.folderlock import FolderBusy, FolderLock
from sandtray.game import GameEvent
from sandtray.replay import MAX_ROUND_S, game_from_start, log_tick
from sandtray.session import Session
from sandtray.supervision import Supervisor

CHECKPOINTS = "memory"
_CHECKPOINT = re.compile(r"memory-(\d{9})-([0-9a-f]{16}|start)\.npz")


def event_digest(event: dict[str, Any] | None) -> str:
    """What ties a checkpoint to one log: a hash of the line of the last event before it."""
    if event is None:
        return "start"
    line = json.dumps(event, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(line.encode("utf-8")).hexdigest()[:16]


def checkpoint_name(seq: int, last: dict[str, Any] | None) -> str:
    """``memory-<seq>-<digest of event seq-1>.npz``: the memory after every event before ``seq``
    of the log whose event ``seq - 1`` is ``last``. A checkpoint whose event is not the log's (a
    log cut short by a power cut, then continued) belongs to another history and is never used."""
    return f"memory-{seq:09d}-{event_digest(last)}.npz"


class ResumeError(ValueError):
    """The folder cannot be resumed; the message says why."""


# ============================================================================================ durability
class Syncer:
    """fsyncs a file every ``every_s`` while it grows, on a thread of its own.

    ``EventLog`` only fsyncs when it appends, so the last events of a quiet stretch could stay in the
    page cache indefinitely; this bounds the loss after a power cut to ``every_s``. It opens its own
    descriptor (fsync flushes the file, whichever descriptor asks) and never touches the log object.
    """

    def __init__(self, path: Path, every_s: float = 0.1) -> None:
        self.path = path
        self.every_s = every_s
        self.syncs = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, name="sandtray-fsync", daemon=True)

    def start(self) -> Syncer:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)
        self.sync()

    def sync(self) -> None:
        try:
            fd = os.open(self.path, os.O_RDONLY)
        except OSError:
            return
        try:
            os.fsync(fd)
            self.syncs += 1
        finally:
            os.close(fd)

    def _loop(self) -> None:
        size = -1
        while not self._stop.wait(self.every_s):
            try:
                now = self.path.stat().st_size
            except OSError:
                continue
            if now != size:
                size = now
                self.sync()


class Checkpointer:
    """Saves the learner's memory into ``folder/memory/`` (call it on the session's thread).

    Called after every tick (``on_tick``); saves only when a memory-changing event was logged since
    the last checkpoint and at least ``every_s`` of wall time passed, keeps the ``keep`` newest.
    """

    CHANGES = frozenset({"reward", "memory_remove", "undo", "control"})

    def __init__(self, folder: Path, *, every_s: float = 1.0, keep: int = 2) -> None:
        self.dir = folder / CHECKPOINTS
        self.dir.mkdir(parents=True, exist_ok=True)
        self.every_s = every_s
        self.keep = keep
        self._dirty = True
        self._last = -math.inf
        self.saved = 0

    def observe(self, event: dict[str, Any]) -> None:
        """A log listener: notes memory-changing events."""
        if event["type"] in self.CHANGES:
            self._dirty = True

    def __call__(self, session: Session, *, force: bool = False) -> None:
        """Checkpoint if due (``force``: now)."""
        now = time.monotonic()
        if force or (self._dirty and now - self._last >= self.every_s):
            self.save(session)

    def save(self, session: Session) -> Path:
        path = self.dir / checkpoint_name(session.log.seq, session.log.last)
        session.learner.save(path)
        self._dirty = False
        self._last = time.monotonic()
        self.saved += 1
        for old in sorted(self.dir.glob("memory-*.npz"))[: -self.keep]:
            old.unlink(missing_ok=True)
        return path


class Durability:
    """The fsync policy and the memory checkpoints of one session folder, as one ``on_tick``.

    Create it before the session starts (or is restored): it checkpoints the memory the session
    starts from at once. Call it after every tick (it is a ``RealtimeRunner`` ``on_tick``), and
    ``stop`` it once the session stopped.
    """

    def __init__(self, folder: Path, session: Session, *, fsync_every_s: float = 0.1,
                 checkpoint_every_s: float = 1.0) -> None:  # fmt: skip
        self.syncer = Syncer(folder / "events.jsonl", fsync_every_s).start()
        self.checkpoint = Checkpointer(folder, every_s=checkpoint_every_s)
        session.log.subscribe(self.checkpoint.observe)
        self.checkpoint(session, force=True)

    def __call__(self, session: Session) -> None:
        self.checkpoint(session)

    def stop(self, session: Session) -> None:
        if session.started:
            self.checkpoint(session, force=True)
        self.syncer.stop()


# ============================================================================================ reading
def read_log(path: Path, *, repair: bool = True) -> tuple[list[dict[str, Any]], int]:
    """The events of a log, and how many bytes of a torn end were cut off (with ``repair``).

    A crash mid-write can only damage the end: a last line without its newline, or (after a power
    cut) lines that do not parse up to the end of the file. That end is cut off. A bad line followed
    by good ones is real damage: the log is left alone and an error names the line.
    """
    import json

    if not path.is_file():
        raise ResumeError(f"{path}: no such log")
    data = path.read_bytes()
    complete = data.rfind(b"\n") + 1
    events: list[dict[str, Any]] = []
    offset, cut = 0, complete
    bad_at: int | None = None
    for n, raw in enumerate(data[:complete].split(b"\n")[:-1], 1):
        line_end = offset + len(raw) + 1
        try:
            event = json.loads(raw) if raw.strip() else None
        except ValueError:
            event = False
        if event is False or (event is not None and not isinstance(event, dict)):
            if bad_at is None:
                bad_at, cut = n, offset
        elif event is not None:
            if bad_at is not None:
                raise ResumeError(
                    f"{path}:{bad_at}: not a JSON line, but events follow it; the log is damaged"
                )
            if event.get("v") != SCHEMA_VERSION:
                raise ResumeError(
                    f"{path}:{n}: schema version {event.get('v')!r}, expected {SCHEMA_VERSION}"
                )
            if event.get("seq") != len(events):
                raise ResumeError(
                    f"{path}:{n}: seq {event.get('seq')} where {len(events)} was expected"
                )
            events.append(event)
        offset = line_end
    torn = len(data) - cut
    if torn and repair:
        with path.open("r+b") as f:
            f.truncate(cut)
            f.flush()
            os.fsync(f.fileno())
    return events, torn


@dataclass
class ResumePoint:
    """Where an interrupted session stands, as its log tells it."""

    events: list[dict[str, Any]]
    start: dict[str, Any]
    round: int
    round_over: bool
    finished: bool
    game: dict[str, Any]
    context: dict[str, Any]
    next_proposal_id: int
    last_proposal_t: float
    condition: str
    window_s: float | None
    paused: bool
    pending_proposal: int | None
    running_action: str | None
    dropped_queued: str | None
    truncated_bytes: int
    round_events: list[dict[str, Any]] = field(default_factory=list)

    @property
    def next_seq(self) -> int:
        return len(self.events)


def resume_point(folder: Path, *, repair: bool = True) -> ResumePoint:
    """Read ``folder/events.jsonl`` and work out the state to continue from."""
    events, torn = read_log(folder / "events.jsonl", repair=repair)
    if not events or events[0]["type"] != "session_start":
        raise ResumeError(f"{folder}: the log does not start with a session_start event")
    start = events[0]
    if any(e["type"] == "session_end" for e in events):
        raise ResumeError(f"{folder}: this session is already over (session_end is logged)")
    try:
        game = game_from_start(start)
    except ValueError as e:
        raise ResumeError(f"{folder}: {e}") from None
    web = game.web
    catalogue = ActionCatalogue(web)
    context = FeatureContext(web)
    try:
        dt = log_tick(start)
    except ValueError as e:
        raise ResumeError(f"{folder}: {e}") from None
    beyond = next((e for e in events if not _plausible_time(e.get("t"))), None)
    if beyond is not None:
        raise ResumeError(
            f"{folder / 'events.jsonl'}:{beyond['seq'] + 1}: t must be a finite number of seconds "
            f"up to {MAX_ROUND_S:g}, got {beyond.get('t')!r}"
        )

    def observe(evs: Sequence[GameEvent]) -> None:
        for ev in evs:
            context.observe(ev)

    def advance(t: float) -> None:
        while game.t < t - 1e-9 and not game.over:
            context.decay(dt)
            observe(game.step(dt))

    rnd, round_over = 0, False
    condition = str(start["condition"])
    window_s: float | None = start.get("window_s")
    paused = False
    next_pid = 1
    last_prop_t = -math.inf
    pending: int | None = None
    running: str | None = None
    queued: str | None = None
    round_events: list[dict[str, Any]] = []
    ev: dict[str, Any] = start
    try:
        for ev in events[1:]:
            kind = ev["type"]
            if kind == "round_start":
                rnd, round_over = int(ev["round"]), False
                game.restore(ev["game"])
                context.reset()
                last_prop_t, pending, running, queued = -math.inf, None, None, None
                round_events = []
            round_events.append(ev)
            if kind == "round_end":
                round_over = True
                game.restore(ev["game"])
            elif kind == "child_move":
                advance(ev["t"])
                observe(game.child_move(ev["animal"], ev["x"], ev["y"]))
            elif kind == "game" and ev["kind"] == "move" and ev.get("by") == "robot":
                advance(ev["t"])
                observe(game.robot_move(ev["items"][0], ev["x"], ev["y"]))
            elif kind == "execute":
                advance(ev["t"])
                action = catalogue.get(ev["action"])
                context.robot_acted(action.action_type, float(ev["t"]))
                running, queued = ev["action"], None
            elif kind in ("robot_done", "robot_failed", "robot_interrupted"):
                running = None
            elif kind == "queued":
                queued = ev["action"]
            elif kind == "proposal":
                next_pid = max(next_pid, int(ev["id"]) + 1)
                last_prop_t = float(ev["t"])
                if ev.get("supervised"):
                    pending = int(ev["id"])
            elif kind == "robot_waits":
                last_prop_t = float(ev["t"])
            elif kind == "response" and ev.get("proposal") == pending:
                pending = None
            elif kind == "control":
                name, value = ev.get("name"), ev.get("value")
                if name == "condition":
                    condition = str(value)
                elif name == "window":
                    window_s = None if value is None else float(value)
                elif name == "pause":
                    paused = True
                elif name == "resume":
                    paused = False
    except ResumeError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        line = int(ev.get("seq", 0)) + 1 if isinstance(ev.get("seq"), int) else "?"
        raise ResumeError(
            f"{folder / 'events.jsonl'}:{line}: a {ev.get('type')} event the game cannot take ({e})"
        ) from None

    if not round_over and events[-1]["type"] != "round_start":
        advance(float(events[-1].get("t", game.t)))
    if rnd == 0:
        raise ResumeError(f"{folder}: no round was started yet; start the session again instead")
    return ResumePoint(
        events=events,
        start=start,
        round=rnd,
        round_over=round_over,
        finished=False,
        game=game.snapshot(),
        context=context.to_dict(),
        next_proposal_id=next_pid,
        last_proposal_t=last_prop_t,
        condition=condition,
        window_s=window_s,
        paused=paused,
        pending_proposal=pending,
        running_action=running,
        dropped_queued=queued,
        truncated_bytes=torn,
        round_events=round_events,
    )


def _plausible_time(t: Any) -> bool:
    return (
        isinstance(t, int | float)
        and not isinstance(t, bool)
        and math.isfinite(t)
        and t <= MAX_ROUND_S + 1
    )


# ============================================================================================ memory
@dataclass
class MemoryRebuild:
    learner: PartialStateLearner
    checkpoint: str | None
    """The checkpoint it started from (None: a fresh memory at seq 0)."""
    replayed: int
    """Memory events re-applied from the log after the checkpoint."""
    mismatches: int
    """Re-added instances whose id or threshold differ from what the log recorded (0 expected)."""


def rebuild_memory(
    folder: Path,
    events: list[dict[str, Any]],
    *,
    fresh: PartialStateLearner,
    catalogue: ActionCatalogue,
    learner_action: Callable[[RobotAction], int] | None = None,
) -> MemoryRebuild:
    """The learner as it was after the last logged event: newest usable checkpoint + the log.

    ``learner_action`` names a catalogue action as the learner does; by default, as the learner
    mode of the log's ``session_start`` does."""
    if learner_action is None:
        learner_action = _logged_learner_action(events)
    n = fresh.n_features
    learner: PartialStateLearner | None = None
    base, used = 0, None
    for path in sorted((folder / CHECKPOINTS).glob("memory-*.npz"), reverse=True):
        found = _CHECKPOINT.fullmatch(path.name)
        if found is None:
            continue  # not a checkpoint this version wrote: it cannot be tied to the log
        seq, digest = int(found.group(1)), found.group(2)
        if seq > len(events) or digest != event_digest(events[seq - 1] if seq else None):
            # past the log's end, or from a history the log no longer has (a power cut took the
            # end of the log, which then went on differently): the log is the truth, drop it
            path.unlink(missing_ok=True)
            continue
        try:
            learner = PartialStateLearner.load(path)
        except (OSError, ValueError):
            continue
        if learner.n_features != n or learner.n_actions != fresh.n_actions:
            learner = None
            continue
        base, used = seq, path.name
        break
    if learner is None:
        started_with = int(events[0].get("memory_instances", 0)) if events else 0
        if started_with:
            raise ResumeError(
                f"{folder}: the session started with a memory of {started_with} instances and "
                f"no checkpoint of it is left in {folder / CHECKPOINTS}"
            )
        learner = PartialStateLearner.from_dict(fresh.to_dict())
    _check_against_log(folder, used, learner, events[:base])
    states = {e["id"]: e["state"] for e in events if e["type"] == "proposal"}
    replayed = 0
    for ev in events[base:]:
        kind = ev["type"]
        where = f"{folder / 'events.jsonl'}:{int(ev['seq']) + 1}"
        try:
            if kind == "reward":
                state = ev["state"] if "state" in ev else states[ev["proposal"]]
                mask = np.zeros(n, dtype=bool)
                mask[np.asarray(ev["mask"], dtype=np.intp)] = True
                robot_action = catalogue.get(ev["action"])
                action = learner_action(robot_action)
                reward = float(ev["reward"])
                inst = learner.add(action, np.asarray(state, dtype=float), mask, reward)
                if inst != ev.get("instance") or learner.threshold != ev.get("threshold"):
                    raise ResumeError(
                        f"{where}: the rebuilt memory disagrees with the log (instance {inst}, "
                        f"threshold {learner.threshold!r}; the log says {ev.get('instance')}, "
                        f"{ev.get('threshold')!r}), starting from {used or 'a fresh memory'}"
                    )
                replayed += 1
            elif kind in ("memory_remove", "undo"):  # a removed memory, a command taken back
                if ev.get("instance") is not None:
                    learner.remove(int(ev["instance"]))
                replayed += 1
            elif kind == "resumed":
                _check_count(where, learner, ev, used)
            elif kind == "control" and ev.get("name") == "reset_memory":
                learner = PartialStateLearner.from_dict(fresh.to_dict())
                replayed += 1
            elif kind == "control" and ev.get("name") == "load_memory":
                try:
                    learner = PartialStateLearner.load(Path(str(ev["value"])))
                except (OSError, ValueError) as e:
                    raise ResumeError(
                        f"the session loaded memory {ev['value']} and it cannot be read: {e}"
                    ) from None
                replayed += 1
        except ResumeError:
            raise
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise ResumeError(f"{where}: a {kind} event the memory cannot take: {e}") from None
    return MemoryRebuild(learner, used, replayed, 0)


def _logged_learner_action(events: list[dict[str, Any]]) -> Callable[[RobotAction], int]:
    from sandtray.modes import SPARC_2019, learner_mode
    from sandtray.perspective import learner_action_of

    settings = events[0].get("settings") if events else None
    name = settings.get("learner", {}).get("mode") if isinstance(settings, dict) else None
    try:
        mode = learner_mode(str(name)) if name is not None else SPARC_2019
    except ValueError as e:
        raise ResumeError(f"line 1: {e}") from None
    return learner_action_of(mode)


def _check_count(
    where: str, learner: PartialStateLearner, ev: dict[str, Any], used: str | None
) -> None:
    """A ``resumed`` event records the memory the session went on with: the rebuild must match."""
    count, threshold = ev.get("memory_instances"), ev.get("threshold")
    if count is not None and count != len(learner):
        raise ResumeError(
            f"{where}: the log continued with a memory of {count} instances; rebuilt from "
            f"{used or 'a fresh memory'}: {len(learner)}"
        )
    if threshold is not None and threshold != learner.threshold:
        raise ResumeError(
            f"{where}: the log continued with threshold {threshold!r}; rebuilt from "
            f"{used or 'a fresh memory'}: {learner.threshold!r}"
        )


def _replaces_memory(ev: dict[str, Any]) -> bool:
    return ev["type"] == "control" and ev.get("name") in ("reset_memory", "load_memory")


def _check_against_log(
    folder: Path, used: str | None, learner: PartialStateLearner, before: list[dict[str, Any]]
) -> None:
    """A checkpoint must hold what the log says the memory held at its point: the threshold of the
    last rating or resume, and every instance rated since then that was not removed again."""
    if used is None:
        return
    marks = [e for e in before if e["type"] in ("reward", "resumed") or _replaces_memory(e)]
    if not marks:
        return
    last = marks[-1]
    where = f"{folder / CHECKPOINTS / used}"
    if last["type"] != "control" and last.get("threshold") != learner.threshold:
        raise ResumeError(
            f"{where}: threshold {learner.threshold!r}, the log says {last.get('threshold')!r}"
        )
    ids = set(learner.instance_ids().tolist())
    for ev in reversed(marks):
        if ev["type"] != "reward":
            break
        if (
            ev["type"] == "reward"
            and ev.get("instance") not in ids
            and not any(
                e["type"] in ("memory_remove", "undo") and e.get("instance") == ev.get("instance")
                for e in before[int(ev["seq"]) :]
            )
        ):
            raise ResumeError(
                f"{where}: has no instance {ev.get('instance')}, which the log rated at "
                f"line {int(ev['seq']) + 1}"
            )


# ============================================================================================ resuming
@dataclass
class Resumed:
    session: Session
    log: EventLog
    point: ResumePoint
    memory: MemoryRebuild
    lock: FolderLock
    """Held on the folder until the caller releases it, once it stopped writing there."""


def resume_session(
    folder: Path,
    *,
    supervisors: Sequence[Supervisor] = (),
    fsync_every_s: float | None = 0.1,
    restore: bool = True,
) -> Resumed:
    """A session that continues the one logged in ``folder`` (call ``restore`` before ticking).

    With ``restore=False`` the caller runs ``session.restore(**resume_kwargs(...))`` itself, once its
    listeners (an API server, a GUI) are attached and should see the ``resumed`` event.
    """
    from pydantic import ValidationError

    from sandtray.cli.wiring import build_session, new_learner
    from scenarios.catalog import explain
    from scenarios.schema import Scenario

    if not folder.is_dir():
        raise ResumeError(f"{folder}: no such folder")
    try:
        lock = FolderLock(folder)  # before the log is read: repairing it is writing it
    except FolderBusy as e:
        raise ResumeError(str(e)) from None
    try:
        point = resume_point(folder)
        try:
            scenario = Scenario.model_validate(point.start.get("settings"))
        except ValidationError as e:
            why = "; ".join(explain("settings", e, Scenario).splitlines())
            raise ResumeError(
                f"{folder}: the logged settings are not a valid scenario: {why}"
            ) from None
        log = EventLog(
            folder / "events.jsonl",
            start_seq=point.next_seq,
            last=point.events[-1],
            fsync_every_s=fsync_every_s,
        )
        scenario_file = point.start.get("scenario_file")
        session = build_session(
            scenario,
            scenario_file=None if scenario_file is None else Path(scenario_file),
            log=log,
            supervisors=list(supervisors),
        )
        fresh = new_learner(scenario, session.learner.n_features, session.learner.n_actions)
        view = session.perspective
        memory = rebuild_memory(
            folder,
            point.events,
            fresh=fresh,
            catalogue=session.catalogue,
            learner_action=view.learner_action,
        )
        for ev in point.events:  # a role view keeps its context from the log
            try:
                view.observe(ev)
            except (KeyError, TypeError, ValueError, IndexError) as e:
                where = f"{folder / 'events.jsonl'}:{int(ev.get('seq', -1)) + 1}"
                raise ResumeError(
                    f"{where}: a {ev.get('type')} event the learner cannot read: {e}"
                ) from None
    except BaseException:
        lock.release()
        raise
    session.learner = memory.learner
    resumed = Resumed(session, log, point, memory, lock)
    if restore:
        session.restore(**resume_kwargs(resumed))
    return resumed


def resume_kwargs(r: Resumed) -> dict[str, Any]:
    p = r.point
    return {
        "round_index": p.round,
        "game": p.game,
        "context": p.context,
        "next_proposal_id": p.next_proposal_id,
        "last_proposal_t": p.last_proposal_t,
        "condition": p.condition,
        "window_s": p.window_s,
        "paused": p.paused,
        "withdrawn_proposal": p.pending_proposal,
        "interrupted_action": p.running_action,
        "round_over": p.round_over,
        "entropy": p.next_seq,
        "info": {
            "from_seq": p.next_seq,
            "truncated_bytes": p.truncated_bytes,
            "memory_checkpoint": r.memory.checkpoint,
            "memory_replayed": r.memory.replayed,
            "memory_mismatches": r.memory.mismatches,
            "dropped_queued": p.dropped_queued,
        },
    }
