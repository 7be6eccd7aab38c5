"""The seated page's pulse: its websocket answers a ping every half second, or the robot holds.

A browser that sits in the supervisor seat counts as attending while it is connected, but a page
whose network went silent stays "connected" until the keepalive gives up (seconds of wall time,
many more of game time at ``--speed 4``). So the tablet pings the seated page's websocket every
:data:`PULSE_S` and counts the answers: each pong is a sign of life that the session judges in game
time (:mod:`sandtray.attendance`). Without pongs the robot's own proposals are withheld, whatever
the connection's state.

Finding the seated page's connection needs one viser internal, kept here: viser 1.1.1 gives a
browser's client id (``ViserServer._websock_server.on_client_connect``, whose callbacks run in the
websockets task of that connection) but not its websocket. The door
(:mod:`supervisor_ui.gui.door`) sees the websocket first, in the same task, and leaves it in a
context variable; the connect callback reads it there. If a viser release breaks this, no page has
a connection, the seated page gives no sign of life and the robot holds (safe), and
``tests/supervisor_ui/test_tablet_door.py`` fails.
"""

from __future__ import annotations

import asyncio
import contextlib
import contextvars
from collections.abc import Callable
from typing import Any

from websockets.asyncio.server import ServerConnection
from websockets.exceptions import ConnectionClosed

#: Seconds between two pings of the seated page; a pong later than PONG_TIMEOUT_S does not count.
PULSE_S = 0.2
PONG_TIMEOUT_S = 0.5

_connection: contextvars.ContextVar[ServerConnection | None] = contextvars.ContextVar(
    "tablet_connection", default=None
)


def note_connection(connection: ServerConnection) -> None:
    """The door let ``connection`` through (called in that connection's websockets task)."""
    _connection.set(connection)


class Pulse:
    """Counts the seated page's pongs (:attr:`beats`); ``seated()`` says who sits in the seat."""

    def __init__(self, seated: Callable[[], int | None]) -> None:
        self.seated = seated
        self.beats = 0
        """Pongs from the seated page so far (the tablet's signs of life)."""
        self._connections: dict[int, ServerConnection] = {}
        self._task: asyncio.Task[None] | None = None
        self._loop: asyncio.AbstractEventLoop | None = None

    def attach(self, server: Any) -> None:
        """Follow ``server``'s (a ``viser.ViserServer``) connections."""
        infra = server._websock_server  # the one viser internal (see the module docstring)
        infra.on_client_connect(self._connected)
        infra.on_client_disconnect(self._disconnected)

    async def _connected(self, conn: Any) -> None:
        connection = _connection.get()
        if connection is not None:
            self._connections[int(conn.client_id)] = connection
        if self._task is None:
            self._loop = asyncio.get_running_loop()
            self._task = self._loop.create_task(self._beat())

    def stop(self) -> None:
        """Stop pinging (before the server stops)."""
        task, loop = self._task, self._loop
        if task is not None and loop is not None:
            with contextlib.suppress(RuntimeError):  # the loop is already closed
                loop.call_soon_threadsafe(task.cancel)

    async def _disconnected(self, conn: Any) -> None:
        self._connections.pop(int(conn.client_id), None)

    def connection_of(self, client: int) -> ServerConnection | None:
        return self._connections.get(client)

    async def _beat(self) -> None:
        while True:
            await asyncio.sleep(PULSE_S)
            seated = self.seated()
            connection = None if seated is None else self._connections.get(seated)
            if connection is None:
                continue
            with contextlib.suppress(ConnectionClosed, TimeoutError, RuntimeError):
                async with asyncio.timeout(PONG_TIMEOUT_S):
                    await (await connection.ping())
                if self.seated() == seated:
                    self.beats += 1
