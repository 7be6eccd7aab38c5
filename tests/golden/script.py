"""Sessions that go down every path the shipped scenarios leave alone, for the golden logs.

The shipped scenarios under their bots never pause, undo, remove a memory, touch the screen, hear
from a robot or resume after a crash. :class:`Script` does all of that at
fixed moments (beside the scenario's own bot, which goes on teaching), so that the byte-identical
log test (``tests/sandtray/test_golden_logs.py``) also holds the lines those paths write; the
resume case takes a session up again from its log mid-round, so it holds what the log readers
rebuild too. Everything here is driven by ticks, views and events: the same run every time.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from sandtray.contract import (
    Answers,
    ChildTouch,
    Command,
    Control,
    Respond,
    RobotReport,
    Seen,
    Select,
    Selecting,
    SessionView,
    Undo,
)
from sandtray.contract.events import AnyEvent, Executed


class Script:
    """A second supervisor, and the robot: a command at fixed ticks, a ``Seen`` for every proposal
    (its page confirms sight), and a report for every action the robot performs (every third one
    failing)."""

    confirms_sight = True

    def __init__(self) -> None:
        self.tick = 0
        self.proposals: list[int] = []
        self.seen: set[int] = set()
        self.reports: list[Command] = []
        self.executions = 0

    attending = True

    def observe(self, event: AnyEvent) -> None:
        if isinstance(event, Executed) and event.duration > 0:
            self.executions += 1
            ok = self.executions % 3 != 0
            self.reports.append(RobotReport(event.seq, ok, "" if ok else "arm blocked"))

    def poll(self, view: SessionView) -> Sequence[Command]:
        self.tick += 1
        out: list[Command] = []
        if self.tick % 7 == 0:  # the robot reports a little later than it could
            out += self.reports
            self.reports = []
        p = view.proposal
        if p is not None and p.id not in self.seen:
            self.seen.add(p.id)
            self.proposals.append(p.id)
            out.append(Seen(p.id))
            n = len(self.proposals)
            if n == 3:
                out.append(Respond(p.id, "remove"))
            elif n == 5:
                out.append(Respond(p.id, "cancel", marked=("why:robot_just_spoke",)))
            elif n == 7:
                out.append(Respond(p.id, "skip", marked=("gaze",)))
            elif n == 9:
                out.append(Seen(p.id))  # again: a page that reconnected
        alive = [a for a in view.animals if a in view.board.alive]
        out += self.at(self.tick, view, alive)
        return out

    def at(self, tick: int, view: SessionView, alive: list[str]) -> list[Command]:
        """The fixed commands of ``tick``."""
        script: dict[int, list[Command]] = {
            30: [Control("window", 3.0)],
            50: [Control("child_speed", 2.0)],
            70: [Control("pause")],
            71: [
                Answers("nasa_tlx", "round_1", {"mental": 40, "effort": 55}, score=47.5),
                Respond(1, "do_it"),  # paused: refused
            ],
            72: [Control("resume")],
            120: [Select("congratulate")],
            125: [Undo("congratulate")],
            130: [Undo("encourage")],  # not the last command: refused
            160: [ChildTouch(alive[0], 0.5, 0.3)] if alive else [],
            200: [Control("condition", "autonomous")],
            320: [Control("condition", "supervised")],
            400: [Selecting(True, hold_proposal=True)],
            420: [Selecting(False)],
            500: [Control("reset_memory")],
            560: [Select("no_such_action")],  # refused
            600: [RobotReport(10**6, True)],  # no such execution: refused
            700: [Control("window", None)],
            760: [Control("window", 2.0)],
            1100: [Control("next_round")],
        }
        return script.get(tick, [])


def scripted_session(folder: Path, *, mode: str, seed: int, stop_after: int | None = None) -> Any:
    """The default scenario (two rounds) with its bot and :class:`Script` (also its robot link),
    logging to ``folder/events.jsonl``; ``stop_after``: stop after that many ticks as if killed
    (the round interrupted first), else run to the end."""
    import sandtray

    scenario, path = sandtray.load_scenario("default")
    scenario = sandtray.with_overrides(scenario, seed=seed, learner_mode=mode, rounds=2)
    log = sandtray.EventLog(folder / "events.jsonl")
    from scenarios.catalog import build_web, make_supervisor

    script = Script()
    bot = make_supervisor(scenario, build_web(scenario))
    session = sandtray.build_session(
        scenario, scenario_file=path, log=log, supervisors=[bot, script]
    )
    session.robot_link = _Robot()
    session.start()
    ticks = 0
    while session.tick():
        ticks += 1
        if stop_after is not None and ticks >= stop_after:
            session.interrupt()
            break
    log.close()
    return session


class _Robot:
    """A robot bridge that is always there (the script reports for it)."""

    connected = True


def resumed_session(folder: Path, *, mode: str, seed: int) -> None:
    """:func:`scripted_session` killed mid-round, then taken up again from its log by the
    command line's resume (with the scenario's bot) and run to the end."""
    from sandtray.cli.resuming import resume_session
    from scenarios.catalog import build_web, make_supervisor

    scripted_session(folder, mode=mode, seed=seed, stop_after=450)
    import sandtray

    scenario, _ = sandtray.load_scenario("default")
    scenario = sandtray.with_overrides(scenario, seed=seed, learner_mode=mode, rounds=2)
    bot = make_supervisor(scenario, build_web(scenario))
    resumed = resume_session(folder, supervisors=[bot], fsync_every_s=None)
    try:
        resumed.session.run()
    finally:
        resumed.log.close()
        resumed.lock.release()
