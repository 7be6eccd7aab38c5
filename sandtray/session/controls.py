"""Commands: draining the queue and the supervisors' polls once a tick, dispatching each command,
and the session controls (pause, next round, condition, countdown window, child speed, memory).

A command that cannot be carried out is an ``error`` event naming it; it never stops the session.
"""

from __future__ import annotations

from pathlib import Path

from sandtray.contract import (
    Answers,
    ChildTouch,
    Command,
    Control,
    Refusal,
    Respond,
    RobotReport,
    Seen,
    Select,
    Selecting,
    Undo,
    check_condition,
    describe,
)
from sandtray.contract.events import (
    ControlApplied,
    ErrorNoted,
)
from sandtray.session.persistence import Persistence
from sandtray.supervision import Supervisor


class Controls(Persistence):
    """Part of :class:`~sandtray.session.Session`: applying commands and controls."""

    def _apply_commands(self) -> None:
        commands: list[Command] = []
        while not self.commands.empty():  # the session is the queue's one reader
            commands.append(self.commands.get_nowait())
        senders: list[Supervisor | None] = [None] * len(commands)
        if self.supervisors:
            view = self.view()
            for sup in self.supervisors:
                polled = sup.poll(view)
                commands.extend(polled)
                senders += [sup] * len(polled)
        for cmd, sender in zip(commands, senders, strict=True):
            try:
                self._apply(cmd)
            except (KeyError, ValueError, TypeError) as e:
                message = str(e).strip("'\"")
                self._emit(ErrorNoted(source="supervisor", command=describe(cmd), message=message))
                # the sender hears of it with the command itself (its ref says whose it was)
                refused = getattr(sender, "refused", None)
                if refused is not None:
                    refused(cmd, e if isinstance(e, Refusal) else Refusal(message))

    def _apply(self, cmd: Command) -> None:
        if isinstance(cmd, Control):
            self._control(cmd)
        elif isinstance(cmd, Answers):
            self._answers(cmd)
        elif isinstance(cmd, RobotReport):
            self._robot_report(cmd)
        elif self.paused:
            raise ValueError("the session is paused; resume it first")
        elif isinstance(cmd, Respond):
            self._respond(cmd)
        elif isinstance(cmd, Select):
            self._select(cmd)
        elif isinstance(cmd, ChildTouch):
            self._child_touch(cmd)
        elif isinstance(cmd, Seen):
            self._seen(cmd)
        elif isinstance(cmd, Undo):
            self._undo(cmd)
        elif isinstance(cmd, Selecting):
            self._composing(cmd)
        else:
            raise TypeError(f"not a command: {cmd!r}")

    def _control(self, cmd: Control) -> None:
        cmd.check()
        name, value = cmd.name, cmd.value
        if name == "pause":
            self.paused = True
        elif name == "resume":
            self.paused = False
        elif name == "next_round":
            self._emit(ControlApplied(name=name, value=value))
            self._end_round("next_round")
            return
        elif name == "condition":
            self.condition = check_condition(value)
            if value != "supervised" and self._pending is not None:
                self._withdraw("condition")
        elif name == "window":
            self.window_s = None if value is None else float(value)
        elif name == "child_speed":
            if hasattr(self.child, "speed"):
                self.child.speed = float(value)  # type: ignore[arg-type]  # checked: a number
        elif name == "save_memory":
            self._save_memory(value)
        elif name == "load_memory":
            self._load_memory(value)
        elif name == "reset_memory":
            self._reset_memory()
        else:
            raise ValueError(f"unknown control {name!r}")
        self._emit(
            ControlApplied(name=name, value=value if not isinstance(value, Path) else str(value))
        )
