"""Every answer is the answer to what the supervisor saw, and the supervisor always gets the full
window: a real server, a real session, headless Chromium."""

from __future__ import annotations

from typing import Any

import pytest

from sandtray.contract import Control
from supervisor_ui.gui import app as app_module
from supervisor_ui.gui.client_panel import ClientPanel
from tests.browser.conftest import TIMEOUT_S, VIEWPORTS, Tablet, wait_until


def _shown(t: Tablet, page: Any, index: int = 0) -> dict[str, Any]:
    """The ``index``-th proposal, once its bubble is on the page and its countdown runs."""
    ev = wait_until(lambda: t.events("proposal")[index:], what="a proposal")[0]
    page.locator(f'.st-bubble[data-pid="{ev["id"]}"]').wait_for(timeout=TIMEOUT_S * 1000)
    return ev


def test_a_late_press_answers_nothing_else_and_says_so(
    make_tablet: Any, browser: Any, monkeypatch: pytest.MonkeyPatch, screen: dict[str, Any]
) -> None:
    draw = ClientPanel.update
    frozen: list[bool] = []

    def lagging(panel: ClientPanel, frame: Any, app: Any) -> None:
        """Once the page shows a proposal, it lags behind (installed before the page opens)."""
        if not frozen:
            draw(panel, frame, app)
            if panel.answers_pid is not None:
                frozen.append(True)

    monkeypatch.setattr(ClientPanel, "update", lagging)
    t = make_tablet(window_s=1.5)
    page = t.open(browser, context=screen)
    first = wait_until(lambda: t.events("proposal"), what="a proposal")[0]
    wait_until(lambda: t.events("countdown_started", proposal=first["id"]), what="its countdown")
    wait_until(lambda: t.events("response", proposal=first["id"], response="none"),
               what="the first proposal to run by itself")  # fmt: skip
    second = wait_until(lambda: t.events("proposal")[1:], what="a second proposal")[0]
    assert not t.events("countdown_started", proposal=second["id"])  # not on the page yet
    t.press(page, page.get_by_role("button", name="Do it"))  # meant for the first
    wait_until(lambda: (o := t.supervisor.tracker.outcome) is not None and "Too late" in o.text,
               what="the press to be refused")  # fmt: skip
    monkeypatch.setattr(ClientPanel, "update", draw)  # the page catches up
    page.locator(".st-outcome", has_text="Too late: it already ran").wait_for(
        timeout=TIMEOUT_S * 1000
    )
    page.locator(f'.st-bubble[data-pid="{second["id"]}"]').wait_for(timeout=TIMEOUT_S * 1000)
    assert not t.events("response", proposal=second["id"])
    assert not t.events("reward", proposal=second["id"])
    assert not t.events("error")
    t.shot(page, "tablet-too-late")
    assert t.errors == []


def test_after_a_reconnect_nothing_runs_before_a_full_window(
    make_tablet: Any, browser: Any, screen: dict[str, Any]
) -> None:
    window = 5.0
    t = make_tablet(window_s=window)
    page = t.open(browser, context=screen)
    first = _shown(t, page)
    wait_until(lambda: t.events("countdown_started", proposal=first["id"]), what="its countdown")
    page.context.close()  # every page closes: nobody supervises
    t.pages.clear()
    wait_until(lambda: t.events("supervision_lost"), what="the robot to hold")
    t.open(browser, context=screen)  # the tablet comes back before the first deadline
    resumed = wait_until(lambda: t.events("supervision_resumed"), what="supervision to resume")[0]
    answer = wait_until(lambda: t.events("response", proposal=first["id"]),
                        timeout=window + TIMEOUT_S, what="the proposal to end")[0]  # fmt: skip
    if answer["response"] == "none":  # it ran by itself: a full window after the page came back
        run = wait_until(lambda: t.events("execute", proposal=first["id"]), what="it to run")[0]
        assert run["t"] >= resumed["t"] + window - 0.11
        again = t.events("countdown_started", proposal=first["id"])
        assert len(again) == 2 and again[1]["t"] >= resumed["t"] - 1e-9
    else:  # its window ended while nobody watched: held, never executed
        assert answer["response"] == "withheld" and not t.events("execute")
    assert t.errors == []


def test_a_proposal_counts_down_only_once_the_page_shows_it(make_tablet: Any, browser: Any) -> None:
    t = make_tablet(window_s=1.0)
    t.open(browser)
    first = wait_until(lambda: t.events("proposal"), what="a proposal")[0]
    assert first["deadline"] is None and first["awaits_sight"]
    started = wait_until(lambda: t.events("countdown_started", proposal=first["id"]),
                         what="the page to show it")[0]  # fmt: skip
    run = wait_until(lambda: t.events("execute", proposal=first["id"]), what="it to run")[0]
    assert run["t"] >= started["t"] + 1.0 - 1e-9
    assert t.errors == []


def _at(page: Any, name: str = "Cancel") -> tuple[int, int]:
    box = page.get_by_role("button", name=name, exact=True).bounding_box()
    assert box is not None
    return round(box["x"]), round(box["y"])


@pytest.mark.parametrize("name", ["portrait", "landscape"])
def test_the_answer_buttons_stay_put_while_they_are_live(
    make_tablet: Any, browser: Any, monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    monkeypatch.setattr(app_module, "COURSE_SHOWN_S", 1.0)
    t = make_tablet(window_s=None, rounds=2, proposal_gap_s=0.5)  # proposals stay on screen
    page = t.open(browser, context=VIEWPORTS[name])
    _shown(t, page)
    t.session.submit(Control("next_round"))  # its end and the next start are told above the card
    page.locator(".st-course", has_text="Round 2 of 2 starts").wait_for(timeout=TIMEOUT_S * 1000)
    second = wait_until(lambda: [e for e in t.events("proposal") if e["round"] == 2],
                        what="a proposal in round 2")[0]  # fmt: skip
    page.locator(f'.st-bubble[data-pid="{second["id"]}"]').wait_for(timeout=TIMEOUT_S * 1000)
    at = _at(page)
    page.wait_for_timeout(2000)  # the banners' time is over while the proposal is live
    assert _at(page) == at
    # a command: it can be undone for a while, and the next proposal comes meanwhile
    t.tap_item(page, "frog", lambda: t.events("selecting", active=True), "composing to start")
    t.tap_item(page, "fly", lambda: t.events("reward", source="teacher"), "the teacher's move")
    undo = page.get_by_role("button", name="Undo: Move the frog close to the fly")
    undo.wait_for(timeout=TIMEOUT_S * 1000)
    third = wait_until(lambda: [e for e in t.events("proposal") if e["id"] > second["id"]],
                       what="the next proposal")[0]  # fmt: skip
    page.locator(f'.st-bubble[data-pid="{third["id"]}"]').wait_for(timeout=TIMEOUT_S * 1000)
    assert undo.is_enabled()  # it came while the command could still be undone
    at = _at(page)
    undo.wait_for(state="hidden", timeout=TIMEOUT_S * 1000)  # the undo's time is over
    page.wait_for_timeout(300)
    assert _at(page) == at  # nothing moved
    assert not t.events("response", proposal=third["id"])
    assert t.errors == []


@pytest.mark.parametrize("name", ["portrait", "landscape"])
def test_the_card_keeps_its_height_from_idle_to_a_proposal(
    make_tablet: Any, browser: Any, name: str
) -> None:
    """A sentence that wraps must not push the answer buttons down: a tap aimed at Cancel as a
    proposal appears lands on Cancel, not on the button below it."""
    t = make_tablet(window_s=None)
    page = t.open(browser, context=VIEWPORTS[name])
    card = page.locator(".st-bubble").first
    idle = wait_until(card.bounding_box, what="the idle card on screen")
    _shown(t, page)
    shown = wait_until(card.bounding_box, what="the proposal's card on screen")
    assert (shown["y"], shown["height"]) == (idle["y"], idle["height"])
    assert t.errors == []
