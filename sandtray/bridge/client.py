"""The robot bridge: a ``robot`` client of the websocket API that has a :class:`RobotBody` perform
the session's actions and reports each when it is done.

One action at a time, as the session gives them (it sends the next ``perform`` only after this
one's report, docs/protocol.md *The robot bridge*). The body runs on a thread of its own, so the
connection keeps listening: when the session ends the action meanwhile (``robot_interrupted`` at
a round's end, ``robot_failed`` on its timeout, the session's end) the body is stopped and nothing
is reported for it. A connection lost is taken up again (the session fails the action in flight
and goes on with nominal durations meanwhile) until the session ends or refuses the robot.
"""

from __future__ import annotations

import contextlib
import json
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect
from websockets.sync.connection import Connection

from sandtray.api.protocol import CLOSE_BAD_HELLO, CLOSE_NORMAL, CLOSE_ROLE_UNAVAILABLE
from sandtray.bridge.body import Order, Outcome, RobotBody

#: Events after which the session no longer waits for the action in progress (the body stops).
ENDS = ("robot_interrupted", "robot_failed", "round_end", "session_end")
#: Close codes after which connecting again cannot help.
FINAL = (CLOSE_NORMAL, CLOSE_BAD_HELLO, CLOSE_ROLE_UNAVAILABLE)


@dataclass
class BridgeRun:
    """What a bridge did."""

    performed: list[tuple[int, str, bool, float]] = field(default_factory=list)
    """(execution, action, ok, seconds) of every action reported."""
    stopped: list[int] = field(default_factory=list)
    """Executions the session ended before the body was done (nothing reported)."""
    errors: list[dict[str, Any]] = field(default_factory=list)
    connections: int = 0
    finished: bool = False
    """The session ended."""
    close_code: int | None = None
    close_reason: str = ""


class RobotBridge:
    """Joins the session at ``url`` as its robot and has ``body`` perform its actions."""

    def __init__(
        self,
        url: str,
        body: RobotBody,
        *,
        name: str = "robot",
        reconnect_s: float | None = 2.0,
        on_order: Callable[[Order], None] | None = None,
    ) -> None:
        self.url = url
        self.body = body
        self.name = name
        self.reconnect_s = reconnect_s
        """Seconds between attempts after a lost connection (None: do not try again)."""
        self.on_order = on_order
        self.run_info = BridgeRun()
        self._orders: queue.SimpleQueue[Order | None] = queue.SimpleQueue()
        self._current: int | None = None
        self._ended: set[int] = set()
        self._lock = threading.Lock()
        self._ws: Connection | None = None
        self._stop = threading.Event()

    # ------------------------------------------------------------------------ running
    def run(self) -> BridgeRun:
        """Serve the session until it ends (or :meth:`close`); connection errors raise on the
        first attempt only (a wrong URL or token is the caller's to report)."""
        worker = threading.Thread(target=self._work, name="robot-body", daemon=True)
        worker.start()
        try:
            first = True
            while not self._stop.is_set():
                try:
                    code = self._serve_once()
                except (OSError, ConnectionClosed):
                    if first:
                        raise
                    code = None
                first = False
                if code in FINAL or self.reconnect_s is None or self.run_info.finished:
                    break
                self._stop.wait(self.reconnect_s)
        finally:
            self._orders.put(None)
            self.body.stop()
            worker.join(5.0)
            self.body.close()
        return self.run_info

    def close(self) -> None:
        """Stop serving (from another thread): the connection closes, the body stops."""
        self._stop.set()
        ws = self._ws
        if ws is not None:
            ws.close()

    def _serve_once(self) -> int | None:
        with connect(self.url, max_size=None, open_timeout=10) as ws:
            self._ws = ws
            self.run_info.connections += 1
            ws.send(json.dumps({"v": 1, "type": "hello", "role": "robot", "name": self.name}))
            try:
                for frame in ws:
                    self._receive(json.loads(frame))
            except ConnectionClosed:
                pass
            finally:
                self._ws = None
                self._end_current()
            self.run_info.close_code = ws.close_code
            self.run_info.close_reason = ws.close_reason or ""
            return self.run_info.close_code

    # ------------------------------------------------------------------------ messages
    def _receive(self, msg: dict[str, Any]) -> None:
        kind = msg.get("type")
        if kind == "perform":
            order = Order.from_message(msg)
            with self._lock:
                self._current = order.execution
            self._orders.put(order)
        elif kind == "event":
            event = msg["event"]
            if event["type"] in ENDS:  # in log order: always about the action in progress
                self._end_current()
            if event["type"] == "session_end":
                self.run_info.finished = True
        elif kind == "error":
            self.run_info.errors.append(msg)

    def _end_current(self) -> None:
        """The session no longer waits for the action in progress: stop the body, report nothing."""
        with self._lock:
            current, self._current = self._current, None
            if current is not None:
                self._ended.add(current)
        if current is not None:
            self.body.stop()

    # ------------------------------------------------------------------------ the body's thread
    def _work(self) -> None:
        while True:
            order = self._orders.get()
            if order is None:
                return
            with self._lock:
                if order.execution in self._ended:
                    continue
            if self.on_order is not None:
                self.on_order(order)
            start = time.monotonic()
            try:
                outcome = self.body.perform(order)
            except Exception as e:  # a robot's error is the action's failure, not the bridge's
                outcome = Outcome(False, f"{type(e).__name__}: {e}"[:200])
            took = time.monotonic() - start
            with self._lock:
                ended = order.execution in self._ended
                if not ended:
                    self._current = None
            if ended:
                self.run_info.stopped.append(order.execution)
                continue
            self.run_info.performed.append((order.execution, order.action, outcome.ok, took))
            self._send(
                {
                    "v": 1,
                    "type": "robot_report",
                    "execution": order.execution,
                    "ok": outcome.ok,
                    "reason": outcome.reason[:200],
                    "took_s": round(took, 3),
                }
            )

    def _send(self, message: dict[str, Any]) -> None:
        ws = self._ws
        if ws is None:
            return  # the connection went: the session failed this action already
        with contextlib.suppress(ConnectionClosed):
            ws.send(json.dumps(message))
