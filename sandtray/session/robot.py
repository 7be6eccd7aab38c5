"""Robot execution: one action at a time, at most one more queued behind it; with a robot link
(:class:`~sandtray.supervision.RobotLink`) the robot's report ends the action, otherwise its
nominal duration does. A move lands on the board only when the action completes."""

from __future__ import annotations

from dataclasses import dataclass

from sandtray.actions import RobotAction
from sandtray.child import RobotDeed
from sandtray.contract import Refusal, RobotReport
from sandtray.contract.events import (
    Executed,
    Rejected,
    RobotDone,
    RobotFailed,
)
from sandtray.contract.vocab import ExecuteSource
from sandtray.session.base import SessionBase


@dataclass
class _Running:
    action: RobotAction
    source: ExecuteSource
    ends_at: float
    destination: tuple[float, float] | None
    execution: int | None = None
    """``seq`` of the execute event when a linked robot performs it (its report ends the action)."""


class RobotExecution(SessionBase):
    """Part of :class:`~sandtray.session.Session`: executing actions and the robot's reports."""

    def _destination(self, action: RobotAction) -> tuple[float, float] | None:
        if not action.is_move:
            return None
        g = self.game
        positions = {
            n: (float(x), float(y)) for n, (x, y) in zip(g.names, g.positions, strict=True)
        }
        return self.catalogue.destination(action, positions)

    def _execute(
        self, action: RobotAction, *, source: ExecuteSource, proposal: int | None = None
    ) -> Executed | Rejected:
        """Start ``action``; its ``execute`` event (or the ``rejected`` one, for a dead animal),
        logged (its ``seq`` is its line's)."""
        dead = set(self._dead_animals()).intersection(action.items)
        if dead:
            rejected = Rejected(action=action.key, reason="dead animal", source=source)
            self._emit(rejected)
            return rejected
        destination = self._destination(action)
        utterance = self._speech.say(action) if action.kind != "wait" else ""
        link = self.robot_link
        linked = link is not None and link.connected and action.duration_s > 0
        executed = Executed(
            action=action.key,
            source=source,
            proposal=proposal,
            utterance=utterance,
            duration=action.duration_s,
            destination=None if destination is None else list(destination),
            performed_by="robot" if linked else None,  # a robot bridge does it
        )
        self._emit(executed)
        self.context.robot_acted(action.action_type, self.t)
        rhythm = self.config.mode.alone_rhythm
        if source == "autonomous" and rhythm != "immediate":
            # alone, keep the rhythm of supervision: an answer window after each action
            self._alone_next_t = round(self.t + action.duration_s + (self.window_s or 0.0), 9)
            if rhythm == "supervised_no_repeat":  # and the proposal gap a refusal cost
                again = round(self._alone_next_t + self.config.proposal_gap_s, 9)
                self._alone_repeat = (action.kind, again)
        self._state = None
        self._deeds.append(RobotDeed(action.kind, action.subject, action.target, self.t))
        self._running = _Running(action, source, round(self.t + action.duration_s, 9), destination)
        if linked:
            self._running.execution = executed.seq
            limit = action.duration_s + self.config.robot_timeout_s
            self._running.ends_at = round(self.t + limit, 9)
        if action.duration_s <= 0:
            self._finish_robot_action()
        return executed

    def _finish_robot_action(self) -> None:
        r = self._running
        if r is None:
            return
        if r.execution is not None:
            link = self.robot_link
            if link is None or not link.connected:
                self._running = None
                self._emit(
                    RobotFailed(
                        action=r.action.key, execution=r.execution, reason="robot disconnected"
                    )
                )
            elif self.t >= r.ends_at - 1e-9:
                self._running = None
                timeout = self.config.robot_timeout_s
                self._emit(
                    RobotFailed(
                        action=r.action.key,
                        execution=r.execution,
                        reason=f"timeout: the robot did not report within {timeout:g} s",
                    )
                )
            return
        if not self._robot_done_at(self.t):
            return
        self._running = None
        self._complete_robot_action(r)

    def _robot_done_at(self, t: float) -> bool:
        """Whether the action the robot performs (by its nominal duration) is over at ``t``."""
        r = self._running
        return r is not None and t >= r.ends_at - 1e-9

    def _complete_robot_action(self, r: _Running, *, took_s: float | None = None) -> None:
        if r.action.is_move and r.destination is not None and r.action.subject is not None:
            if self.game.is_alive(r.action.subject):
                self._state = None
                self._game_events(self.game.robot_move(r.action.subject, *r.destination))
            else:
                self._emit(RobotFailed(action=r.action.key, reason=f"{r.action.subject} died"))
                return
        self._emit(RobotDone(action=r.action.key, execution=r.execution, took_s=took_s))

    def _start_queued(self) -> None:
        if self._queued is None or self._running is not None:
            return
        action, _ = self._queued
        self._queued = None
        self._execute(action, source="teacher")

    def _robot_report(self, cmd: RobotReport) -> None:
        r = self._running
        if r is None or r.execution is None or r.execution != cmd.execution:
            current = "none" if r is None or r.execution is None else str(r.execution)
            raise Refusal(
                f"execution {cmd.execution} is not in progress (current: {current})",
                code="not_in_progress",
            )
        self._running = None
        if cmd.ok:
            self._complete_robot_action(r, took_s=cmd.took_s)
        else:
            self._emit(
                RobotFailed(
                    action=r.action.key,
                    execution=r.execution,
                    reason=f"robot: {cmd.reason or 'failed'}",
                )
            )
