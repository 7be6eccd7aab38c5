"""Who may connect: loopback addresses, tokens and browser origins.

The one definition of these rules, shared by the websocket API (:mod:`sandtray.api.server`) and the
tablet GUI's door (:mod:`supervisor_ui.gui.door`), so the two servers protect themselves the same
way. Every comparison of a secret is constant-time.
"""

from __future__ import annotations

import hmac
import ipaddress
from collections.abc import Mapping
from http.cookies import CookieError, SimpleCookie
from typing import Any
from urllib.parse import parse_qs, urlsplit

from websockets.datastructures import Headers
from websockets.http11 import Response

#: Headers on every HTTP response of every server of the platform: no page of it may be shown inside
#: another page's frame. A page that could frame the tablet (at opacity 0, under its own button)
#: would let a click meant for something else take the supervisor seat, and the robot would then act
#: with nobody watching it (clickjacking). ``frame-ancestors`` is the standard; ``X-Frame-Options``
#: is for browsers older than it.
NO_FRAMING: Mapping[str, str] = {
    "Content-Security-Policy": "frame-ancestors 'none'",
    "X-Frame-Options": "DENY",
}

#: Shorter tokens are refused: a token is the only barrier once a server is reachable from a network.
MIN_TOKEN_LENGTH = 16


def is_loopback(host: str) -> bool:
    """Whether ``host`` (an address or ``localhost``) is this machine only."""
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def origin_is_loopback(origin: str) -> bool:
    """Whether a browser ``Origin`` is a page served from this machine."""
    try:
        host = urlsplit(origin).hostname
    except ValueError:
        return False
    return host is not None and is_loopback(host)


def host_header_is_loopback(host_header: str) -> bool:
    """Whether an HTTP ``Host`` header names this machine (``localhost:8080``, ``[::1]:80``...).

    A page that reached a loopback server under another name got there by DNS rebinding."""
    try:
        host = urlsplit(f"//{host_header}").hostname
    except ValueError:
        return False
    return host is not None and is_loopback(host)


def token_of(path: str, headers: Headers, *, cookie: str | None = None) -> str | None:
    """The token a request carries: ``Authorization: Bearer``, ``?token=`` or the cookie ``cookie``."""
    auth = headers.get("Authorization")
    if auth is not None and auth.startswith("Bearer "):
        return auth[len("Bearer ") :].strip()
    try:
        values = parse_qs(urlsplit(path).query).get("token")
    except ValueError:
        values = None
    if values:
        return values[0]
    if cookie is not None:
        for raw in headers.get_all("Cookie"):
            jar: SimpleCookie = SimpleCookie()
            try:
                jar.load(raw)
            except CookieError:
                continue
            if cookie in jar:
                return jar[cookie].value
    return None


def token_matches(given: str | None, token: str) -> bool:
    """Constant-time comparison of a request's token with the server's."""
    return given is not None and hmac.compare_digest(given.encode(), token.encode())


def check_token(token: str | None) -> str | None:
    """``token`` if it is long enough to protect a server (None stays None), else ValueError."""
    if token is not None and len(token) < MIN_TOKEN_LENGTH:
        raise ValueError(
            f"--token is too short ({len(token)} characters): use at least {MIN_TOKEN_LENGTH}, "
            "or leave it out to have one generated"
        )
    return token


def refuse_framing(connection: Any, request: Any, response: Response) -> Response:
    """A websockets ``process_response`` hook: ``response`` with the :data:`NO_FRAMING` headers
    (every server of the platform installs it, so every answer it gives carries them)."""
    for name, value in NO_FRAMING.items():
        if name in response.headers:
            del response.headers[name]
        response.headers[name] = value
    return response
