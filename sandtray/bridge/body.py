"""What a robot must do to take part in a session: the one interface a physical robot implements.

The bridge (:class:`~sandtray.bridge.client.RobotBridge`) turns each ``perform`` message into an
:class:`Order`, hands it to a :class:`RobotBody`, and reports the :class:`Outcome` with the time it
took; the session starts the robot's next action only after that report. A body for a real robot
(NAOqi on a Nao or Pepper, a ROS 2 action server) implements :meth:`RobotBody.perform` (say the
utterance, point at or move the item, return when done) and :meth:`RobotBody.stop` (the round
ended meanwhile: stop now); docs/robot.md has sketches of both. :class:`TimedBody` is the
shipped one: it speaks through a :class:`~sandtray.bridge.voice.Voice` and takes an action's
nominal duration for its gesture, with real timings, so it stands in for a robot in a pilot and in
the tests.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from sandtray.bridge.voice import SilentVoice, Voice


@dataclass(frozen=True)
class Order:
    """One action to perform, as the session sent it (a ``perform`` message, docs/protocol.md)."""

    execution: int
    """Quote it in the report: the ``seq`` of the action's ``execute`` event."""
    action: str
    """The action key, e.g. ``move_close:eagle:mouse``."""
    kind: str
    """``draw_attention``, ``move_to``, ``move_close``, ``move_away``, ``congratulate``,
    ``encourage`` or ``remind_rules``."""
    subject: str | None
    """The item the action is about (the animal moved, the item to look at)."""
    target: str | None
    """The item a move is relative to."""
    destination: tuple[float, float] | None
    """Where a move puts its animal, in board units (x in [0, 1] left to right, y in [0, 0.5625]
    bottom to top; 1 unit is the board's width, 600 mm on the study's Sandtray)."""
    utterance: str
    """What the robot says while it acts (empty: nothing)."""
    duration: float
    """The action's nominal seconds (the study's execution time)."""
    timeout_s: float
    """Seconds after which the session counts an unreported action as failed."""

    @classmethod
    def from_message(cls, msg: Mapping[str, Any]) -> Order:
        dest: Sequence[float] | None = msg.get("destination")
        return cls(
            execution=int(msg["execution"]),
            action=str(msg["action"]),
            kind=str(msg["kind"]),
            subject=msg.get("subject"),
            target=msg.get("target"),
            destination=None if dest is None else (float(dest[0]), float(dest[1])),
            utterance=str(msg.get("utterance", "")),
            duration=float(msg["duration"]),
            timeout_s=float(msg["timeout_s"]),
        )


@dataclass(frozen=True)
class Outcome:
    """How an order ended."""

    ok: bool
    reason: str = ""
    """Why it failed ("arm blocked"), for the log."""


class RobotBody(Protocol):
    """A robot. ``perform`` runs on a thread of the bridge's own and blocks until the action is
    done; ``stop`` comes from another thread and must make a running ``perform`` return soon."""

    def perform(self, order: Order) -> Outcome:
        """Do the action (speak, gesture, move) and return when it is over."""

    def stop(self) -> None:
        """The action in progress is no longer wanted (the round ended): stop it now."""

    def close(self) -> None:
        """The bridge is done: release the robot."""


class TimedBody:
    """A robot without a body: it speaks (its voice) while it gestures for the action's duration,
    and is done when both are; ``stop`` cuts both short. Real timings, no motors."""

    def __init__(self, voice: Voice | None = None, *, gesture_s: float | None = None) -> None:
        self.voice = voice or SilentVoice()
        self.gesture_s = gesture_s
        """Seconds every gesture takes (None: the order's duration)."""
        self._stopped = threading.Event()
        self.performed: list[tuple[Order, float]] = []
        """Every order done, with the seconds it took (for tests and logs)."""

    def perform(self, order: Order) -> Outcome:
        self._stopped.clear()
        start = time.monotonic()
        spoken = threading.Thread(target=self.voice.say, args=(order.utterance, order.execution))
        if order.utterance:
            spoken.start()
        gesture = order.duration if self.gesture_s is None else self.gesture_s
        stopped = self._stopped.wait(max(0.0, gesture))
        if order.utterance:
            if stopped:
                self.voice.stop()
            spoken.join()
        self.performed.append((order, time.monotonic() - start))
        if stopped or self._stopped.is_set():
            return Outcome(False, "stopped")
        return Outcome(True)

    def stop(self) -> None:
        self._stopped.set()
        self.voice.stop()

    def close(self) -> None:
        self.stop()
