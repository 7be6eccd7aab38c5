"""The one supervisor interface: what a supervisor sees, and the commands it can send.

The tablet GUI, the headless bot and a remote client over the websocket all implement
:class:`Supervisor`. None of them touches the game or the learner: they read :class:`SessionView`
snapshots and the event stream, and return commands that the session applies on its own thread.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

Response = Literal["cancel", "skip", "do_it", "remove"]
Condition = Literal["passive", "supervised", "autonomous"]
CONDITIONS: tuple[str, ...] = ("passive", "supervised", "autonomous")


# ------------------------------------------------------------------------------------ commands
@dataclass(frozen=True)
class Respond:
    """React to the proposal on screen: cancel (-1), skip / "not now" (+1 for wait), do it (+1, at
    once) or remove (delete the closest instance)."""

    proposal: int
    response: Response
    marked: tuple[str, ...] = ()
    """What made the proposal wrong (or right): items or feature names the supervisor marked. The
    reward then rests on the partial state of what they marked instead of the proposal's own;
    empty: the proposal's. Not with remove."""


@dataclass(frozen=True)
class Select:
    """Make the robot do ``action`` (a catalogue key) because of ``items`` (+1 on their mask)."""

    action: str
    items: tuple[str, ...] = ()


@dataclass(frozen=True)
class Selecting:
    """The supervisor started (or stopped) composing an action: no proposal meanwhile."""

    active: bool
    hold_proposal: bool = False
    """Also stop the countdown of the proposal on screen (it then waits for an explicit response or
    the supervisor's own action): a person correcting a proposal must not see it run meanwhile."""


@dataclass(frozen=True)
class Control:
    """Session controls: pause, resume, next_round, condition, window, child_speed,
    save_memory, load_memory, reset_memory."""

    name: Literal[
        "pause",
        "resume",
        "next_round",
        "condition",
        "window",
        "child_speed",
        "save_memory",
        "load_memory",
        "reset_memory",
    ]
    value: Any = None


@dataclass(frozen=True)
class ChildTouch:
    """A real child dragged ``animal`` to (x, y) on a touchscreen running the game.

    Not a supervisor's command, but it travels the same queue so the session stays the one writer;
    the session resolves the contact at the drop exactly as for the child model's moves."""

    animal: str
    x: float
    y: float


@dataclass(frozen=True)
class RobotReport:
    """A robot bridge reports how the action it was asked to perform ended.

    ``execution`` is the ``seq`` of that action's ``execute`` event: a late report for an action that
    already timed out matches nothing and is refused, so reports can never pile up."""

    execution: int
    ok: bool
    reason: str = ""


@dataclass(frozen=True)
class Seen:
    """The proposal is on the acting supervisor's screen now: their full window starts now.

    A supervisor whose page can lag (the tablet) says ``confirms_sight``; the session then starts a
    proposal's countdown only on this command, and a repeated one (after a reconnect or a take-over)
    gives the supervisor a full window again. A stale one (the proposal is gone) does nothing."""

    proposal: int


#: How long (game seconds) the supervisor's last command can be taken back with :class:`Undo`.
UNDO_WINDOW_S = 5.0


@dataclass(frozen=True)
class Undo:
    """Take back the supervisor's last :class:`Select`, within :data:`UNDO_WINDOW_S`: the robot stops
    (or never starts) it, the rating it taught is forgotten, and the log records the undo."""

    action: str
    """The catalogue key of the command being taken back (an undo for anything else is refused)."""


@dataclass(frozen=True)
class Answers:
    """The supervisor answered a questionnaire (e.g. the NASA-TLX, :mod:`sandtray.questionnaire`).

    The session logs it as a ``questionnaire`` event, while paused too; after the session's end,
    :meth:`sandtray.session.Session.answer` logs it directly."""

    name: str
    phase: str
    """When it was asked, e.g. ``"session_end"`` or ``"round_2"``."""
    answers: Mapping[str, int]
    score: float | None = None
    """The questionnaire's score (the raw TLX for the NASA-TLX)."""


Command = Respond | Select | Selecting | Control | ChildTouch | RobotReport | Seen | Undo | Answers


# ------------------------------------------------------------------------------------ views
@dataclass(frozen=True)
class ProposalView:
    """The proposal as a supervisor sees it."""

    id: int
    action: str
    """Catalogue key, e.g. ``move_close:eagle:mouse``."""
    sentence: str
    subject: str | None
    target: str | None
    destination: tuple[float, float] | None
    """Where a move would put its animal."""
    highlights: tuple[str, ...]
    """The items of the partial state it rests on."""
    similarity: float
    expected_reward: float
    offered_at: float
    deadline: float | None
    """Round time at which it executes by itself (None: never, or its countdown was stopped)."""
    features: tuple[str, ...] = ()
    """The names of the dimensions of the partial state it rests on (what a supervisor can mark)."""
    awaits_sight: bool = False
    """Its countdown starts when the supervisor's page shows it (:class:`Seen`)."""
    window_start: float | None = None
    """Round time its countdown (re)started (None: ``offered_at``)."""

    @property
    def is_move(self) -> bool:
        return self.action.split(":")[0] in ("move_to", "move_close", "move_away")

    @classmethod
    def from_event(cls, event: Mapping[str, Any]) -> ProposalView:
        """The proposal as its ``proposal`` event describes it (clients that follow the log)."""
        parts = str(event["action"]).split(":")
        dest = event.get("destination")
        return cls(
            id=int(event["id"]),
            action=str(event["action"]),
            sentence=str(event["sentence"]),
            subject=parts[1] if len(parts) > 1 else None,
            target=parts[2] if len(parts) > 2 else None,
            destination=None if dest is None else (float(dest[0]), float(dest[1])),
            highlights=tuple(event.get("highlights", ())),
            similarity=float(event.get("similarity", 0.0)),
            expected_reward=float(event.get("expected_reward", 0.0)),
            offered_at=float(event["t"]),
            deadline=None if event.get("deadline") is None else float(event["deadline"]),
            features=tuple(event.get("features", ())),
            awaits_sight=bool(event.get("awaits_sight", False)),
        )


@dataclass(frozen=True)
class SessionView:
    """A read-only snapshot of the session, made once per tick."""

    t: float
    round: int
    rounds: int
    condition: str
    window_s: float | None
    paused: bool
    over: bool
    points: float
    positions: Mapping[str, tuple[float, float]]
    energies: Mapping[str, float]
    alive: frozenset[str]
    animals: tuple[str, ...]
    proposal: ProposalView | None
    robot_action: str | None
    """Key of the action the robot is performing, if any."""
    robot_busy_until: float
    child_gaze: str
    last_child_touch: tuple[str, float] | None
    recent: Sequence[Mapping[str, Any]] = field(default_factory=tuple)
    """The newest events (at most 50, newest last)."""


class Supervisor(Protocol):
    """Anything that supervises the robot."""

    @property
    def attending(self) -> bool:
        """Whether a person (or bot) is watching right now: the safety interlock lets the robot's own
        actions run only while some supervisor attends. An in-process bot always does."""

    def observe(self, event: Mapping[str, Any]) -> None:
        """Every logged event, in order, as it is written."""

    def poll(self, view: SessionView) -> Sequence[Command]:
        """Called once per tick: the commands that are ready now."""


class RobotLink(Protocol):
    """A robot that performs the session's actions outside the process (a bridge to a real robot).

    While it is connected, an executed action ends when the robot reports it (:class:`RobotReport`),
    not when its nominal duration is over; a robot that stops answering makes the action fail after
    ``SessionConfig.robot_timeout_s``."""

    @property
    def connected(self) -> bool:
        """Whether a robot is there to perform the next action."""
