"""The one supervisor interface: :class:`Supervisor`, and :class:`RobotLink` for a robot outside
the process.

The tablet GUI, the headless bot and a remote client over the websocket all implement
:class:`Supervisor`. None of them touches the game or the learner: they read
:class:`~sandtray.contract.SessionView` snapshots and the event stream, and return commands
(:mod:`sandtray.contract.commands`) that the session applies on its own thread.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from sandtray.contract import Command, SessionView
from sandtray.contract.events import AnyEvent


class Supervisor(Protocol):
    """Anything that supervises the robot.

    Optionally also ``refused(command, refusal)``: the session hands back a command from this
    supervisor's ``poll`` that it refused (the :class:`Refusal` says why), so a supervisor that
    relays others' commands (the websocket API's hub) tells the one who sent it, by its ``ref``."""

    @property
    def attending(self) -> bool:
        """Whether a person (or bot) is watching right now: the safety interlock lets the robot's own
        actions run only while some supervisor attends. An in-process bot always does."""

    def observe(self, event: AnyEvent) -> None:
        """Every logged event, in order, as it is written (match on its class)."""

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
