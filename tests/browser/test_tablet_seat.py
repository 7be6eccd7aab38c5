"""The supervisor seat in a real browser: a page that connects observes; only its press seats it."""

from __future__ import annotations

import threading
import time
from typing import Any

from supervisor_ui.gui.seat import SEAT_LABEL
from tests.browser.conftest import TIMEOUT_S, wait_until


def test_a_page_that_only_connects_gets_no_seat_and_pressing_gives_it(
    make_tablet: Any, browser: Any
) -> None:
    t = make_tablet(window_s=1.0, proposal_gap_s=0.5)
    page = t.open(browser, seat=False)
    page.get_by_text("Nobody supervises").first.wait_for(timeout=TIMEOUT_S * 1000)
    assert t.supervisor.roles.acting is None and not t.supervisor.attending
    assert not page.get_by_role("button", name="Cancel").is_enabled()
    # several windows pass with the page open and rendered: the robot proposes nothing and runs
    # nothing of its own
    start = t.session.t
    deadline = time.monotonic() + 20
    while t.session.t < start + 4.0 and time.monotonic() < deadline:
        threading.Event().wait(0.05)
    assert t.session.t >= start + 4.0
    assert t.events("execute") == [] and t.events("proposal") == []
    t.shot(page, "seat-empty")
    client = t.client_of(page)
    t.take_seat(page, client)
    page.get_by_text("You are the supervisor").wait_for(timeout=TIMEOUT_S * 1000)
    assert page.get_by_role("button", name=SEAT_LABEL).is_hidden()
    ev = wait_until(lambda: t.events("proposal"), what="a proposal once seated")[0]
    wait_until(
        lambda: t.events("execute", proposal=ev["id"], source="proposal"),
        what="the proposal to run by itself once a supervisor is seated",
    )
    assert t.errors == []


#: Headless Chromium keeps every page visible and painting: a minimised window (CDP
#: ``Browser.setWindowBounds``), another tab in front (``Target.createTarget``) and
#: ``Page.setWebLifecycleState("frozen")`` all leave ``document.visibilityState`` at "visible"
#: (measured with Chromium 156). So the page is told it is hidden the way the browser would tell
#: it: its ``visibilityState`` (and ``hidden``) say so and a ``visibilitychange`` event fires.
HIDE_JS = """(hidden) => {
  for (const [name, value] of [['visibilityState', hidden ? 'hidden' : 'visible'],
                               ['hidden', hidden]]) {
    Object.defineProperty(document, name, {configurable: true, get: () => value});
  }
  document.dispatchEvent(new Event('visibilitychange'));
}"""


def test_a_seated_page_that_is_hidden_lets_nothing_of_the_robot_run_until_it_is_shown(
    make_tablet: Any, browser: Any
) -> None:
    t = make_tablet(window_s=1.0, proposal_gap_s=0.5)
    page = t.open(browser)
    wait_until(lambda: t.events("execute", source="proposal"), what="the robot to act, watched")

    def after(at: float, kind: str) -> list[dict[str, Any]]:
        return [e for e in t.events(kind) if e["t"] > at]

    def own_actions_shown_after(at: float) -> list[dict[str, Any]]:
        shown = {e["id"]: e["t"] for e in t.events("proposal")}
        return [e for e in t.events("execute", source="proposal") if shown[e["proposal"]] > at]

    hidden_at = t.session.t
    page.evaluate(HIDE_JS, True)
    lost = wait_until(lambda: after(hidden_at, "supervision_lost"), what="the robot to hold")[0]
    assert "hidden" in lost["reason"], lost
    assert lost["t"] - hidden_at <= 1.0  # at the page's next report, not after a timeout
    # several windows pass while it is hidden: nothing of the robot's own runs
    wait_until(lambda: t.session.t > lost["t"] + 3.0, what="several windows to pass")
    assert own_actions_shown_after(hidden_at) == []
    page.evaluate(HIDE_JS, False)
    wait_until(lambda: after(lost["t"], "supervision_resumed"), what="the page to be seen again")
    shown_at = t.session.t
    wait_until(lambda: own_actions_shown_after(shown_at), what="the robot to act again, watched")
    assert t.errors == []


def test_with_a_token_the_printed_url_opens_the_tablet_and_a_bare_one_does_not(
    make_tablet: Any, browser: Any
) -> None:
    t = make_tablet(token="a-token-of-24-characters")
    assert "?token=a-token-of-24-characters" in t.url
    page = t.open(browser)  # the printed URL: the page, then its websocket through the cookie
    page.get_by_text("You are the supervisor").wait_for(timeout=TIMEOUT_S * 1000)
    bare = browser.new_context().new_page()
    response = bare.goto(f"http://127.0.0.1:{t.app.port}/")
    assert response is not None and response.status == 401
    assert "token is required" in bare.content()
    bare.context.close()
    assert t.errors == []
