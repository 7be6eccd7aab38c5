"""The websocket protocol, version 1: every message a client or the server may send, as pydantic models.

These models are the protocol's definition: the server validates what it receives with them,
``docs/protocol.schema.json`` is exported from them (:func:`json_schema`), and ``docs/protocol.md``
explains them with an example of each. Every message is one JSON object in one text frame, with
``"v": 1`` and a ``"type"`` that says which message it is.

Validation is strict on purpose (no "3" for 3, no unknown fields): a client in another language
learns about a mistake from the error message at once instead of having it half-understood.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    TypeAdapter,
    ValidationError,
    create_model,
    field_validator,
    model_serializer,
)

from sandtray.foodweb import BOARD_HEIGHT, BOARD_WIDTH
from sandtray.plain import from_json, json_fields, json_type, to_json
from sandtray.supervision import (
    CONTROL_NAMES,
    ControlName,
    KnowledgePhase,
    ProposalView,
    SessionView,
)

PROTOCOL_VERSION = 1

Role = Literal["supervisor", "observer", "child", "robot"]
ROLES: tuple[str, ...] = ("supervisor", "observer", "child", "robot")

#: Controls a remote supervisor may use: all of the session's but ``save_memory`` and
#: ``load_memory``, which take a file path on the server's disk.
REMOTE_CONTROLS: tuple[str, ...] = tuple(
    c for c in CONTROL_NAMES if c not in ("save_memory", "load_memory")
)
if TYPE_CHECKING:
    RemoteControlName = ControlName
else:
    RemoteControlName = Literal[REMOTE_CONTROLS]

#: A client's own id for a message, echoed as ``re`` in the server's answer to it.
MessageId = Annotated[int, Field(ge=0, le=2**53)] | Annotated[str, Field(max_length=64)]
Name = Annotated[str, Field(max_length=64)]
ItemName = Annotated[str, Field(min_length=1, max_length=64)]


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)

    v: Literal[1] = 1
    """Protocol version."""


class _ClientMessage(_Message):
    id: MessageId | None = None
    """Optional: the server's answer to this message carries it back as ``re``."""


# ====================================================================================== client -> server
class Hello(_ClientMessage):
    """The first message of every connection: who is connecting."""

    type: Literal["hello"] = "hello"
    role: Role
    """supervisor: reacts to proposals and commands the robot; observer: only reads; child: a
    touchscreen that moves animals; robot: performs the actions and reports how they ended."""
    name: Name = ""
    """Free text shown in the server's log ("tablet-1")."""
    lockstep: bool = False
    """Supervisors only: ask the session to wait for this client's ``ack`` of every tick
    (deterministic runs). Granted only by a server started with ``--lockstep``; the snapshot's
    ``lockstep`` says whether it was."""


class Heartbeat(_ClientMessage):
    """'I am here and watching.' Supervisors send one at least every second; the safety interlock
    lets the robot act on its own only while some supervisor's heartbeat is fresh."""

    type: Literal["heartbeat"] = "heartbeat"
    attending: bool = True
    """False: connected but not looking (the tablet's screen is off) - counts as absent."""


class RespondMsg(_ClientMessage):
    """React to the proposal on screen."""

    type: Literal["respond"] = "respond"
    proposal: Annotated[int, Field(ge=1)]
    """The ``id`` of the proposal event."""
    response: Literal["cancel", "skip", "do_it", "remove"]
    marked: Annotated[list[ItemName], Field(max_length=32)] = []
    """What made the proposal wrong (or right): the proposal's items, ``gaze``, feature names of
    the session's learner mode (the proposal event's ``features``) or reasons (``why:<name>``,
    :mod:`sandtray.reasons`); the reward then rests on what is marked. Not with ``remove``."""


class SelectMsg(_ClientMessage):
    """Make the robot do ``action`` because of ``items`` (the supervisor's own action)."""

    type: Literal["select"] = "select"
    action: Annotated[str, Field(min_length=1, max_length=100)]
    """A catalogue key: ``draw_attention:ITEM``, ``move_to|move_close|move_away:ANIMAL:ITEM``,
    ``congratulate``, ``encourage``, ``remind_rules`` or ``wait``."""
    items: Annotated[list[ItemName], Field(max_length=32)] = []
    """The items the decision rests on (board items or ``gaze``)."""


class UndoMsg(_ClientMessage):
    """Take back your last ``select`` within 5 s of game time: the robot stops (or never starts)
    it, the rating it taught is forgotten, and the log records an ``undo`` event."""

    type: Literal["undo"] = "undo"
    action: Annotated[str, Field(min_length=1, max_length=100)]
    """The action key of that ``select`` (an undo of anything else is refused)."""


class SelectingMsg(_ClientMessage):
    """The supervisor started (or stopped) composing an action of their own."""

    type: Literal["selecting"] = "selecting"
    active: bool
    hold_proposal: bool = False
    """Also stop the countdown of the proposal on screen."""


class ControlMsg(_ClientMessage):
    """Session controls."""

    type: Literal["control"] = "control"
    name: RemoteControlName
    value: float | str | None = None
    """condition: passive|supervised|autonomous; window: seconds or null (never);
    child_speed: a positive factor; the others take no value."""


class ChildMoveMsg(_ClientMessage):
    """The child dragged an animal to (x, y) on the touchscreen (board units)."""

    type: Literal["child_move"] = "child_move"
    animal: ItemName
    x: Annotated[float, Field(ge=0.0, le=BOARD_WIDTH)]
    y: Annotated[float, Field(ge=0.0, le=BOARD_HEIGHT)]

    @field_validator("x", "y")
    @classmethod
    def _finite(cls, value: float) -> float:
        if not math.isfinite(value):
            raise ValueError("must be a finite number")
        return value


class KnowledgeAnswersMsg(_ClientMessage):
    """The child's answers to the knowledge test, from the child's screen: for each animal, the
    species the child marked as its food (an animal left out: nothing marked)."""

    type: Literal["knowledge_answers"] = "knowledge_answers"
    phase: KnowledgePhase
    """``pre`` (before the first round) or ``post`` (after the last)."""
    answers: Annotated[
        dict[ItemName, Annotated[list[ItemName], Field(max_length=64)]], Field(max_length=64)
    ]


class ChildReadyMsg(_ClientMessage):
    """The child tapped *play*: the round that waits for it starts."""

    type: Literal["child_ready"] = "child_ready"


class RobotReportMsg(_ClientMessage):
    """The robot finished (or failed) the action it was asked to ``perform``."""

    type: Literal["robot_report"] = "robot_report"
    execution: Annotated[int, Field(ge=0)]
    """The ``execution`` of the ``perform`` message."""
    ok: bool
    reason: Annotated[str, Field(max_length=200)] = ""
    """Why it failed ("arm blocked")."""
    took_s: Annotated[float, Field(ge=0.0, le=3600.0)] | None = None
    """How long the robot took, in seconds (logged with ``robot_done``)."""

    @field_validator("took_s")
    @classmethod
    def _finite(cls, value: float | None) -> float | None:
        if value is not None and not math.isfinite(value):
            raise ValueError("must be a finite number")
        return value


Command = Annotated[
    RespondMsg | SelectMsg | UndoMsg | SelectingMsg | ControlMsg, Field(discriminator="type")
]


class Ack(_ClientMessage):
    """Lockstep: the answer to a ``tick``: this supervisor's commands for that tick (maybe none)."""

    type: Literal["ack"] = "ack"
    tick: Annotated[int, Field(ge=0)]
    commands: Annotated[list[Command], Field(max_length=16)] = []


ClientMessage = Annotated[
    Hello
    | Heartbeat
    | RespondMsg
    | SelectMsg
    | UndoMsg
    | SelectingMsg
    | ControlMsg
    | ChildMoveMsg
    | KnowledgeAnswersMsg
    | ChildReadyMsg
    | RobotReportMsg
    | Ack,
    Field(discriminator="type"),
]
CLIENT_TYPES: tuple[str, ...] = (
    "hello",
    "heartbeat",
    "respond",
    "select",
    "undo",
    "selecting",
    "control",
    "child_move",
    "knowledge_answers",
    "child_ready",
    "robot_report",
    "ack",
)

#: What each role may send after its hello.
ROLE_MESSAGES: dict[str, tuple[str, ...]] = {
    "supervisor": ("heartbeat", "respond", "select", "undo", "selecting", "control", "ack"),
    "observer": ("heartbeat",),
    "child": ("heartbeat", "child_move", "knowledge_answers", "child_ready"),
    "robot": ("heartbeat", "robot_report"),
}

#: The largest frame (bytes of JSON) of each message type; a bigger one is refused with
#: ``too_large``. Far above what any valid message needs, far below what makes parsing expensive.
MAX_BYTES: dict[str, int] = {
    "hello": 1024,
    "heartbeat": 512,
    "respond": 512,
    "select": 4096,
    "undo": 512,
    "selecting": 512,
    "control": 1024,
    "child_move": 512,
    "knowledge_answers": 8192,
    "child_ready": 512,
    "robot_report": 1024,
    "ack": 16384,
}

#: The largest frame each role may send at all: checked on the raw frame, before it is parsed.
ROLE_MAX_BYTES: dict[str, int] = {
    role: max(MAX_BYTES[t] for t in types) for role, types in ROLE_MESSAGES.items()
}


# ====================================================================================== server -> client
def _view_model(cls: type, name: str, doc: str, models: Mapping[type, Any]) -> Any:
    """A wire model of a view dataclass: its fields (but the local ones) with their JSON types."""
    fields: dict[str, Any] = {n: (json_type(tp, models), ...) for n, tp in json_fields(cls).items()}
    return create_model(
        name, __config__=ConfigDict(extra="forbid"), __doc__=doc, __module__=__name__, **fields
    )


if TYPE_CHECKING:  # the models are made from the dataclasses below; for the type checker:

    class ProposalModel(BaseModel): ...

    class ViewModel(BaseModel): ...

else:
    ProposalModel = _view_model(
        ProposalView, "ProposalModel", "The proposal on screen, as in a view.", {}
    )
    ViewModel = _view_model(
        SessionView,
        "ViewModel",
        "The session as it is at one tick (the same fields an in-process supervisor sees).",
        {ProposalView: ProposalModel},
    )


class Limits(BaseModel):
    """What the server accepts from this client."""

    model_config = ConfigDict(extra="forbid")

    max_size: int
    """Largest frame in bytes on any connection; a bigger one closes the connection with 1009."""
    rate_per_s: float
    """Sustained messages per second (acks of a lockstep tick do not count)."""
    burst: int
    """Messages allowed at once above the rate."""
    heartbeat_s: float
    """A supervisor whose last message is older than this counts as absent."""
    max_bytes: dict[str, int]
    """Largest message per type this client may send, in bytes (bigger: ``too_large``, unparsed)."""
    bytes_per_s: float
    """Sustained bytes per second this client may send; above it, the server reads it more slowly."""


class Snapshot(_Message):
    """The first message the server sends, answering ``hello``: everything needed to start."""

    type: Literal["snapshot"] = "snapshot"
    client: int
    """This connection's number (in the server's log)."""
    role: Role
    lockstep: bool
    seq: int
    """The ``seq`` of the first event that will follow; events before it are in ``recent``."""
    session: dict[str, Any] | None
    """The ``session_start`` event (items, food web, rules, seed, settings); null before start."""
    view: ViewModel | None
    """The latest view (null before the first tick)."""
    recent: list[dict[str, Any]]
    """The current round's events so far (at most 200, oldest first), all before ``seq``."""
    limits: Limits


class EventMsg(_Message):
    """One logged event, in log order, each exactly once (``event.seq`` counts up by one)."""

    type: Literal["event"] = "event"
    event: dict[str, Any]


class ViewMsg(_Message):
    """The session's state, sent a few times per second (``view_hz``)."""

    type: Literal["view"] = "view"
    tick: int
    view: ViewModel


class TickMsg(_Message):
    """Lockstep: the session is waiting for this client's ``ack`` with the same ``tick``."""

    type: Literal["tick"] = "tick"
    tick: int
    view: ViewModel


class Perform(_Message):
    """To the robot: perform this action now, then send a ``robot_report``."""

    type: Literal["perform"] = "perform"
    execution: int
    """Quote it in the report (it is the ``seq`` of the ``execute`` event)."""
    action: str
    kind: str
    subject: str | None
    target: str | None
    destination: tuple[float, float] | None
    utterance: str
    duration: float
    """Nominal seconds the action takes."""
    timeout_s: float
    """Seconds of session time after which an unreported action counts as failed."""


class Result(_Message):
    """A command passed all checks and the session applied it."""

    type: Literal["result"] = "result"
    re: MessageId | None
    ok: Literal[True] = True


ErrorCode = Literal[
    "invalid_json",
    "not_an_object",
    "binary",
    "version",
    "unknown_type",
    "invalid_message",
    "hello_first",
    "duplicate_hello",
    "not_allowed",
    "lockstep",
    "unknown_action",
    "unknown_item",
    "not_an_animal",
    "dead_animal",
    "not_on_screen",
    "not_in_progress",
    "no_tick",
    "rate_limited",
    "too_large",
    "refused",
]


class ErrorMsg(_Message):
    """Something the client sent was not accepted. Nothing happened in the session."""

    type: Literal["error"] = "error"
    code: ErrorCode
    message: str
    """Names the problem (and the allowed values where there is a short list)."""
    re: MessageId | None = None
    """The ``id`` of the message this answers, if it had one."""
    allowed: list[str] | None = None
    """Left out when there is no short list."""

    @model_serializer(mode="wrap")
    def _no_empty_allowed(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        out: dict[str, Any] = handler(self)
        if out.get("allowed") is None:
            out.pop("allowed", None)
        return out


ServerMessage = Annotated[
    Snapshot | EventMsg | ViewMsg | TickMsg | Perform | Result | ErrorMsg,
    Field(discriminator="type"),
]

CLIENT_ADAPTER: TypeAdapter[Any] = TypeAdapter(ClientMessage)
SERVER_ADAPTER: TypeAdapter[Any] = TypeAdapter(ServerMessage)


# ====================================================================================== views
def view_to_wire(view: SessionView) -> dict[str, Any]:
    """A :class:`SessionView` as the ``view`` of a message (``recent`` stays out: clients have the
    events themselves). Exact: JSON numbers round-trip Python floats."""
    return to_json(view)


def view_from_wire(data: dict[str, Any], recent: Sequence[Mapping[str, Any]] = ()) -> SessionView:
    """The inverse of :func:`view_to_wire`: what a remote supervisor hands to its own logic."""
    return from_json(SessionView, data, recent=tuple(recent))


# ====================================================================================== close codes
#: Close codes the server uses, with what they mean (the reason text gives the details).
CLOSE_CODES: dict[int, str] = {
    1000: "normal: the session is over, or the client closed",
    1001: "going away: the server is shutting down",
    1009: "message too big: a frame over limits.max_size bytes",
    1011: "internal error on the server",
    4000: "bad hello: the first message was not a valid hello",
    4001: "hello timeout: no hello within 5 s of connecting",
    4002: "role unavailable: a robot is already connected (one robot at a time)",
    4008: "flood: far over the message rate for too long",
    4009: "too slow: the client does not read its messages (outbound queue full, a send or a "
    "ping unanswered for long)",
    4010: "lockstep timeout: no ack for a tick in time",
}
CLOSE_NORMAL, CLOSE_GOING_AWAY, CLOSE_TOO_BIG, CLOSE_INTERNAL = 1000, 1001, 1009, 1011
CLOSE_BAD_HELLO, CLOSE_HELLO_TIMEOUT, CLOSE_ROLE_UNAVAILABLE = 4000, 4001, 4002
CLOSE_FLOOD, CLOSE_TOO_SLOW, CLOSE_LOCKSTEP_TIMEOUT = 4008, 4009, 4010


# ====================================================================================== parsing
class ProtocolError(ValueError):
    """A client message that cannot be accepted, with the error code and a message for the sender."""

    def __init__(
        self, code: ErrorCode, message: str, *, allowed: list[str] | None = None, re: Any = None
    ) -> None:
        super().__init__(message)
        self.code = code
        self.message = message
        self.allowed = allowed
        self.re = re

    def to_message(self) -> ErrorMsg:
        return ErrorMsg(code=self.code, message=self.message, re=self.re, allowed=self.allowed)


def _id_of(data: dict[str, Any]) -> Any:
    """The client's message id if it is a usable one (to echo back even when the rest is bad)."""
    mid = data.get("id")
    if isinstance(mid, bool):
        return None
    if isinstance(mid, int) and 0 <= mid <= 2**53:
        return mid
    if isinstance(mid, str) and len(mid) <= 64:
        return mid
    return None


def explain(error: ValidationError) -> str:
    """A pydantic error as one line per problem: ``field: what is wrong``."""
    parts = []
    for err in error.errors(include_url=False):
        loc = [str(p) for p in err["loc"]]
        # the discriminated union puts the tag first ("respond.proposal"): drop it
        if loc and loc[0] in CLIENT_TYPES:
            loc = loc[1:]
        where = ".".join(loc) or "message"
        parts.append(f"{where}: {err['msg']}")
    return "; ".join(parts)


def _no_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a JSON number")


def parse_client(text: str | bytes) -> Any:
    """Validate one client frame; returns the message model or raises :class:`ProtocolError`."""
    if isinstance(text, bytes | bytearray | memoryview):
        raise ProtocolError("binary", "binary frames are not accepted; send JSON as a text frame")
    try:
        data = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as e:
        raise ProtocolError(
            "invalid_json", f"not valid JSON: {e.msg} (at character {e.pos})"
        ) from None
    except RecursionError:
        raise ProtocolError("invalid_json", "not valid JSON: nested too deeply") from None
    except ValueError as e:  # NaN/Infinity, or an integer with thousands of digits
        raise ProtocolError("invalid_json", f"not valid JSON: {e}") from None
    if not isinstance(data, dict):
        raise ProtocolError(
            "not_an_object", f"a message is a JSON object, got a {type(data).__name__}"
        )
    mid = _id_of(data)
    v = data.get("v")
    if v != PROTOCOL_VERSION or isinstance(v, bool):
        raise ProtocolError(
            "version",
            f'unsupported protocol version {v!r}; this server speaks "v": {PROTOCOL_VERSION}',
            allowed=[str(PROTOCOL_VERSION)],
            re=mid,
        )
    kind = data.get("type")
    if kind not in CLIENT_TYPES:
        raise ProtocolError(
            "unknown_type", f"unknown message type {kind!r}", allowed=list(CLIENT_TYPES), re=mid
        )
    try:
        return CLIENT_ADAPTER.validate_python(data)
    except ValidationError as e:
        raise ProtocolError("invalid_message", f"{kind}: {explain(e)}", re=mid) from None


def check_server(message: dict[str, Any] | BaseModel) -> Any:
    """Validate a message the server sent (as a client receives it: JSON); for tests and clients."""
    return SERVER_ADAPTER.validate_json(dumps(message))


def dumps(message: dict[str, Any] | BaseModel) -> str:
    """One message as compact JSON (no NaN: the protocol is strict JSON)."""
    if isinstance(message, BaseModel):
        message = message.model_dump(mode="json")
    return json.dumps(message, separators=(",", ":"), allow_nan=False)


# ====================================================================================== schema
def json_schema() -> dict[str, Any]:
    """The JSON Schema of the protocol: ``ClientMessage`` and ``ServerMessage`` under ``$defs``."""
    defs: dict[str, Any] = {}
    tops = {}
    for name, adapter in (("ClientMessage", CLIENT_ADAPTER), ("ServerMessage", SERVER_ADAPTER)):
        schema = adapter.json_schema(ref_template="#/$defs/{model}")
        defs.update(schema.pop("$defs", {}))
        tops[name] = schema
    defs.update(tops)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "urn:sparc-sandtray:protocol:v1",
        "title": f"sparc-sandtray websocket protocol, version {PROTOCOL_VERSION}",
        "description": "Every message is a JSON object in one text frame. Clients send a "
        "ClientMessage, the server sends a ServerMessage. See docs/protocol.md.",
        "oneOf": [{"$ref": "#/$defs/ClientMessage"}, {"$ref": "#/$defs/ServerMessage"}],
        "$defs": dict(sorted(defs.items())),
    }


def schema_text() -> str:
    return json.dumps(json_schema(), indent=2, sort_keys=False) + "\n"


if __name__ == "__main__":  # python -m sandtray.api.protocol > docs/protocol.schema.json
    print(schema_text(), end="")
