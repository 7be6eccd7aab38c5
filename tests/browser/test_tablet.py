"""The tablet end to end: a real viser server, a real session, headless Chromium."""

from __future__ import annotations

import contextlib
from typing import Any

from supervisor_ui.gui.seat import SEAT_LABEL
from tests.browser.conftest import DESKTOP, TIMEOUT_S, Tablet, wait_until

#: What viser's page writes to the console for a press on a node with a drag handler: its scene
#: nodes call ``preventDefault`` in ``pointerdown``, which react-three-fiber listens to passively
#: (see docs/gui.md). Nothing of the tablet's own; the one console error a tap may cause.
VISER_DRAG_PRESS = "Unable to preventDefault inside passive event listener invocation."


def _bubble(page: Any) -> Any:
    return page.locator(".st-bubble").first


def _proposal_on_screen(t: Tablet, page: Any) -> dict[str, Any]:
    ev = wait_until(lambda: t.events("proposal"), what="a proposal")[0]
    page.locator(f'.st-bubble[data-pid="{ev["id"]}"]').wait_for(timeout=TIMEOUT_S * 1000)
    return ev


def test_page_loads_without_page_errors(make_tablet: Any, browser: Any) -> None:
    t = make_tablet(teach=None)
    page = t.open(browser)
    page.get_by_text("You are the supervisor").wait_for(timeout=TIMEOUT_S * 1000)
    for name in ("Cancel", "Not now", "Do it"):
        assert page.get_by_role("button", name=name).is_visible()
    t.shot(page, "tablet-empty")
    assert t.errors == []


def test_proposal_shows_sentence_rings_and_countdown(make_tablet: Any, browser: Any) -> None:
    t = make_tablet(window_s=30.0)
    page = t.open(browser)
    ev = _proposal_on_screen(t, page)
    assert ev["action"] == "move_close:eagle:mouse"
    bubble = _bubble(page)
    assert "Move the eagle close to the mouse" in bubble.inner_text()
    # the countdown bar is a CSS animation running towards zero
    fill = page.locator(".st-bubble .st-fill").first
    assert "animation" in (fill.get_attribute("style") or "")
    # rings around the proposal's items, and the arrow and ghost of the move
    board = t.app.board
    wait_until(lambda: board.items["eagle"].proposal_ring.visible and board.items["mouse"].proposal_ring.visible,
               what="rings on eagle and mouse")  # fmt: skip
    assert not board.items["wolf"].proposal_ring.visible
    assert board.ghost.visible
    assert page.get_by_role("button", name="Cancel").is_enabled()
    t.shot(page, "tablet-proposal")
    assert t.errors == []


def test_cancel_prevents_execution_and_logs_minus_one(make_tablet: Any, browser: Any) -> None:
    t = make_tablet(window_s=30.0)
    page = t.open(browser)
    ev = _proposal_on_screen(t, page)
    page.get_by_role("button", name="Cancel").click(timeout=TIMEOUT_S * 1000)
    reward = wait_until(
        lambda: t.events("reward", proposal=ev["id"]), what="the reward of the cancel"
    )[0]
    assert reward["reward"] == -1.0 and reward["source"] == "cancel"
    assert t.events("response", proposal=ev["id"])[0]["response"] == "cancel"
    page.get_by_text("Cancelled").wait_for(timeout=TIMEOUT_S * 1000)
    assert not t.events("execute", proposal=ev["id"])
    t.shot(page, "tablet-cancelled")
    assert t.errors == []


def test_countdown_left_alone_executes(make_tablet: Any, browser: Any) -> None:
    t = make_tablet(window_s=1.0)
    page = t.open(browser)
    ev = wait_until(lambda: t.events("proposal"), what="a proposal")[0]
    run = wait_until(
        lambda: t.events("execute", proposal=ev["id"]), what="the proposal to execute"
    )[0]
    assert run["source"] == "proposal" and run["action"] == "move_close:eagle:mouse"
    assert t.events("response", proposal=ev["id"])[0]["response"] == "none"
    assert t.events("reward", proposal=ev["id"])[0]["reward"] == 1.0
    page.get_by_text("No reaction: executing").wait_for(timeout=TIMEOUT_S * 1000)
    assert t.errors == []


def test_touch_tap_animal_then_target_commands_a_move(make_tablet: Any, browser: Any) -> None:
    t = make_tablet(teach=None)
    page = t.open(browser)  # tablet context: 1180x820, touch
    t.tap_item(page, "frog", lambda: t.events("selecting", active=True), "composing to start")
    page.get_by_text("now tap the item").wait_for(timeout=TIMEOUT_S * 1000)
    reward = t.tap_item(
        page, "dragonfly", lambda: t.events("reward", source="teacher"), "the teacher's move"
    )[0]
    assert reward["action"] == "move_close:frog:dragonfly"
    assert {"frog", "dragonfly"} <= set(reward["highlights"])
    mask = [False] * len(t.session.features)
    for i in reward["mask"]:
        mask[i] = True
    assert {"frog", "dragonfly"} <= set(t.session.features.items_of(mask))
    executed = wait_until(lambda: t.events("execute", source="teacher"), what="the move to run")
    assert executed[0]["action"] == "move_close:frog:dragonfly"
    t.shot(page, "tablet-teacher-move")
    assert t.errors == []


def test_second_browser_sees_the_same_board_and_observes(make_tablet: Any, browser: Any) -> None:
    t = make_tablet(window_s=None)
    first = t.open(browser)
    second = t.open(browser, context=DESKTOP)
    ev = _proposal_on_screen(t, first)
    second.locator(f'.st-bubble[data-pid="{ev["id"]}"]').wait_for(timeout=TIMEOUT_S * 1000)
    assert "Move the eagle close to the mouse" in _bubble(second).inner_text()
    second.get_by_text("Observing").first.wait_for(timeout=TIMEOUT_S * 1000)
    assert not second.get_by_role("button", name="Cancel").is_enabled()
    # the same board: every browser's scene holds each item where the session has it
    view = t.supervisor.view
    assert view is not None
    for page in (first, second):
        for item in ("eagle", "mouse", "wheat-2"):
            got = wait_until(lambda page=page, item=item: page.evaluate(
                "n => { const e = window.__viserMutable.nodePoseData[n]; return e ? e.position : null; }",
                f"/items/{item}",
            ), what=f"{item} in the browser")  # fmt: skip
            assert (
                abs(got[0] - view.board.positions[item][0]) < 1e-3
                and abs(got[1] - view.board.positions[item][1]) < 1e-3
            )
    t.shot(second, "observer")
    second.get_by_role("button", name=SEAT_LABEL).click(timeout=TIMEOUT_S * 1000)
    second.get_by_text("You are the supervisor").wait_for(timeout=TIMEOUT_S * 1000)
    first.get_by_text("Observing").first.wait_for(timeout=TIMEOUT_S * 1000)
    second.keyboard.press("n")  # desktop shortcut: Not now
    reward = wait_until(lambda: t.events("reward", proposal=ev["id"]), what="the not-now reward")[0]
    assert reward["source"] == "skip" and reward["action"] == "wait"
    assert t.errors == []


def test_a_tap_writes_no_console_error_but_viser_s_own_on_a_draggable_item(
    make_tablet: Any, browser: Any
) -> None:
    t = make_tablet(teach=None)
    page = t.open(browser)  # touch
    # the board plane (tappable, not draggable) and the panel's tabs, then one item
    page.touchscreen.tap(*t.screen_point(page, (0.5, 0.05)))
    page.get_by_role("tab", name="Session").tap(timeout=TIMEOUT_S * 1000)
    page.get_by_role("tab", name="Teach").tap(timeout=TIMEOUT_S * 1000)
    presses = 0
    while not t.events("selecting", active=True) and presses < 3:  # a first tap may be lost
        page.touchscreen.tap(*t.item_point(page, "frog"))
        presses += 1
        with contextlib.suppress(AssertionError):
            wait_until(lambda: t.events("selecting", active=True), timeout=6.0, what="the tap")
    assert t.events("selecting", active=True)
    # the messages come in order: by now the board's and the tabs' would have come too
    wait_until(lambda: len(t.console_errors) >= presses, timeout=5.0, what="console messages")
    assert t.console_errors == [VISER_DRAG_PRESS] * presses  # the item's, none for the rest
    page.mouse.click(*t.item_point(page, "frog"))  # the same with a mouse
    wait_until(lambda: len(t.console_errors) > presses, timeout=5.0, what="the click's message")
    assert t.console_errors == [VISER_DRAG_PRESS] * (presses + 1)
    assert t.errors == []
