"""The websocket server: remote supervisors, observers, a child's touchscreen and a robot bridge.

It runs on a thread of its own with its own asyncio loop, so a slow or hostile client can never hold
up the session: the session only ever talks to :class:`~sandtray.api.remote.RemoteHub`, and the
server only reads the session's immutable parts (food web, action catalogue, feature names) to check
commands before they are queued. What it checks at the door (so that malformed input never reaches
the session or its log): JSON and the message models, the role's permissions, unknown actions, items
and animals, control values (by the control's own rule), sizes and rates. What depends on the
moment (a dead animal, the proposal on screen, the condition) the session refuses when it applies
the command, and only the sender hears about it: an ``error`` whose code says why
(``not_on_screen``, ``dead_animal``, ``refused``...).

Per connection: a bounded outbound queue (a client that stops reading is closed with 4009 instead of
making the server hoard messages), a token bucket for incoming messages (over the rate: dropped and
answered, far over it for long: closed with 4008), ``max_size`` on frames (1009). Bound to anything
but loopback, a token is required in the URL (``?token=...``) or an ``Authorization: Bearer``
header; browsers' ``Origin`` must be loopback or explicitly allowed in any case, so a web page the
supervisor happens to open cannot drive the robot.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
import math
import secrets
import threading
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from http import HTTPStatus
from typing import Any, TypeVar

from websockets.asyncio.server import Server, ServerConnection, serve
from websockets.exceptions import ConnectionClosed
from websockets.http11 import Request, Response

from sandtray.actions import RobotAction
from sandtray.api import protocol as P
from sandtray.api.access import (
    check_token,
    is_loopback,
    origin_is_loopback,
    refuse_framing,
    token_matches,
    token_of,
)
from sandtray.api.generate import command_of
from sandtray.api.remote import RemoteHub
from sandtray.contract import (
    ChildReady,
    ChildTouch,
    Command,
    Control,
    KnowledgeAnswers,
    Refusal,
    Respond,
    RobotReport,
    Select,
    Selecting,
    SessionView,
    Undo,
)
from sandtray.contract.events import (
    ROBOT_EVENTS,
    AnyEvent,
    Executed,
    RobotDone,
    RobotFailed,
    RobotInterrupted,
    RoundStarted,
    SessionStarted,
    record_of,
)
from sandtray.knowledge import check_answers
from sandtray.reasons import REASON_MARKS
from sandtray.session import Session

logger = logging.getLogger("sandtray.api")


class _PagesServed(logging.Filter):
    """websockets logs every page a listener serves as a refused handshake (its answer is a page,
    not an upgrade): not news."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("connection rejected (200 OK)")


_PAGE_LOGGER = logging.getLogger("sandtray.api.pages")
_PAGE_LOGGER.addFilter(_PagesServed())
Checked = TypeVar("Checked", Respond, Control)


@dataclass(frozen=True)
class ApiConfig:
    """How the API listens and what it tolerates."""

    host: str = "127.0.0.1"
    port: int = 8765
    """0: any free port (tests)."""
    token: str | None = None
    """Required from clients when set; generated when binding a non-loopback address."""
    allowed_origins: tuple[str, ...] = ()
    """Browser origins allowed besides loopback ones (e.g. ``http://tablet.local:8080``)."""
    max_size: int = 64 * 1024
    """Largest frame on any connection (websockets closes it with 1009); per role and type the
    limits are far smaller (:data:`~sandtray.api.protocol.MAX_BYTES`), checked before parsing."""
    supervisor_bytes_per_s: float = 64 * 1024
    """Bytes per second a supervisor may send (bursts of two seconds' worth); above it the server
    reads that connection more slowly, so its traffic costs nobody else anything."""
    client_bytes_per_s: float = 8 * 1024
    """The same for observers, children and robots (they send little)."""
    rate_per_s: float = 50.0
    burst: int = 100
    flood_limit: int = 500
    """Dropped messages (over the rate) within ``flood_window_s`` that close the connection."""
    flood_window_s: float = 10.0
    heartbeat_s: float = 2.0
    hello_timeout_s: float = 5.0
    view_hz: float = 10.0
    """Views per second of wall time sent to every client (lockstep ticks come on top)."""
    outbound_limit: int = 20_000
    lockstep: bool = False
    lockstep_timeout_s: float = 5.0
    """A lockstep client that leaves a tick unanswered this long is closed (4010): the session waits
    for it, so this bounds how long one client can hold everyone up."""
    ping_interval_s: float = 10.0
    ping_timeout_s: float = 20.0
    """A client that does not answer a ping within this time does not read: closed with 4009."""
    recent_limit: int = 200
    buffer: int = 5000
    """Events kept for clients that connect (catch-up after their snapshot)."""


@dataclass
class _Client:
    id: int
    role: str
    name: str
    lockstep: bool
    ws: ServerConnection
    queue: deque[str] = field(default_factory=deque)
    wake: asyncio.Event = field(default_factory=asyncio.Event)
    tokens: float = 0.0
    refilled: float = 0.0
    byte_tokens: float = 0.0
    byte_refilled: float = 0.0
    dropped: deque[float] = field(default_factory=deque)
    dropped_unreported: int = 0
    last_rate_error: float = -math.inf
    closing: bool = False
    sent: int = 0
    received: int = 0
    max_queued: int = 0
    """The longest the outbound queue has been (bounded by ``outbound_limit``)."""
    in_flight: int | None = None
    """Robot: the execution it was asked to perform and has not reported."""
    keepalive: tuple[float, float] | None = None
    """(ping interval, ping timeout) of its listener, if not the server's own."""


@dataclass(frozen=True)
class Listener:
    """A second address of the API for one kind of client, behind its own door: the child's
    screen page (:mod:`supervisor_ui.child_screen`) serves its page and takes its websocket on
    its own port, where only its roles may say hello."""

    host: str
    port: int
    """0: any free port."""
    process_request: Any
    """websockets' ``process_request`` hook: the door (token, Host, Origin) and the page itself."""
    roles: tuple[str, ...]
    """The roles that may connect here; any other hello is refused (4000)."""
    process_response: Any = refuse_framing
    """websockets' ``process_response`` hook: at least the framing headers on every answer."""
    ping_interval_s: float = 2.0
    ping_timeout_s: float = 5.0
    """A page whose network died is closed (and counts as gone) within about 7 s."""


class ApiServer:
    """Serves one session over websockets on a background thread (``start``/``stop``)."""

    def __init__(
        self,
        session: Session,
        hub: RemoteHub,
        config: ApiConfig | None = None,
        *,
        session_start: SessionStarted | None = None,
        preload: Sequence[AnyEvent] = (),
    ) -> None:
        self.config = config or ApiConfig()
        check_token(self.config.token)
        if not is_loopback(self.config.host) and not self.config.token:
            self.config = _replace(self.config, token=secrets.token_urlsafe(18))
        self.session = session
        self.hub = hub
        hub.view_interval_s = 1.0 / self.config.view_hz
        # immutable parts of the session: safe to read from the loop thread
        self.web = session.web
        self.catalogue = session.catalogue
        self.highlightable = tuple(session.features.highlightable)
        self.markable = (*self.highlightable, *session.perspective.feature_names, *REASON_MARKS)
        self.animals = tuple(session.web.animals)
        self._clients: dict[int, _Client] = {}
        self._next_client = 1
        self._buffer: deque[tuple[int, str, AnyEvent]] = deque(maxlen=self.config.buffer)
        """(seq, the event message's text, the event) of the newest events, for catching up."""
        self._round_events: deque[dict[str, Any]] = deque(maxlen=self.config.recent_limit)
        """The current round's events as the log wrote them (a snapshot's ``recent``)."""
        self._session_start = None if session_start is None else record_of(session_start)
        self._last_view: tuple[int, int, P.ViewModel] | None = None
        self._undelivered: tuple[int, P.ViewModel] | None = None
        self._last_view_sent = -math.inf
        self._tick_sent: tuple[int, float] | None = None
        for ev in preload:
            self._forwarded(ev, record := record_of(ev))
            self._round_events.append(record)
        self._loop: asyncio.AbstractEventLoop | None = None
        self._server: Server | None = None
        self._listeners: list[Server] = []
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._stopped: asyncio.Event | None = None
        self.port: int = self.config.port
        self.error: BaseException | None = None
        self.stats: dict[str, int] = {"connections": 0, "refused_handshakes": 0, "errors_sent": 0}

    # ================================================================ lifecycle
    @property
    def url(self) -> str:
        host = self.config.host
        if ":" in host:
            host = f"[{host}]"
        url = f"ws://{host}:{self.port}/"
        if self.config.token:
            url += f"?token={self.config.token}"
        return url

    def start(self, timeout: float = 10.0) -> None:
        """Start listening (returns once the port is bound; raises if it cannot be)."""
        self._thread = threading.Thread(target=self._run, name="sandtray-api", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout):
            raise RuntimeError("the API server did not start in time")
        if self.error is not None:
            raise self.error

    def stop(
        self,
        *,
        code: int = P.CLOSE_GOING_AWAY,
        reason: str = "server shutting down",
        drain_s: float = 2.0,
    ) -> None:
        """Send what is queued (up to ``drain_s``), close every client with ``code``, stop."""
        self.hub.close()
        loop = self._loop
        if loop is None or self._thread is None:
            return
        fut = asyncio.run_coroutine_threadsafe(self._shutdown(code, reason, drain_s), loop)
        with contextlib.suppress(Exception):
            fut.result(drain_s + 10)
        self._thread.join(10)

    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as e:  # reported to start() or kept for the caller
            self.error = e
            self._ready.set()

    async def _main(self) -> None:
        self._loop = asyncio.get_running_loop()
        self._stopped = asyncio.Event()
        cfg = self.config
        self._server = await serve(
            self._handler,
            cfg.host,
            cfg.port,
            max_size=cfg.max_size,
            process_request=self._check_request,
            process_response=refuse_framing,  # no answer of this port may be framed by a page
            ping_interval=None,  # our own keepalive: a client that does not read gets 4009
            ping_timeout=None,
            logger=logging.getLogger("sandtray.api.websockets"),
        )
        self.port = self._server.sockets[0].getsockname()[1] if cfg.port == 0 else cfg.port
        self.hub.attach(self._loop, self)
        watchdog = asyncio.create_task(self._watchdog())
        self._ready.set()
        await self._stopped.wait()
        watchdog.cancel()
        for server in (self._server, *self._listeners):
            server.close()
            await server.wait_closed()

    async def _shutdown(self, code: int, reason: str, drain_s: float) -> None:
        end = time.monotonic() + drain_s
        while time.monotonic() < end and any(c.queue for c in self._clients.values()):
            await asyncio.sleep(0.02)
        await asyncio.gather(
            *(self._close(c, code, reason) for c in list(self._clients.values())),
            return_exceptions=True,
        )
        assert self._stopped is not None
        self._stopped.set()

    def listen(self, listener: Listener, timeout: float = 10.0) -> int:
        """Take ``listener``'s clients too (after :meth:`start`); returns the port it is bound to.
        Its connections are the API's like any other: the same checks, events and limits."""
        loop = self._loop
        if loop is None:
            raise RuntimeError("start the API server before adding a listener")
        return asyncio.run_coroutine_threadsafe(self._listen(listener), loop).result(timeout)

    async def _listen(self, listener: Listener) -> int:
        server = await serve(
            functools.partial(self._handler, listener=listener),
            listener.host,
            listener.port,
            max_size=self.config.max_size,
            process_request=listener.process_request,
            process_response=listener.process_response,
            ping_interval=None,
            ping_timeout=None,
            logger=_PAGE_LOGGER,
        )
        self._listeners.append(server)
        return int(server.sockets[0].getsockname()[1])

    # ================================================================ handshake: token and Origin
    def _check_request(self, connection: ServerConnection, request: Request) -> Response | None:
        """Refuse before the websocket opens: wrong token (401), foreign browser origin (403)."""
        cfg = self.config
        if cfg.token and not token_matches(token_of(request.path, request.headers), cfg.token):
            self.stats["refused_handshakes"] += 1
            logger.warning("refused a connection without the right token")
            return connection.respond(
                HTTPStatus.UNAUTHORIZED, "a token is required: ws://HOST:PORT/?token=...\n"
            )
        origin = request.headers.get("Origin")
        if (
            origin is not None
            and origin not in cfg.allowed_origins
            and not origin_is_loopback(origin)
        ):
            self.stats["refused_handshakes"] += 1
            logger.warning("refused a connection from origin %r", origin)
            return connection.respond(
                HTTPStatus.FORBIDDEN, f"origin {origin} is not allowed (see --allow-origin)\n"
            )
        return None

    # ================================================================ connections
    async def _handler(self, ws: ServerConnection, listener: Listener | None = None) -> None:
        client: _Client | None = None
        writer: asyncio.Task[None] | None = None
        keepalive: asyncio.Task[None] | None = None
        try:
            try:
                first = await asyncio.wait_for(ws.recv(), self.config.hello_timeout_s)
            except TimeoutError:
                await ws.close(
                    P.CLOSE_HELLO_TIMEOUT, f"no hello within {self.config.hello_timeout_s:g} s"
                )
                return
            try:
                if _frame_bytes(first) > P.MAX_BYTES["hello"]:
                    raise P.ProtocolError(
                        "too_large", f"a hello is at most {P.MAX_BYTES['hello']} bytes"
                    )
                hello = P.parse_client(first)
            except P.ProtocolError as e:
                await ws.send(P.dumps(e.to_message()))
                await ws.close(P.CLOSE_BAD_HELLO, _reason(f"bad hello: {e.message}"))
                return
            if not isinstance(hello, P.Hello):
                err = P.ProtocolError(
                    "hello_first",
                    f"the first message must be a hello, not {hello.type}",
                    allowed=["hello"],
                    re=hello.id,
                )
                await ws.send(P.dumps(err.to_message()))
                await ws.close(P.CLOSE_BAD_HELLO, "the first message must be a hello")
                return
            if listener is not None and hello.role not in listener.roles:
                err = P.ProtocolError(
                    "not_allowed",
                    f"this address is for a {' or '.join(listener.roles)}, not a {hello.role}",
                    allowed=list(listener.roles),
                    re=hello.id,
                )
                await ws.send(P.dumps(err.to_message()))
                await ws.close(P.CLOSE_BAD_HELLO, f"no {hello.role} here")
                return
            if hello.role == "robot" and self.hub.robot is not None:
                await ws.close(P.CLOSE_ROLE_UNAVAILABLE, "a robot is already connected")
                return
            lockstep = bool(hello.lockstep and hello.role == "supervisor" and self.config.lockstep)
            client = _Client(
                self._next_client,
                hello.role,
                hello.name,
                lockstep,
                ws,
                tokens=float(self.config.burst),
                refilled=time.monotonic(),
            )
            if listener is not None:
                client.keepalive = (listener.ping_interval_s, listener.ping_timeout_s)
            client.byte_tokens = 2 * self._bytes_per_s(client)
            client.byte_refilled = client.refilled
            self._next_client += 1
            self.stats["connections"] += 1
            writer = asyncio.create_task(self._writer(client))
            keepalive = asyncio.create_task(self._keepalive(client))
            self._register(client, hello)
            logger.info(
                "client %d connected: %s %r%s",
                client.id,
                client.role,
                client.name,
                " (lockstep)" if lockstep else "",
            )
            async for frame in ws:
                if client.closing:
                    continue  # read on until the close handshake ends the loop
                client.received += 1
                pause = self._on_frame(client, frame)
                if pause > 0:  # over its byte budget: read this connection more slowly
                    await asyncio.sleep(pause)
        except ConnectionClosed:
            pass
        finally:
            if client is not None:
                self._unregister(client)
            for task in (writer, keepalive):
                if task is not None:
                    task.cancel()
                    with contextlib.suppress(asyncio.CancelledError, Exception):
                        await task

    def _register(self, client: _Client, hello: P.Hello) -> None:
        self._clients[client.id] = client
        if client.role == "supervisor":
            self.hub.heard(client.id, attending=True, lockstep=client.lockstep)
        elif client.role == "child":
            self.hub.heard_child(client.id)
        elif client.role == "robot":
            self.hub.set_robot(client.id)
        view = self._last_view
        first_buffered = self._buffer[0][0] if self._buffer else self.hub._next_seq
        seq = view[1] if view is not None else first_buffered
        seq = max(seq, first_buffered) if self._buffer else seq
        recent = [e for e in self._round_events if e["seq"] < seq]
        if client.role == "robot":
            recent = []
        cfg = self.config
        snapshot = P.Snapshot(
            client=client.id,
            role=hello.role,
            lockstep=client.lockstep,
            seq=seq,
            session=None if self._session_start is None else dict(self._session_start),
            view=None if view is None else view[2],
            recent=recent,
            limits=P.Limits(
                max_size=cfg.max_size,
                rate_per_s=cfg.rate_per_s,
                burst=cfg.burst,
                heartbeat_s=cfg.heartbeat_s,
                max_bytes={t: P.MAX_BYTES[t] for t in P.ROLE_MESSAGES[client.role]},
                bytes_per_s=self._bytes_per_s(client),
            ),
        )
        self._send(client, P.dumps(snapshot))
        for s, text, ev in self._buffer:
            if s >= seq and self._wants(client, ev):
                self._send(client, text)
        if hello.id is not None:
            self._send(client, P.dumps(P.Result(re=hello.id)))
        if client.lockstep:
            self._deliver_pending_tick(client)

    def _unregister(self, client: _Client) -> None:
        if self._clients.pop(client.id, None) is None:
            return
        self.hub.forget(client.id)
        logger.info("client %d disconnected (%s)", client.id, client.role)

    async def _writer(self, client: _Client) -> None:
        """Sends the client's queue in order; the only task that writes to this connection."""
        try:
            while True:
                while client.queue:
                    await client.ws.send(client.queue.popleft())
                    client.sent += 1
                client.wake.clear()
                if client.closing:
                    return
                await client.wake.wait()
        except ConnectionClosed:
            pass

    async def _keepalive(self, client: _Client) -> None:
        """Pings the client; one that does not answer in ``ping_timeout_s`` does not read (4009).

        websockets' own keepalive would close it with 1011 (an internal error) instead."""
        cfg = self.config
        interval, timeout = client.keepalive or (cfg.ping_interval_s, cfg.ping_timeout_s)
        try:
            while not client.closing:
                await asyncio.sleep(interval)
                try:
                    async with asyncio.timeout(timeout):
                        await (await client.ws.ping())
                except TimeoutError:
                    logger.warning("client %d does not answer pings; closing it", client.id)
                    self._spawn_close(
                        client,
                        P.CLOSE_TOO_SLOW,
                        f"too slow: no answer to a ping within {timeout:g} s "
                        "(the client does not read)",
                    )
                    return
        except ConnectionClosed:
            pass

    def _send(self, client: _Client, text: str) -> None:
        if client.closing:
            return
        if len(client.queue) >= self.config.outbound_limit:
            logger.warning("client %d does not read its messages; closing it", client.id)
            self._spawn_close(
                client, P.CLOSE_TOO_SLOW, f"too slow: {len(client.queue)} messages waiting"
            )
            return
        client.queue.append(text)
        client.max_queued = max(client.max_queued, len(client.queue))
        client.wake.set()

    def _spawn_close(self, client: _Client, code: int, reason: str) -> None:
        if client.closing:
            return
        client.closing = True  # nothing more is queued for it from now on
        if code == P.CLOSE_TOO_SLOW:
            client.queue.clear()
        asyncio.get_running_loop().create_task(self._close(client, code, reason))

    async def _close(self, client: _Client, code: int, reason: str) -> None:
        client.closing = True
        client.wake.set()
        with contextlib.suppress(Exception):
            await client.ws.close(code, _reason(reason))

    def _error(self, client: _Client, err: P.ProtocolError) -> None:
        self.stats["errors_sent"] += 1
        self._send(client, P.dumps(err.to_message()))

    # ================================================================ from the session (via hub)
    def on_event(self, event: AnyEvent) -> None:
        """One logged event (loop thread, in log order): forwarded as the log wrote it."""
        record = record_of(event)
        text = P.dumps(P.EventMsg(event=record))
        self._buffer.append((event.seq, text, event))
        self._forwarded(event, record)
        if isinstance(event, RoundStarted):
            self._round_events.clear()
        self._round_events.append(record)
        for client in list(self._clients.values()):
            if self._wants(client, event):
                self._send(client, text)
        if isinstance(event, Executed):
            self._perform(event)

    def on_view(self, tick: int, seq: int, view: SessionView, lockstep: bool) -> None:
        wire = P.ViewModel.model_validate(P.view_to_wire(view))
        self._last_view = (tick, seq, wire)
        now = time.monotonic()
        if lockstep:
            text = P.dumps(P.TickMsg(tick=tick, view=wire))
            targets = [c for c in self._clients.values() if c.lockstep and not c.closing]
            if targets:
                self._undelivered = None
                for c in targets:
                    self._credit_tick(c)
                    self._send(c, text)
                self.hub.dispatched(tick, {c.id for c in targets})
                self._watch_lockstep(tick)
            else:
                self._undelivered = (tick, wire)
        if now - self._last_view_sent >= 1.0 / self.config.view_hz:
            self._last_view_sent = now
            text = P.dumps(P.ViewMsg(tick=tick, view=wire))
            for c in list(self._clients.values()):
                if c.role != "robot" and not c.lockstep:
                    self._send(c, text)

    def reply(self, client_id: int, message: P.Result | P.ErrorMsg) -> None:
        client = self._clients.get(client_id)
        if client is not None:
            if isinstance(message, P.ErrorMsg):
                self.stats["errors_sent"] += 1
            self._send(client, P.dumps(message))

    def _wants(self, client: _Client, event: AnyEvent) -> bool:
        return client.role != "robot" or isinstance(event, ROBOT_EVENTS)

    def _forwarded(self, event: AnyEvent, record: dict[str, Any]) -> None:
        """What the server itself needs from an event it forwards (loop thread, in log order): the
        ``session_start`` for snapshots, and the end of the execution it asked the robot for. The
        session's state stays the session's: it refuses what does not fit it."""
        match event:
            case SessionStarted():
                self._session_start = record
            case RobotDone() | RobotFailed() | RobotInterrupted():
                robot = self._clients.get(self.hub.robot or -1)
                if robot is not None:
                    robot.in_flight = None

    # ================================================================ robot
    def _perform(self, event: Executed) -> None:
        robot_id = self.hub.robot
        robot = self._clients.get(robot_id) if robot_id is not None else None
        action = self.catalogue.get(event.action)
        if robot is None or action.duration_s <= 0 or action.kind == "wait":
            return
        robot.in_flight = event.seq
        dest = event.destination
        order = P.Perform(
            execution=event.seq,
            action=action.key,
            kind=action.kind,
            subject=action.subject,
            target=action.target,
            destination=None if dest is None else (float(dest[0]), float(dest[1])),
            utterance=event.utterance,
            duration=float(action.duration_s),
            timeout_s=float(action.duration_s + self.session.config.robot_timeout_s),
        )
        self._send(robot, P.dumps(order))

    # ================================================================ lockstep
    def _deliver_pending_tick(self, client: _Client) -> None:
        if self._undelivered is None:
            return
        tick, wire = self._undelivered
        self._undelivered = None
        self._credit_tick(client)
        self._send(client, P.dumps(P.TickMsg(tick=tick, view=wire)))
        self.hub.dispatched(tick, {client.id})
        self._watch_lockstep(tick)

    def _watch_lockstep(self, tick: int) -> None:
        self._tick_sent = (tick, time.monotonic())

    async def _watchdog(self) -> None:
        """Closes lockstep clients that leave a tick unanswered for ``lockstep_timeout_s``."""
        timeout = self.config.lockstep_timeout_s
        while True:
            await asyncio.sleep(min(0.5, timeout / 4))
            if self._tick_sent is None:
                continue
            tick, sent_at = self._tick_sent
            if time.monotonic() - sent_at < timeout:
                continue
            for cid in self.hub.waiting_for(tick) or ():
                c = self._clients.get(cid)
                if c is not None:
                    self._spawn_close(
                        c, P.CLOSE_LOCKSTEP_TIMEOUT, f"no ack for tick {tick} in {timeout:g} s"
                    )
                self.hub.forget(cid)

    # ================================================================ from clients
    def _on_frame(self, client: _Client, frame: str | bytes) -> float:
        """One frame: its bytes and its place in the message budget are counted, and its size
        checked against the role's limit, before it is parsed (parsing is what costs). Returns how
        long to wait before reading this connection again (its byte budget)."""
        size = _frame_bytes(frame)
        pause = self._spend_bytes(client, size)
        if not self._admit(client):
            return pause
        msg = None
        try:
            cap = P.ROLE_MAX_BYTES[client.role]
            if size > cap:
                raise P.ProtocolError(
                    "too_large",
                    f"a {client.role} sends messages of at most {cap} bytes; this one had {size} "
                    "(not read)",
                )
            msg = P.parse_client(frame)
            limit = P.MAX_BYTES[msg.type]
            if size > limit:
                raise P.ProtocolError(
                    "too_large", f"a {msg.type} is at most {limit} bytes; this one had {size}"
                )
            self._handle(client, msg)
        except P.ProtocolError as e:
            if e.re is None and msg is not None:
                e.re = msg.id
            self._error(client, e)
        return pause

    def _bytes_per_s(self, client: _Client) -> float:
        cfg = self.config
        return cfg.supervisor_bytes_per_s if client.role == "supervisor" else cfg.client_bytes_per_s

    def _spend_bytes(self, client: _Client, size: int) -> float:
        """The byte budget (a bucket of two seconds' worth): seconds until it is back at zero."""
        rate = self._bytes_per_s(client)
        now = time.monotonic()
        refill = min(2 * rate, client.byte_tokens + (now - client.byte_refilled) * rate)
        client.byte_tokens = max(client.byte_tokens, refill) - size
        client.byte_refilled = now
        return 0.0 if client.byte_tokens >= 0 else -client.byte_tokens / rate

    def _credit_tick(self, client: _Client) -> None:
        """A lockstep tick sent to ``client``: its ack is paced by the server, not by the budgets."""
        client.tokens = min(float(self.config.burst) + 4, client.tokens + 1)
        cap = 2 * self._bytes_per_s(client) + 4 * P.MAX_BYTES["heartbeat"]
        client.byte_tokens = min(cap, client.byte_tokens + P.MAX_BYTES["heartbeat"])

    def _admit(self, client: _Client) -> bool:
        """The message budget (a token bucket), before parsing: False (and maybe an error, or a
        close) when over the rate."""
        cfg = self.config
        now = time.monotonic()
        refill = min(float(cfg.burst), client.tokens + (now - client.refilled) * cfg.rate_per_s)
        client.tokens = max(client.tokens, refill)
        client.refilled = now
        if client.tokens >= 1.0:
            client.tokens -= 1.0
            return True
        client.dropped.append(now)
        client.dropped_unreported += 1
        while client.dropped and client.dropped[0] < now - cfg.flood_window_s:
            client.dropped.popleft()
        if len(client.dropped) > cfg.flood_limit:
            logger.warning("client %d floods; closing it", client.id)
            self._spawn_close(client, P.CLOSE_FLOOD, f"flood: over {cfg.rate_per_s:g} messages/s")
            return False
        if now - client.last_rate_error >= 1.0:
            client.last_rate_error = now
            n, client.dropped_unreported = client.dropped_unreported, 0
            self._error(
                client,
                P.ProtocolError(
                    "rate_limited",
                    f"rate limit: at most {cfg.rate_per_s:g} messages/s (burst "
                    f"{cfg.burst}); {n} message(s) dropped",
                ),
            )
        return False

    def _handle(self, client: _Client, msg: Any) -> None:
        kind = msg.type
        if kind == "hello":
            raise P.ProtocolError(
                "duplicate_hello", f"this connection already said hello (as {client.role})"
            )
        allowed = P.ROLE_MESSAGES[client.role]
        if kind not in allowed:
            raise P.ProtocolError(
                "not_allowed", f"a {client.role} may not send {kind!r}", allowed=list(allowed)
            )
        if client.role == "supervisor":
            self.hub.heard(client.id, attending=msg.attending if kind == "heartbeat" else None)
        elif client.role == "child":
            self.hub.heard_child(
                client.id, attending=msg.attending if kind == "heartbeat" else None
            )
        if kind == "heartbeat":
            return
        if kind == "ack":
            self._ack(client, msg)
            return
        if kind == "robot_report":
            if client.in_flight is None or msg.execution != client.in_flight:
                current = "none" if client.in_flight is None else str(client.in_flight)
                raise P.ProtocolError(
                    "not_in_progress",
                    f"execution {msg.execution} is not in progress (current: {current})",
                )
            client.in_flight = None
            self.hub.submit(client.id, msg.id, command_of(msg))
            return
        self.hub.submit(client.id, msg.id, self.admit(command_of(msg)))

    def _ack(self, client: _Client, msg: P.Ack) -> None:
        if not client.lockstep:
            raise P.ProtocolError(
                "lockstep",
                "this connection is not in lockstep: send commands as messages of their own",
            )
        good: list[tuple[Any, Command]] = []
        for i, sub in enumerate(msg.commands):
            try:
                good.append((sub.id, self.admit(command_of(sub))))
            except P.ProtocolError as e:
                e.message = f"ack {msg.tick}, command {i}: {e.message}"
                e.re = sub.id if sub.id is not None else msg.id
                self._error(client, e)
        if not self.hub.acked(client.id, msg.tick, good):
            raise P.ProtocolError(
                "no_tick",
                f"tick {msg.tick} is not waiting for this client (current: {self.hub.lock_tick})",
            )

    def admit(self, cmd: Command) -> Command:
        """The command of a valid message, if it holds whatever the moment: a known action, known
        items, animals and marks, a control's value by its own rule (else a
        :class:`ProtocolError` saying what is wrong).

        What depends on the moment (a dead animal, the proposal on screen, the condition) the
        session checks when it applies the command, exactly as for an in-process supervisor: a
        refusal comes back to this client alone through the command's id (:meth:`RemoteHub.refused`),
        and a lockstep run stays identical to an in-process one, error events included.
        """
        match cmd:
            case Respond(marked=marked):
                unknown = [m for m in marked if m not in self.markable]
                if unknown:
                    raise P.ProtocolError(
                        "unknown_item",
                        f"cannot mark {', '.join(unknown)}: not an item, a feature or a reason",
                        allowed=list(self.markable),
                    )
                return _checked(cmd)
            case Select(action=key, items=items):
                action = self._action(key)
                unknown = [i for i in items if i not in self.highlightable]
                if unknown:
                    raise P.ProtocolError(
                        "unknown_item",
                        f"unknown item(s) {', '.join(unknown)}",
                        allowed=list(self.highlightable),
                    )
                return Select(action.key, items)
            case Undo(action=key):
                return Undo(self._action(key).key)
            case Control(name=name):
                return _checked(cmd, f"control {name}: ")
            case ChildTouch(animal=animal):
                if animal not in self.animals:
                    raise P.ProtocolError(
                        "not_an_animal", f"{animal!r} is not an animal", allowed=list(self.animals)
                    )
                return cmd
            case KnowledgeAnswers(phase=phase, answers=answers):
                try:
                    checked = check_answers(self.web, answers)
                except Refusal as e:
                    code: P.ErrorCode = (
                        "not_an_animal" if e.code == "not_an_animal" else "unknown_item"
                    )
                    raise P.ProtocolError(code, e.message, allowed=e.allowed) from None
                return KnowledgeAnswers(phase, {a: tuple(m) for a, m in checked.items()})
            case Selecting() | RobotReport() | ChildReady():
                return cmd
        raise P.ProtocolError("not_allowed", f"{cmd.type} is not a command")

    def _action(self, key: str) -> RobotAction:
        try:
            return self.catalogue.get(key)
        except KeyError as e:
            raise P.ProtocolError("unknown_action", str(e).strip("'\"")) from None

    # ================================================================ for tests and benchmarks
    def client_stats(self) -> list[dict[str, Any]]:
        return [
            {
                "id": c.id,
                "role": c.role,
                "queued": len(c.queue),
                "sent": c.sent,
                "received": c.received,
                "closing": c.closing,
                "max_queued": c.max_queued,
            }
            for c in self._clients.values()
        ]


def _checked(cmd: Checked, prefix: str = "") -> Checked:
    """A command that follows its own rule (its ``check``), or the rule's refusal as an error."""
    try:
        cmd.check()
    except Refusal as e:
        raise P.ProtocolError("invalid_message", prefix + e.message, allowed=e.allowed) from None
    return cmd


def _frame_bytes(frame: str | bytes) -> int:
    """A frame's size in bytes (text frames arrive decoded; JSON is nearly always ASCII)."""
    if isinstance(frame, str):
        return len(frame) if frame.isascii() else len(frame.encode())
    return len(frame)


def _reason(text: str) -> str:
    """A close reason within the 123 bytes a close frame allows."""
    data = text.encode()
    return text if len(data) <= 123 else data[:120].decode(errors="ignore") + "..."


def _replace(cfg: ApiConfig, **changes: Any) -> ApiConfig:
    import dataclasses

    return dataclasses.replace(cfg, **changes)
