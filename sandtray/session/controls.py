"""Commands: draining the queue and the supervisors' polls once a tick, dispatching each command,
and the session controls (pause, next round, condition, countdown window, child speed, memory).

A command that cannot be carried out is an ``error`` event naming it; it never stops the session.
"""

from __future__ import annotations

from pathlib import Path

from sandtray.contract import (
    Answers,
    ChildReady,
    ChildTouch,
    Command,
    Control,
    KnowledgeAnswers,
    Refusal,
    Respond,
    RobotReport,
    Seen,
    Select,
    Selecting,
    Undo,
    Waiting,
    check_condition,
    describe,
)
from sandtray.contract.events import (
    ControlApplied,
    ErrorNoted,
)
from sandtray.session.persistence import Persistence
from sandtray.supervision import Supervisor

#: Commands that come from the child's screen, not from a supervisor.
CHILD_COMMANDS = (ChildTouch, KnowledgeAnswers, ChildReady)
#: Why the game holds, for each thing it can wait for (:data:`~sandtray.contract.Waiting`).
HOLDS: dict[Waiting, str] = {
    "pre_test": "the child is taking the knowledge test before the game",
    "post_test": "the child is taking the knowledge test after the game",
    "child_ready": "the round starts when the child taps play",
    "child_screen": "the child's screen is gone; the round goes on when it is back",
}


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
        self._apply_each(commands, senders)

    def react(self) -> None:
        """Between two ticks, when the real-time runner is woken: the child's moves that arrived
        since the last tick, applied now, at the current time (supervisors that relay a child's
        screen hand them over with an ``urgent()`` of their own). A drop then reaches the game
        and the log at once instead of waiting for the next tick; no time passes and nothing
        else is polled. Only while the game plays."""
        if not self.started or self.finished or self.paused or self.waiting is not None:
            return
        commands: list[Command] = []
        senders: list[Supervisor | None] = []
        for sup in self.supervisors:
            take = getattr(sup, "urgent", None)
            if take is not None:
                got = take()
                commands.extend(got)
                senders += [sup] * len(got)
        self._apply_each(commands, senders)

    def _apply_each(self, commands: list[Command], senders: list[Supervisor | None]) -> None:
        for cmd, sender in zip(commands, senders, strict=True):
            try:
                self._apply(cmd)
            except (KeyError, ValueError, TypeError) as e:
                message = str(e).strip("'\"")
                child = isinstance(cmd, CHILD_COMMANDS)
                self._emit(
                    ErrorNoted(
                        source="child" if child else "supervisor",
                        command=describe(cmd),
                        message=message,
                    )
                )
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
        elif isinstance(cmd, KnowledgeAnswers):
            self._knowledge_answers(cmd)
        elif isinstance(cmd, ChildReady):
            self._child_ready(cmd)
        elif isinstance(cmd, Selecting):  # composing (or a question) may begin while paused
            self._composing(cmd)
        elif self.paused:
            raise ValueError("the session is paused; resume it first")
        elif self.waiting is not None:
            raise ValueError(f"the game holds: {HOLDS[self.waiting]}")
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
            if self._waiting in ("pre_test", "post_test"):
                raise Refusal("the child is taking the knowledge test; there is no round to end")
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
