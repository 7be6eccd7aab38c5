"""The seat's sign of life is the page being seen, in-process: what a page's reports make of the
seated page, and what the session does and logs when it is not seen. (The real page, hidden and
frozen in a browser, is in tests/browser/test_tablet_seat.py.)"""

from __future__ import annotations

import json

from supervisor_ui.gui import GuiSupervisor
from supervisor_ui.gui.pagescript import Life, parse_report
from supervisor_ui.gui.presence import STALE_S, Presence
from tests.api.conftest import taught_session
from tests.sandtray.conftest import events


def life(
    *,
    visible: bool,
    focused: bool,
    frames: int,
    width: float = 1180.0,
    height: float = 820.0,
    framed: bool = False,
) -> Life:
    """A ``life`` report of a tablet-sized page, as the page script sends it."""
    return Life(frames, visible, focused, 0.0, width, height, framed)


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _presence(seated: int | None = 1) -> tuple[Presence, Clock]:
    clock = Clock()
    return Presence(lambda: seated, clock=clock), clock


def test_a_seated_page_is_seen_while_it_is_visible_and_paints() -> None:
    presence, _ = _presence()
    assert presence.unseen() == "the supervisor's page has not said that it is seen"
    presence.life(1, life(visible=True, focused=True, frames=10))
    assert presence.unseen() is None and presence.beats == 1
    presence.life(1, life(visible=True, focused=False, frames=14))
    assert presence.beats == 2 and presence.unseen() is None  # focus does not hold the robot
    assert presence.focused(1) is False
    presence.life(2, life(visible=True, focused=True, frames=99))  # an observer's page
    presence.life(2, life(visible=True, focused=True, frames=120))
    assert presence.beats == 2


def test_a_hidden_or_stalled_seated_page_is_not_seen_and_gives_no_sign_of_life() -> None:
    presence, clock = _presence()
    presence.life(1, life(visible=True, focused=True, frames=1))
    presence.life(1, life(visible=False, focused=False, frames=2))
    assert presence.beats == 1 and "hidden" in (presence.unseen() or "")
    presence.life(1, life(visible=True, focused=True, frames=3))
    assert presence.unseen() is None and presence.beats == 2
    for _ in range(5):  # the same frame count again and again: frozen, asleep
        clock.now += STALE_S / 4
        presence.life(1, life(visible=True, focused=True, frames=3))
    assert presence.beats == 6 and "painted nothing" in (presence.unseen() or "")  # 3 s of them
    presence.left(1)
    assert presence.unseen() == "the supervisor's page has not said that it is seen"


def test_a_framed_or_sizeless_seated_page_is_not_seen() -> None:
    presence, _ = _presence()
    presence.life(1, life(visible=True, focused=True, frames=1, framed=True))
    assert "inside another page" in (presence.unseen() or "") and presence.beats == 0
    presence.life(1, life(visible=True, focused=True, frames=2, width=0.0, height=0.0))
    assert "no size" in (presence.unseen() or "") and presence.beats == 0
    presence.life(1, life(visible=True, focused=True, frames=3))
    assert presence.unseen() is None and presence.beats == 1


def test_what_the_page_script_says_of_being_seen_is_read_strictly() -> None:
    def line(**fields: object) -> str:
        base = {"kind": "life", "at": 1.0, "frames": 5, "visible": True, "focused": True,
                "width": 800, "height": 600}  # fmt: skip
        return json.dumps({**base, **fields})

    seen = parse_report(line())
    assert isinstance(seen, Life) and seen.visible and not seen.framed
    for text, why in ((line(visible="yes"), "hidden"), (line(framed=1), "inside another page"),
                      (line(framed="no"), "inside another page")):  # fmt: skip
        presence, _ = _presence()
        report = parse_report(text)
        assert isinstance(report, Life)
        presence.life(1, report)
        assert why in (presence.unseen() or ""), text
    assert parse_report(line(frames="many")) is None


def test_the_session_holds_and_says_why_while_the_seated_page_is_hidden() -> None:
    presence, _ = _presence(seated=None)
    sup = GuiSupervisor()
    sup.presence = presence
    presence.seated = lambda: sup.roles.acting
    sup.roles.connect(7)
    sup.roles.take_over(7)
    session = taught_session(supervisors=[sup], window_s=1.0)
    session.start()
    frames = 0

    def page(*, visible: bool) -> None:
        nonlocal frames
        frames += 1
        presence.life(7, life(visible=visible, focused=True, frames=frames))

    for _ in range(80):  # seen: the robot proposes and its proposals run
        page(visible=True)
        session.tick()
    assert [e for e in events(session, "execute") if e["source"] == "proposal"]
    page(visible=False)
    hidden_at = session.t
    for _ in range(80):
        page(visible=False)
        session.tick()
    lost = [e for e in events(session, "supervision_lost") if e["t"] >= hidden_at]
    assert lost and "hidden" in lost[0]["reason"] and lost[0]["t"] - hidden_at < 0.2
    shown = {e["id"]: e["t"] for e in events(session, "proposal")}
    assert not [
        e
        for e in events(session, "execute")
        if e["source"] == "proposal" and shown[e["proposal"]] >= hidden_at
    ]
    assert not [e for e in events(session, "proposal") if e["t"] > hidden_at]


def test_sophie_attends_only_while_the_seated_kitchen_page_is_seen() -> None:
    from supervisor_ui.kitchen.app import BrowserTeacher

    teacher = BrowserTeacher()
    presence, _ = _presence(seated=None)
    presence.seated = lambda: teacher.roles.acting
    teacher.presence = presence
    teacher.roles.connect(3)
    teacher.roles.take_over(3)
    assert not teacher.attending  # seated, but its page has not said it is seen
    presence.life(3, life(visible=True, focused=True, frames=1))
    assert teacher.attending
    presence.life(3, life(visible=False, focused=False, frames=2))
    assert not teacher.attending
