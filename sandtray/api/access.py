"""Who may connect: loopback addresses, tokens and browser origins.

The one definition of these rules, shared by the websocket API (:mod:`sandtray.api.server`) and the
tablet GUI's door (:mod:`supervisor_ui.gui.door`), so the two servers protect themselves the same
way. Every comparison of a secret is constant-time.
"""

from __future__ import annotations

import hmac
import ipaddress
from http.cookies import CookieError, SimpleCookie
from urllib.parse import parse_qs, urlsplit

from websockets.datastructures import Headers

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
