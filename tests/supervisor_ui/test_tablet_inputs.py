"""The tablet's inputs and live-plot figures, in-process: a real ``TabletApp`` (its viser server on
a free port, no browser), and :class:`PlotStats` against :func:`sandtray.metrics.summarise`."""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import pytest

from partial_state import PartialStateLearner
from sandtray.build import build_session
from sandtray.contract import Command, Refusal, Respond, Selecting, SessionView
from sandtray.contract.events import AnyEvent, parse_events
from sandtray.eventlog import EventLog
from sandtray.foodweb import study_food_web
from sandtray.game import GameRules
from sandtray.metrics import is_intervention, summarise
from sandtray.session import Session, SessionConfig
from scenarios.schema import RoundsConfig, Scenario
from supervisor_ui.gui import GuiSupervisor, TabletApp
from supervisor_ui.gui.plot_stats import PLOT_EVERY_S, PlotStats
from tests.doubles import CATALOGUE, FEATURES, WEB, StillChild, event


@pytest.fixture
def app() -> Iterator[TabletApp]:
    tablet = TabletApp(study_food_web(), supervisor=GuiSupervisor(), port=0)
    yield tablet
    tablet.stop()


def _queued(app: TabletApp) -> list[Command]:
    out: list[Command] = []
    while not app.supervisor._commands.empty():
        out.append(app.supervisor._commands.get_nowait()[0])
    return out


def test_every_input_of_a_browser_not_in_the_seat_does_nothing(app: TabletApp) -> None:
    roles = app.supervisor.roles
    roles.connect(1)
    roles.connect(2)
    roles.take_over(1)
    observer = 2
    app.press(observer, "congratulate")
    app.tap_item(observer, "frog", None)
    app.tap_board(observer, 0.5, 0.05)
    app.drag(observer, "frog", "start", (0.2, 0.2))
    app.clear(observer)
    app.send_control(observer, "pause")
    app.respond(observer, "cancel", pressed=1)
    app.toggle_reason(observer, "robot_just_spoke", pressed=1)
    app.hotkey(observer, "cancel", pressed=None)
    app.confirm_remove(observer, pressed=1)
    app.undo(observer)
    app.set_mark_features(observer, True)
    assert _queued(app) == [] and app.controls.mark_features is False
    app.send_control(1, "pause")  # the seated one's does
    app.set_mark_features(1, True)
    assert [type(c).__name__ for c in _queued(app)] == ["Control"]
    assert app.controls.mark_features is True


def test_a_reason_marks_only_the_proposal_the_seated_page_showed(app: TabletApp) -> None:
    roles = app.supervisor.roles
    roles.connect(1)
    roles.connect(2)
    roles.take_over(1)
    app.supervisor.observe(_PROPOSAL)
    app.toggle_reason(2, "robot_just_spoke", pressed=5)  # an observer
    app.toggle_reason(1, "robot_just_spoke", pressed=4)  # a press meant for an ended proposal
    assert _queued(app) == [] and app.controls.reasons_for(5) == frozenset()
    outcome = app.supervisor.tracker.outcome
    assert outcome is not None and outcome.text.startswith("Too late")
    app.toggle_reason(1, "robot_just_spoke", pressed=5)
    assert _queued(app) == [Selecting(True, hold_proposal=True)]
    assert app.controls.reasons_for(5) == {"robot_just_spoke"}
    app.supervisor.observe(event("response", 2.0, proposal=5, response="withdrawn"))
    app.render()  # the proposal ended: its reason is forgotten and the hold ends
    assert _queued(app) == [Selecting(False)] and app.controls.composition is None


_PROPOSAL = event(
    "proposal", 1.0, id=5, action="move_close:eagle:mouse",
    sentence="Move the eagle close to the mouse", destination=[0.6, 0.4],
    highlights=["eagle", "mouse"], similarity=0.9, expected_reward=0.8, deadline=3.0,
    supervised=True,
)  # fmt: skip


def _logged(tmp_path: Path) -> list[dict[str, Any]]:
    scenario = Scenario(name="plots", seed=4, rounds=RoundsConfig(count=2, max_duration_s=40.0))
    log = EventLog(tmp_path / "events.jsonl")
    build_session(scenario, log=log).run()  # the expert bot supervises
    log.close()
    return list(log.events)


def test_the_plots_count_what_the_summary_counts(tmp_path: Path) -> None:
    events = _logged(tmp_path)
    stats = PlotStats()
    times = [stats.absorb(ev) for ev in parse_events(events)]
    assert times == sorted(times)  # session time runs on over the rounds
    rounds = summarise(events)["rounds"]
    assert len(rounds) == 2
    total = sum(r["duration_s"] for r in rounds)
    assert times[-1] == pytest.approx(total)
    assert len(stats.points) == int(total // PLOT_EVERY_S)
    # an intervention is the summary's intervention
    counted = sum(is_intervention(e) for e in parse_events(events) if e.round > 0)
    assert counted == sum(r["interventions"] for r in rounds) > 0
    x, _ = stats.data(until=total / 2)[0]
    assert len(x) == int(total / 2 // PLOT_EVERY_S) and x[-1] <= total / 2 / 60.0


def test_acceptance_is_over_the_last_ten_decided_and_interventions_over_the_last_minute() -> None:
    def response(t: float, r: str, rnd: int = 1) -> AnyEvent:
        return event("response", t, round=rnd, response=r)

    stats = PlotStats()
    stats.absorb(event("round_start", 0.0, round=1))
    for k in range(10):  # ten cancels, then ten that ran
        stats.absorb(response(0.1 * k, "cancel"))
    stats.absorb(response(1.5, "withheld"))  # not decided by anyone: not counted
    for k in range(10):
        stats.absorb(response(2.0 + 0.1 * k, "none"))
    stats.absorb(event("reward", 3.5, source="teacher"))
    stats.absorb(event("reward", 3.6, source="cancel"))  # not a command
    stats.absorb(event("round_end", 4.0))
    stats.absorb(event("round_start", 0.0, round=2))
    assert stats.session_time(1.0) == pytest.approx(5.0)  # round 2 starts after round 1's 4 s
    stats.advance(5.0)
    minutes, ratio, per_min = stats.points[-1]
    assert minutes == pytest.approx(5.0 / 60.0)
    assert ratio == 1.0  # the last ten decided all ran
    assert per_min == pytest.approx(11 / (5.0 / 60.0))  # ten cancels and a command in 5 s
    stats.advance(70.0)  # a quiet board: the minute slides past them
    assert stats.points[-1][2] == 0.0 and stats.points[-1][1] == 1.0


class _Remote:
    """A second supervisor beside the tablet (as the API's hub is for a remote one): it sends
    what ``sent`` holds and hears of its own refused commands."""

    attending = True

    def __init__(self) -> None:
        self.sent: list[Command] = []
        self.refusals: list[Refusal] = []

    def observe(self, event: Mapping[str, Any]) -> None:
        pass

    def poll(self, view: SessionView) -> Sequence[Command]:
        out, self.sent = self.sent, []
        return out

    def refused(self, command: Command, refusal: Refusal) -> None:
        self.refusals.append(refusal)


def test_a_late_press_is_too_late_only_on_the_page_that_pressed(tmp_path: Path) -> None:
    sup, remote = GuiSupervisor(), _Remote()
    log = EventLog(tmp_path / "events.jsonl")
    learner = PartialStateLearner(len(FEATURES), len(CATALOGUE))
    session = Session(web=WEB, rules=GameRules(), child=StillChild(), learner=learner,
                      supervisors=[sup, remote], config=SessionConfig(rounds=1), seed=3, log=log)  # fmt: skip
    app = TabletApp(WEB, supervisor=sup, port=0)
    try:
        session.start()
        remote.sent = [Respond(4, "cancel")]  # no proposal on screen: refused as late
        session.tick()
        app.render()
        assert [r.code for r in remote.refusals] == ["not_on_screen"]
        assert sup.tracker.outcome is None  # someone else's press: nothing on this page
        sup.submit(Respond(7, "do_it"))
        session.tick()
        app.render()
        outcome = sup.tracker.outcome
        assert outcome is not None and outcome.text.startswith("Too late")
        assert len(remote.refusals) == 1
        assert [e["message"] for e in log.events if e["type"] == "error"] == [
            "proposal 4 is not on screen (current: none)",
            "proposal 7 is not on screen (current: none)",
        ]
    finally:
        app.stop()
        log.close()
