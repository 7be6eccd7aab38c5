"""Clickjacking, in a real browser: a page on another local port frames the tablet, invisible, so
that a click on its own button would land on *Take the supervisor seat*. The browser refuses the
frame (the tablet's ``frame-ancestors 'none'``): no page loads in it, no websocket opens, no seat."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import pytest

from tests.browser.conftest import TABLET, TIMEOUT_S


@pytest.fixture
def framing_site() -> Iterator[ThreadingHTTPServer]:
    """Another web page on this machine (its own port): it serves whatever ``server.page`` holds."""

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            body = self.server.page.encode()  # type: ignore[attr-defined]
            self.send_response(200)
            self.send_header("Content-Type", "text/html")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args: Any) -> None:
            return None

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield server
    server.shutdown()
    server.server_close()


def test_a_page_elsewhere_cannot_frame_the_tablet(
    make_tablet: Any, browser: Any, framing_site: ThreadingHTTPServer
) -> None:
    t = make_tablet(window_s=1.0, proposal_gap_s=0.5)
    tablet = f"http://localhost:{t.app.port}/"
    framing_site.page = (  # type: ignore[attr-defined]
        "<html><body><button style='position:absolute;left:900px;top:60px'>Win a prize</button>"
        f"<iframe src='{tablet}' style='opacity:0;position:absolute;left:0;top:0;"
        "width:1180px;height:820px;border:0' onload='document.body.dataset.framed=1'>"
        "</iframe></body></html>"
    )
    ctx = browser.new_context(**TABLET)
    try:
        page = ctx.new_page()
        page.goto(f"http://localhost:{framing_site.server_address[1]}/")
        page.wait_for_function(
            "() => document.body.dataset.framed === '1'", timeout=TIMEOUT_S * 1000
        )
        frame = next(f for f in page.frames if f is not page.main_frame)
        # the frame holds the browser's error page, not the tablet: nothing of it was shown
        assert not frame.url.startswith(tablet), f"the tablet loaded in a frame ({frame.url})"
        assert frame.locator("canvas").count() == 0
        assert t.app.server.get_clients() == {}
        assert t.supervisor.roles.acting is None
    finally:
        ctx.close()
