"""The kitchen page without a browser: its words, and who may teach."""

from __future__ import annotations

from typing import Any

from kitchen.session import KitchenConfig, KitchenSession, Ready, Reward, Tap
from kitchen.world import INITIAL_STATE
from supervisor_ui.kitchen import BrowserTeacher, KitchenApp
from supervisor_ui.kitchen.panels import bubble_html, describe_event, status_html


def _session(method: str) -> tuple[KitchenSession, BrowserTeacher]:
    t = BrowserTeacher()
    t.roles.connect(1)
    t.roles.take_over(1)
    s = KitchenSession(t, config=KitchenConfig(method=method), seed=2)  # type: ignore[arg-type]
    return s, t


def test_the_bubble_says_what_sophie_will_do_with_a_countdown() -> None:
    s, _ = _session("sparc")
    s.tick()
    v = s.view()
    assert v.window is not None and v.window.proposal is not None
    html = bubble_html(v)
    assert "Sophie will " in html and "st-fill" in html and f'data-wid="{v.window.id}"' in html
    assert "SPARC" in status_html(v) and "Inputs <b>0</b>" in status_html(v)


def test_the_irl_bubble_shows_doubt_and_what_to_reward() -> None:
    s, t = _session("irl")
    s.tick()
    assert "Sophie is unsure" in bubble_html(s.view())
    t.submit(Tap("bowl"))
    for _ in range(8):
        s.tick()
    assert "Reward her last action: pick up the bowl" in bubble_html(s.view())
    t.submit(Ready())
    s.tick()
    assert "Sophie bakes alone" in bubble_html(s.view()) or "Test over" in bubble_html(s.view())


def test_log_lines_name_refusals() -> None:
    ev: dict[str, Any] = {"type": "input", "kind": "reward", "value": 2, "result": "refused",
                          "reason": "a reward must be a number in [-1, 1], got 2"}  # fmt: skip
    assert (
        describe_event(ev) == "you: reward 2 refused: a reward must be a number in [-1, 1], got 2"
    )
    assert describe_event({"type": "window"}) is None


def test_only_the_teaching_browser_teaches_and_nobody_means_sophie_holds() -> None:
    t = BrowserTeacher()
    app = KitchenApp(t, method="irl", port=0)
    try:
        assert not t.attending
        t.roles.connect(7)
        t.roles.connect(8)
        assert not t.attending  # connecting never seats a browser
        t.roles.take_over(7)  # the seat button, pressed in page 7
        assert t.attending
        s = KitchenSession(t, config=KitchenConfig(method="irl"), seed=1)
        s.tick()
        s.tick()  # the page's teacher now has a view with the first window
        app.render()  # ... and the page has drawn it
        app.tap("bowl", 8)
        app.reward(8, 1.0)
        assert t.poll(s.view()) == []
        app.tap("bowl", 7)
        app.reward(7, -0.5)
        window = s.view().window
        assert window is not None
        assert t.poll(s.view()) == [Tap("bowl", window.id), Reward(-0.5, window.id)]
        t.roles.disconnect(7)
        assert not t.attending
        app.render()  # draws with nobody teaching, without error
    finally:
        app.stop()
    assert INITIAL_STATE.progress == 0


def test_the_kitchen_page_has_the_tablets_door() -> None:
    """A foreign web page, or a raw client without an Origin, gets no websocket to the kitchen's
    page (and so no seat); the page's own origin does."""
    import viser
    from websockets.exceptions import InvalidStatus
    from websockets.sync.client import connect

    app = KitchenApp(BrowserTeacher(), method="sparc", port=0)
    try:
        port = app.port

        def attempt(origin: str | None) -> Any:
            headers = {} if origin is None else {"Origin": origin}
            try:
                with connect(
                    f"ws://127.0.0.1:{port}/", subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
                    additional_headers=headers, origin=None, open_timeout=10,
                ):  # fmt: skip
                    return "open"
            except InvalidStatus as e:
                return e.response.status_code

        assert attempt("http://evil.example") == 403
        assert attempt(None) == 403
        assert attempt(f"http://127.0.0.1:{port}") == "open"
        assert app.door.refused and not app.teacher.attending
    finally:
        app.stop()
