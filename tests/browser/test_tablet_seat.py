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
