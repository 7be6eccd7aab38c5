"""Commands: draining the queue and the supervisors' polls once a tick, dispatching each command,
and the session controls (pause, next round, condition, countdown window, child speed, memory).

A command that cannot be carried out is an ``error`` event naming it; it never stops the session.
"""

from __future__ import annotations

import queue
from pathlib import Path

from sandtray.session.persistence import Persistence
from sandtray.supervision import (
    CONDITIONS,
    Answers,
    ChildTouch,
    Command,
    Control,
    Respond,
    RobotReport,
    Seen,
    Select,
    Selecting,
    Undo,
)


class Controls(Persistence):
    """Part of :class:`~sandtray.session.Session`: applying commands and controls."""

    def _apply_commands(self) -> None:
        commands: list[Command] = []
        while True:
            try:
                commands.append(self.commands.get_nowait())
            except queue.Empty:
                break
        if self.supervisors:
            view = self.view()
            for sup in self.supervisors:
                commands.extend(sup.poll(view))
        for cmd in commands:
            try:
                self._apply(cmd)
            except (KeyError, ValueError, TypeError) as e:
                self._emit(
                    "error",
                    source="supervisor",
                    command=_describe(cmd),
                    message=str(e).strip("'\""),
                )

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
        name, value = cmd.name, cmd.value
        if name == "pause":
            self.paused = True
        elif name == "resume":
            self.paused = False
        elif name == "next_round":
            self._emit("control", name=name, value=value)
            self._end_round("next_round")
            return
        elif name == "condition":
            if value not in CONDITIONS:
                raise ValueError(f"unknown condition {value!r}; allowed: {', '.join(CONDITIONS)}")
            self.condition = value
            if value != "supervised" and self._pending is not None:
                self._withdraw("condition")
        elif name == "window":
            if value is not None and (not isinstance(value, int | float) or value <= 0):
                raise ValueError(
                    f"window must be a positive number of seconds or None (never), got {value!r}"
                )
            self.window_s = None if value is None else float(value)
        elif name == "child_speed":
            if not isinstance(value, int | float) or value <= 0:
                raise ValueError(f"child speed must be a positive number, got {value!r}")
            if hasattr(self.child, "speed"):
                self.child.speed = float(value)
        elif name == "save_memory":
            self._save_memory(value)
        elif name == "load_memory":
            self._load_memory(value)
        elif name == "reset_memory":
            self._reset_memory()
        else:
            raise ValueError(f"unknown control {name!r}")
        self._emit("control", name=name, value=value if not isinstance(value, Path) else str(value))


def _describe(cmd: object) -> str:
    return type(cmd).__name__ + repr(getattr(cmd, "__dict__", {}))
