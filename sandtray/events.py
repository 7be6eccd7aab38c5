"""The event vocabulary of a Sandtray session's log: every ``type`` an event can have, in one place.

The session writes these (``Session._emit`` takes an :data:`EventType`, so a misspelt or
undeclared type is a type error), resume adds ``resumed``, and metrics, replay, resume, the API, the
GUI and the bots read them. The fields of each are described in docs/session.md's table of events,
which a test checks against :data:`EVENTS`.
"""

from __future__ import annotations

from typing import Literal, get_args

EventType = Literal[
    "session_start",
    "knowledge_test",
    "round_start",
    "child_move",
    "game",
    "proposal",
    "response",
    "reward",
    "execute",
    "robot_done",
    "robot_failed",
    "robot_interrupted",
    "rejected",
    "robot_waits",
    "selecting",
    "control",
    "queued",
    "memory_remove",
    "countdown_started",
    "countdown_stopped",
    "undo",
    "questionnaire",
    "round_interrupted",
    "supervision_lost",
    "supervision_resumed",
    "child_screen",
    "child_ready",
    "error",
    "round_end",
    "session_end",
    "resumed",
]

#: Every event type, in the order the docs list them.
EVENTS: tuple[EventType, ...] = get_args(EventType)

#: What a robot client receives over the API: its orders and the session's course, not the game.
ROBOT_EVENTS: frozenset[EventType] = frozenset(
    {
        "session_start",
        "round_start",
        "round_end",
        "session_end",
        "robot_done",
        "robot_failed",
        "robot_interrupted",
        "supervision_lost",
        "supervision_resumed",
        "resumed",
    }
)
