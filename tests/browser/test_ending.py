"""The session's end on the tablet: the NASA-TLX is asked and saved, the summary stays on screen,
and the server stays up until the supervisor closes the session."""

from __future__ import annotations

from typing import Any

from tests.browser.conftest import TIMEOUT_S, answer_tlx, wait_until

MS = TIMEOUT_S * 1000


def test_the_questionnaire_is_saved_and_the_summary_stays_until_closed(
    make_tablet: Any, browser: Any, screen: dict[str, Any]
) -> None:
    from sandtray.contract import Control

    t = make_tablet(teach=None)
    page = t.open(browser, context=screen)  # seated before the end (a page loads in seconds)
    t.session.submit(Control("next_round"))  # the last round's end is the session's
    wait_until(lambda: t.events("session_end"), what="the session to end")
    page.get_by_text("Rate every scale: 6 of 6 left").wait_for(timeout=MS)
    assert page.get_by_role("button", name="Submit").is_disabled()  # untouched is no answer
    sliders = page.locator(".mantine-Modal-body .mantine-Slider-root")
    for i in range(6):
        box = sliders.nth(i).bounding_box()
        assert box is not None and box["height"] >= 44  # a touch target
    if screen.get("has_touch"):  # a tap on the track rates
        box = sliders.first.bounding_box()
        assert box is not None
        t.tap(page, box["x"] + 0.9 * box["width"], box["y"] + box["height"] / 2)
    else:  # with a mouse here, the keys (a click on the track does not move it in this browser)
        page.locator(".mantine-Modal-body [role=slider]").first.press("End")
    page.get_by_text("Rate every scale: 5 of 6 left").wait_for(timeout=MS)
    t.shot(page, f"tablet-tlx-{screen['viewport']['width']}")
    # six sliders moved quickly: what is saved is what the page showed and the person confirmed
    meant = answer_tlx(page, [-4, -6, -1, -8, 3, -4])
    saved = wait_until(lambda: t.events("questionnaire"), what="the answers in the log")[0]
    assert saved["name"] == "nasa_tlx" and saved["phase"] == "session_end"
    ratings = saved["answers"]
    assert ratings == meant
    assert saved["score"] == sum(ratings.values()) / 6
    page.get_by_text("Workload (raw NASA-TLX, session_end)").wait_for(timeout=MS)
    assert page.locator(".st-sum table tr").count() == 2  # the header and round 1
    assert not t.app.closed.is_set()  # the server stays up under the summary
    points = t.events("round_end")[0]["points"]
    status = page.locator(".st-status").first.inner_text()
    assert f"Points {points:.0f}" in status and "SESSION OVER" in status  # never stale
    assert page.get_by_text("Session over: the robot does nothing more").is_visible()
    t.shot(page, f"tablet-summary-{screen['viewport']['width']}")
    t.press(page, page.get_by_role("button", name="Close the session"))
    wait_until(t.app.closed.is_set, what="the session to be closed")
    assert t.errors == []


def test_a_page_not_seated_at_the_end_takes_the_seat_on_the_summary_and_answers(
    make_tablet: Any, browser: Any
) -> None:
    from sandtray.contract import Control
    from supervisor_ui.gui.seat import SEAT_LABEL

    t = make_tablet(teach=None)
    page = t.open(browser, seat=False)  # e.g. the tablet reconnected: it lost its seat
    t.session.submit(Control("next_round"))
    wait_until(lambda: t.events("session_end"), what="the session to end")
    summary = page.locator(".mantine-Modal-body")
    summary.get_by_text("The supervisor closes the session.").wait_for(timeout=MS)
    assert t.supervisor.roles.acting is None
    assert page.get_by_text("Rate every scale").count() == 0  # no seat, no questionnaire
    summary.get_by_role("button", name=SEAT_LABEL).click(timeout=MS)
    wait_until(lambda: t.supervisor.roles.acting == t.client_of(page), what="the seat")
    page.get_by_text("Rate every scale: 6 of 6 left").wait_for(timeout=MS)
    page.get_by_role("button", name="Close the session").wait_for(timeout=MS)
    assert not t.events("execute")  # the seat after the end lets the robot do nothing
    assert t.errors == []


def test_when_the_seat_moves_after_the_end_the_questionnaire_moves_with_it(
    make_tablet: Any, browser: Any
) -> None:
    from sandtray.contract import Control
    from supervisor_ui.gui.seat import SEAT_LABEL
    from tests.browser.conftest import DESKTOP

    t = make_tablet(teach=None)
    first = t.open(browser)
    second = t.open(browser, context=DESKTOP)  # an observer
    t.session.submit(Control("next_round"))
    first.get_by_text("Rate every scale: 6 of 6 left").wait_for(timeout=MS)
    summary = second.locator(".mantine-Modal-body")
    summary.get_by_text("The supervisor closes the session.").wait_for(timeout=MS)
    assert second.get_by_text("Rate every scale").count() == 0  # only the seated one is asked
    summary.get_by_role("button", name=SEAT_LABEL).click(timeout=MS)
    wait_until(lambda: t.supervisor.roles.acting == t.client_of(second), what="the seat")
    second.get_by_text("Rate every scale: 6 of 6 left").wait_for(timeout=MS)
    first.get_by_text("Rate every scale").wait_for(state="detached", timeout=MS)
    first.get_by_text("The supervisor closes the session.").wait_for(timeout=MS)
    assert not t.events("questionnaire") and t.errors == []


def test_rounds_are_told_and_a_withheld_proposal_says_so(make_tablet: Any, browser: Any) -> None:
    from sandtray.contract import Control
    from tests.browser.conftest import DESKTOP

    t = make_tablet(window_s=None, rounds=2)  # the proposal stays, however slow the pages are
    first = t.open(browser)
    second = t.open(browser, context=DESKTOP)  # an observer
    ev = wait_until(lambda: t.events("proposal"), what="a proposal")[0]
    second.locator(f'.st-bubble[data-pid="{ev["id"]}"]').wait_for(timeout=MS)
    first.context.close()  # the supervisor's tablet goes: nobody supervises
    t.pages.remove(first)
    second.get_by_text("Withheld: nobody supervises").wait_for(timeout=MS)
    assert "Runs by itself" not in second.locator(".st-bubble").first.inner_text()
    t.session.submit(Control("next_round"))
    second.locator(".st-course", has_text="Round 1 over").wait_for(timeout=MS)
    second.locator(".st-course", has_text="Round 2 of 2 starts").wait_for(timeout=MS)
    assert not t.events("execute")  # nothing ran with nobody watching
    assert t.errors == []
