"""The one supervisor interface: what a supervisor sees, and the commands it can send.

The tablet GUI, the headless bot and a remote client over the websocket all implement
:class:`Supervisor`. None of them touches the game or the learner: they read :class:`SessionView`
snapshots and the event stream, and return commands that the session applies on its own thread.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, get_args

from sandtray.actions import ActionKey
from sandtray.plain import LOCAL, from_json

Response = Literal["cancel", "skip", "do_it", "remove"]
Condition = Literal["passive", "supervised", "autonomous"]
RESPONSES: tuple[str, ...] = get_args(Response)
CONDITIONS: tuple[str, ...] = get_args(Condition)
ControlName = Literal[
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
CONTROL_NAMES: tuple[str, ...] = get_args(ControlName)
#: The fastest a child model may be made to play (times its own pace).
MAX_CHILD_SPEED = 100.0
#: Kinds of refusal, as the websocket API names them in its ``error`` messages.
RefusalCode = Literal["refused", "not_on_screen", "dead_animal", "not_an_animal", "not_in_progress"]


class Refusal(ValueError):
    """A command that cannot be applied, in one line; ``allowed`` lists the allowed values where
    there is a short list, ``code`` says what kind of refusal it is (the websocket API's error
    code, e.g. ``not_on_screen``)."""

    def __init__(
        self,
        message: str,
        *,
        allowed: Sequence[str] | None = None,
        code: RefusalCode = "refused",
    ) -> None:
        super().__init__(message)
        self.message = message
        self.allowed = None if allowed is None else list(allowed)
        self.code = code


def check_condition(value: object) -> Condition:
    """The one rule for a condition: one of :data:`CONDITIONS`."""
    if value not in CONDITIONS:
        raise Refusal(
            f"unknown condition {value!r}; allowed: {', '.join(CONDITIONS)}", allowed=CONDITIONS
        )
    return value  # type: ignore[return-value]


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def check_control(name: object, value: object) -> None:
    """The one rule for each control's value (the session, the API and the tablet all apply it):
    a :class:`Refusal` naming the problem and the allowed values, or nothing."""
    if name not in CONTROL_NAMES:
        raise Refusal(
            f"unknown control {name!r}; allowed: {', '.join(CONTROL_NAMES)}", allowed=CONTROL_NAMES
        )
    if name == "condition":
        check_condition(value)
    elif name == "window":
        if value is not None and not (_number(value) and value > 0):  # type: ignore[operator]
            raise Refusal(
                f"window must be a positive number of seconds or None (never), got {value!r}"
            )
    elif name == "child_speed":
        if not (_number(value) and 0 < value <= MAX_CHILD_SPEED):  # type: ignore[operator]
            raise Refusal(
                f"child speed must be a positive number up to {MAX_CHILD_SPEED:g}, got {value!r}"
            )
    elif name in ("save_memory", "load_memory"):
        if not isinstance(value, str) or not value.strip():
            raise Refusal(f"{name} needs a memory file path, got {value!r}")
    elif value is not None:
        raise Refusal(f"{name} takes no value, got {value!r}")


# ------------------------------------------------------------------------------------ commands
@dataclass(frozen=True)
class Sent:
    """What every command carries besides what it says."""

    ref: int | None = field(default=None, kw_only=True, compare=False, repr=False)
    """The sender's own number for it (the API's command id): a refusal goes back to the sender
    with the command (:meth:`Supervisor.refused`), so the API knows whose it was. Not part of what
    the command says: never compared, never logged (:func:`describe`)."""


def describe(cmd: object) -> str:
    """How an ``error`` event names the command it refuses: its type and what it says."""
    said = {k: v for k, v in getattr(cmd, "__dict__", {}).items() if k != "ref"}
    return type(cmd).__name__ + repr(said)


@dataclass(frozen=True)
class Respond(Sent):
    """React to the proposal on screen: cancel (-1), skip / "not now" (+1 for wait), do it (+1, at
    once) or remove (delete the closest instance)."""

    proposal: int
    response: Response
    marked: tuple[str, ...] = ()
    """What made the proposal wrong (or right): items or feature names the supervisor marked. The
    reward then rests on the partial state of what they marked instead of the proposal's own;
    empty: the proposal's. Not with remove."""

    def check(self) -> None:
        """The rule of a response whatever the moment: a known one, and no marks on a removal."""
        if self.response not in RESPONSES:
            raise Refusal(
                f"unknown response {self.response!r}; allowed: {', '.join(RESPONSES)}",
                allowed=RESPONSES,
            )
        if self.marked and self.response == "remove":
            raise Refusal("remove deletes an instance: it takes no marked items or features")


@dataclass(frozen=True)
class Select(Sent):
    """Make the robot do ``action`` (a catalogue key) because of ``items`` (+1 on their mask)."""

    action: str
    items: tuple[str, ...] = ()


@dataclass(frozen=True)
class Selecting(Sent):
    """The supervisor started (or stopped) composing an action: no proposal meanwhile."""

    active: bool
    hold_proposal: bool = False
    """Also stop the countdown of the proposal on screen (it then waits for an explicit response or
    the supervisor's own action): a person correcting a proposal must not see it run meanwhile."""


@dataclass(frozen=True)
class Control(Sent):
    """Session controls: pause, resume, next_round, condition, window, child_speed,
    save_memory, load_memory, reset_memory."""

    name: ControlName
    value: Any = None

    def check(self) -> None:
        """:func:`check_control`: a :class:`Refusal` if this value is not allowed."""
        check_control(self.name, self.value)


@dataclass(frozen=True)
class ChildTouch(Sent):
    """A real child dragged ``animal`` to (x, y) on a touchscreen running the game.

    Not a supervisor's command, but it travels the same queue so the session stays the one writer;
    the session resolves the contact at the drop exactly as for the child model's moves."""

    animal: str
    x: float
    y: float


KnowledgePhase = Literal["pre", "post"]
KNOWLEDGE_PHASES: tuple[str, ...] = get_args(KnowledgePhase)
#: What a round can wait for on the child's side: the child's test before or after the game, the
#: child's tap that starts a round, or the child's screen (gone, or hidden).
Waiting = Literal["pre_test", "post_test", "child_ready", "child_screen"]


@dataclass(frozen=True)
class KnowledgeAnswers(Sent):
    """The child's answers to the knowledge test (:mod:`sandtray.knowledge`), from the child's
    screen: for each animal, the species the child marked as its food.

    Like :class:`ChildTouch`, the child's and not a supervisor's; it reaches the log and the
    summary, never the learner."""

    phase: KnowledgePhase
    answers: Mapping[str, tuple[str, ...]]


@dataclass(frozen=True)
class ChildReady(Sent):
    """The child tapped *play* on the screen between rounds: the round that waits for it starts."""


@dataclass(frozen=True)
class RobotReport(Sent):
    """A robot bridge reports how the action it was asked to perform ended.

    ``execution`` is the ``seq`` of that action's ``execute`` event: a late report for an action that
    already timed out matches nothing and is refused, so reports can never pile up."""

    execution: int
    ok: bool
    reason: str = ""
    took_s: float | None = None
    """How long the robot took, as it measured it (None: it did not say)."""


@dataclass(frozen=True)
class Seen(Sent):
    """The proposal is on the acting supervisor's screen now: their full window starts now.

    A supervisor whose page can lag (the tablet) says ``confirms_sight``; the session then starts a
    proposal's countdown only on this command, and a repeated one (after a reconnect or a take-over)
    gives the supervisor a full window again. A stale one (the proposal is gone) does nothing."""

    proposal: int


#: How long (game seconds) the supervisor's last command can be taken back with :class:`Undo`.
UNDO_WINDOW_S = 5.0


@dataclass(frozen=True)
class Undo(Sent):
    """Take back the supervisor's last :class:`Select`, within :data:`UNDO_WINDOW_S`: the robot stops
    (or never starts) it, the rating it taught is forgotten, and the log records the undo."""

    action: str
    """The catalogue key of the command being taken back (an undo for anything else is refused)."""


@dataclass(frozen=True)
class Answers(Sent):
    """The supervisor answered a questionnaire (e.g. the NASA-TLX, :mod:`sandtray.questionnaire`).

    The session logs it as a ``questionnaire`` event, while paused too; after the session's end,
    :meth:`sandtray.session.Session.answer` logs it directly."""

    name: str
    phase: str
    """When it was asked, e.g. ``"session_end"`` or ``"round_2"``."""
    answers: Mapping[str, int]
    score: float | None = None
    """The questionnaire's score (the raw TLX for the NASA-TLX)."""


Command = (
    Respond
    | Select
    | Selecting
    | Control
    | ChildTouch
    | KnowledgeAnswers
    | ChildReady
    | RobotReport
    | Seen
    | Undo
    | Answers
)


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
    # The rest stays off the wire's view (a remote client has it from the ``proposal`` event).
    features: tuple[str, ...] = field(default=(), metadata=LOCAL)
    """The names of the dimensions of the partial state it rests on (what a supervisor can mark)."""
    awaits_sight: bool = field(default=False, metadata=LOCAL)
    """Its countdown starts when the supervisor's page shows it (:class:`Seen`)."""
    window_start: float | None = field(default=None, metadata=LOCAL)
    """Round time its countdown (re)started (None: ``offered_at``)."""

    @property
    def is_move(self) -> bool:
        return ActionKey.parse(self.action).is_move

    @classmethod
    def from_event(cls, event: Mapping[str, Any]) -> ProposalView:
        """The proposal as its ``proposal`` event describes it (clients that follow the log): the
        event names the fields alike, but for ``t`` (when it was offered) and the action's items."""
        key = ActionKey.parse(event["action"])
        return from_json(
            cls, event, subject=key.subject, target=key.target, offered_at=float(event["t"])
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
    waiting: str | None = None
    """What the session waits for on the child's side (a :data:`Waiting`), None while it plays or
    with a scripted child: the child's test (``pre_test``, ``post_test``), the child's tap that
    starts the round (``child_ready``), the child's screen (``child_screen``: gone or hidden)."""
    recent: Sequence[Mapping[str, Any]] = field(default_factory=tuple, metadata=LOCAL)
    """The newest events (at most 50, newest last; not on the wire: clients have the events)."""


class Supervisor(Protocol):
    """Anything that supervises the robot.

    Optionally also ``refused(command, refusal)``: the session hands back a command from this
    supervisor's ``poll`` that it refused (the :class:`Refusal` says why), so a supervisor that
    relays others' commands (the websocket API's hub) tells the one who sent it, by its ``ref``."""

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
