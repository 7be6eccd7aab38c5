"""The pages' door: who may load a page of the platform and open its websocket, and that no other
page may frame it.

viser serves the page and the GUI's websocket on one port and has no authentication: any web page
open in the supervisor's browser (any Origin) and any local process could open that websocket.
:class:`Door` applies the API's rules (:mod:`sandtray.api.access`) to every HTTP request on the
tablet's port, before viser sees it:

* **token** (when set; always off loopback): the page's URL carries ``?token=...``; the page
  response sets it as an HttpOnly, SameSite=Strict cookie, which the page's own websocket upgrade
  then carries (viser's client drops the query string from the websocket URL). Refused: 401.
* **Host** (loopback, no token): the request must name this machine (``localhost``, 127.0.0.1,
  [::1]); a page that reached the port under another name came by DNS rebinding. Refused: 403.
* **Origin** on the websocket upgrade: the page's own origin only (``Origin`` equal to
  ``http(s)://`` + the ``Host`` the browser used). An upgrade with no ``Origin`` is refused too:
  browsers always send one, and the tablet has no non-browser clients (bots use the JSON API).
* **no framing**: every response, the page, its assets and every refusal, carries
  ``Content-Security-Policy: frame-ancestors 'none'`` and ``X-Frame-Options: DENY``
  (:data:`sandtray.api.access.NO_FRAMING`), so no other page can show it in a frame, invisible,
  under a button of its own.

Every viser page of the platform (the tablet, the kitchen page, the replay, any page added later)
is made by :func:`served_behind_door`, so it has all of the above without asking for it;
``tests/supervisor_ui/test_frame_refusal.py`` fails if a module builds a ``viser.ViserServer``
another way.

Why a private hook: viser 1.1.1 offers no way to see a request before its websocket opens. It starts
its server with ``websockets.asyncio.server.serve(..., process_request=viser_http_server)``, looked
up at call time on its own thread while ``ViserServer.__init__`` waits. :func:`guarded` replaces that
one public websockets function for the duration of the constructor, and only for viser's call (the
one whose ``process_request`` comes from ``viser.infra``), wrapping viser's ``process_request`` with
the door and adding the framing headers as its ``process_response``. If a viser release starts its
server another way, the hook is not called and :func:`guarded` raises :class:`DoorNotInstalled`:
the page refuses to start rather than run unguarded (``tests/supervisor_ui/test_tablet_door.py`` fails loudly too).
"""

from __future__ import annotations

import contextlib
import inspect
import logging
import secrets
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from http import HTTPStatus
from typing import Any, TypeVar
from urllib.parse import parse_qs, urlsplit

import viser
import websockets.asyncio.server as ws_server
from websockets.http11 import Request, Response

from sandtray.api.access import (
    check_token,
    host_header_is_loopback,
    is_loopback,
    refuse_framing,
    token_matches,
    token_of,
)

logger = logging.getLogger("sandtray.tablet")

#: The cookie that carries the token from the page to its websocket (one per port: cookies do not
#: tell ports apart, and two tablets on one machine have two tokens).
COOKIE = "sandtray_tablet"


def cookie_name(host_header: str) -> str:
    """The token cookie's name for the tablet reached as ``host_header`` (``COOKIE`` + its port)."""
    try:
        port = urlsplit(f"//{host_header}").port
    except ValueError:
        port = None
    return f"{COOKIE}_{port or 80}"


#: Keepalive of the GUI's websocket: a browser that stops answering pings (its network died) is
#: disconnected after about ``PING_INTERVAL_S + PING_TIMEOUT_S`` and loses the seat (viser: 20 + 20 s).
PING_INTERVAL_S = 2.0
PING_TIMEOUT_S = 5.0

_patch_lock = threading.Lock()
T = TypeVar("T")


class DoorNotInstalled(RuntimeError):
    """viser did not start its server the way :func:`guarded` hooks (a viser upgrade changed it)."""


@dataclass
class Door:
    """The rules for one tablet server (bound to ``host``; ``token`` required when set)."""

    host: str
    token: str | None = None
    refused: list[tuple[int, str]] = field(default_factory=list)
    """(HTTP status, reason) of every refused request (newest last, at most 100): for tests and logs."""

    def refusal(self, request: Request) -> tuple[HTTPStatus, str] | None:
        """Why ``request`` may not pass (status and one line), or None."""
        headers = request.headers
        hosts, origins = headers.get_all("Host"), headers.get_all("Origin")
        if len(hosts) != 1 or len(origins) > 1:
            return HTTPStatus.BAD_REQUEST, "a request has one Host header and at most one Origin"
        host_header = hosts[0]
        if self.token is not None:
            given = token_of(request.path, headers, cookie=cookie_name(host_header))
            if not token_matches(given, self.token):
                return (
                    HTTPStatus.UNAUTHORIZED,
                    "a token is required: open the URL that sandtray supervise printed "
                    "(http://HOST:PORT/?token=...)",
                )
        elif not host_header_is_loopback(host_header):
            return (
                HTTPStatus.FORBIDDEN,
                f"this tablet serves this machine only, not host {host_header!r}",
            )
        if headers.get("Upgrade", "").lower() == "websocket":
            origin = origins[0] if origins else None
            if origin is None:
                return (
                    HTTPStatus.FORBIDDEN,
                    "the tablet's websocket is for the tablet's own page (no Origin header)",
                )
            if not same_origin(origin, host_header):
                return (
                    HTTPStatus.FORBIDDEN,
                    f"origin {origin} is not the tablet's page (http://{host_header})",
                )
        return None

    def wrap(self, inner: Callable[..., Any] | None) -> Callable[[Any, Request], Any]:
        """viser's ``process_request`` behind the door."""

        def process_request(connection: Any, request: Request) -> Any:
            refusal = self.refusal(request)
            if refusal is not None:
                status, text = refusal
                self.refused.append((int(status), text))
                del self.refused[:-100]
                logger.warning("tablet: refused a request: %s", text)
                return connection.respond(status, text + "\n")
            response = inner(connection, request) if inner is not None else None
            if isinstance(response, Response) and self._token_in_query(request.path):
                name = cookie_name(request.headers.get("Host", ""))
                response.headers["Set-Cookie"] = (
                    f"{name}={self.token}; Path=/; HttpOnly; SameSite=Strict"
                )
            return response

        return process_request

    def _token_in_query(self, path: str) -> bool:
        if self.token is None:
            return False
        values = parse_qs(urlsplit(path).query).get("token")
        return values is not None and token_matches(values[0], self.token)

    def url(self, base: str) -> str:
        """The tablet's URL for a person to open (with the token when one is required)."""
        return base + (f"/?token={self.token}" if self.token else "")


def same_origin(origin: str, host_header: str) -> bool:
    """Whether a browser's ``Origin`` is the page served at ``host_header`` (scheme and host:port)."""
    try:
        parts = urlsplit(origin)
    except ValueError:
        return False
    return (
        parts.scheme in ("http", "https")
        and bool(host_header)
        and parts.netloc.lower() == host_header.lower()
    )


def _framing_refused(inner: Callable[..., Any] | None) -> Callable[..., Any]:
    """viser's ``process_response`` (if it ever has one), then the framing headers on the answer."""
    if inner is None:
        return refuse_framing

    async def process_response(connection: Any, request: Request, response: Response) -> Any:
        changed = inner(connection, request, response)
        if inspect.isawaitable(changed):
            changed = await changed
        return refuse_framing(connection, request, changed or response)

    return process_response


def guarded(door: Door, build: Callable[[], T]) -> T:
    """``build()`` (which constructs a ``viser.ViserServer``) with ``door`` in front of its server.

    Raises :class:`DoorNotInstalled` (after stopping what ``build`` started) if the hook was not used.
    """
    original = ws_server.serve
    installed = threading.Event()

    def serve(*args: Any, **kwargs: Any) -> Any:
        inner = kwargs.get("process_request")
        if getattr(inner, "__module__", "").startswith("viser.infra"):
            kwargs["process_request"] = door.wrap(inner)
            kwargs["process_response"] = _framing_refused(kwargs.get("process_response"))
            kwargs.setdefault("ping_interval", PING_INTERVAL_S)
            kwargs.setdefault("ping_timeout", PING_TIMEOUT_S)
            installed.set()
        return original(*args, **kwargs)

    with _patch_lock:
        ws_server.serve = serve  # type: ignore[assignment,misc]
        try:
            built = build()
        finally:
            ws_server.serve = original  # type: ignore[misc]
    if not installed.is_set():
        with contextlib.suppress(Exception):
            built.stop()  # type: ignore[attr-defined]
        raise DoorNotInstalled(
            "viser did not start its websocket server through websockets.asyncio.server.serve: "
            "the tablet cannot check tokens and origins with this viser version, so it does not start"
        )
    return built


def served_behind_door(host: str, port: int, token: str | None) -> tuple[Door, viser.ViserServer]:
    """A viser server on ``host:port`` with a :class:`Door` in front: the tablet's and every other
    page's way to serve (off loopback a token is made when none is given, so the printed URL is
    the only way in)."""
    if token is None and not is_loopback(host):
        token = secrets.token_urlsafe(18)
    door = Door(host, check_token(token))
    return door, guarded(door, lambda: viser.ViserServer(host=host, port=port, verbose=False))


def page_url(door: Door, server: viser.ViserServer) -> str:
    """The URL to print for a page served by ``served_behind_door`` (with its token, if any)."""
    host = server.get_host()
    shown = "localhost" if host in ("127.0.0.1", "::1", "localhost") else host
    return door.url(f"http://{shown}:{server.get_port()}")
