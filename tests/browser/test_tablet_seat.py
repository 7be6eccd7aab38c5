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


def test_a_seated_page_that_stops_answering_pings_lets_nothing_of_the_robot_run(
    make_tablet: Any, browser: Any
) -> None:
    t = make_tablet(window_s=1.0, proposal_gap_s=0.5)
    page = t.open(browser)
    client = t.client_of(page)
    pulse = t.app.pulse
    connection = pulse.connection_of(client)
    assert connection is not None, "the door and viser no longer agree on the page's websocket"
    beats = pulse.beats
    wait_until(lambda: pulse.beats >= beats + 3, what="the seated page to answer pings")
    wait_until(lambda: t.events("execute", source="proposal"), what="the robot to act, watched")
    # the page's network goes silent: the server reads nothing more from it (no pongs)
    loop = pulse._loop
    assert loop is not None
    loop.call_soon_threadsafe(connection.transport.pause_reading)
    silent_at = t.session.t
    lost = wait_until(
        lambda: [e for e in t.events("supervision_lost") if e["t"] > silent_at],
        what="the interlock to notice the silence",
    )[0]
    assert "sign of life" in lost["reason"]
    assert lost["t"] - silent_at <= 3.0 + 0.6
    shown = {e["id"]: e["t"] for e in t.events("proposal")}
    assert not [
        e for e in t.events("execute", source="proposal") if shown[e["proposal"]] > silent_at
    ]
    loop.call_soon_threadsafe(connection.transport.resume_reading)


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
