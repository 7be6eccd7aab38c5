"""The tablet: a viser server that draws the session and turns taps into supervisor commands.

Threads, and why:

* the **session thread** (the runner) calls the :class:`~supervisor_ui.gui.supervisor.GuiSupervisor`,
  which only stores references and returns;
* **viser's threads** run the callbacks; each turns the input into commands
  (:class:`~supervisor_ui.gui.controls.TabletControls`), queues them and returns;
* the **render thread** (this module) wakes 25 times a second, or at once when a proposal or response
  arrives, and pushes to the browsers whatever changed since the last frame.

So the game loop never waits for a browser and a slow browser never slows the game.

Layout: the board fills the canvas; the control panel docked on the right holds the role, the round
status, the proposal bubble with its countdown, the three response buttons, and tabs for teaching,
session controls, the event log and live plots. Every browser gets its own panel (its role decides
what it may do); the board is shared, so all browsers see the same thing.
"""

from __future__ import annotations

import itertools
import math
import re
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import viser
import viser.uplot
from viser._messages import HotkeyKey

from sandtray.actions import HINT_KINDS, ActionKey, MoveKind, sentence_of
from sandtray.foodweb import FoodWeb
from sandtray.supervision import (
    CONDITIONS,
    UNDO_WINDOW_S,
    Answers,
    Command,
    Response,
    Seen,
    Select,
    SessionView,
    Undo,
)
from supervisor_ui.gui import panels
from supervisor_ui.gui.board import (
    Board,
    BoardState,
    Pusher,
    camera_pose,
    items_under,
    nearest_item,
)
from supervisor_ui.gui.controls import (
    MOVE_MENU,
    PLAIN_ACTIONS,
    WINDOW_CHOICES,
    Feedback,
    Outcome,
    TabletControls,
    control,
    too_late,
    window_label,
)
from supervisor_ui.gui.door import page_url, served_behind_door
from supervisor_ui.gui.ending import Ending
from supervisor_ui.gui.layout import DESKTOP_PANEL_PX, Layout, board_band, layout_for
from supervisor_ui.gui.plots import add_plots
from supervisor_ui.gui.pulse import Pulse
from supervisor_ui.gui.seat import add_seat_button
from supervisor_ui.gui.supervisor import GuiSupervisor

FPS = 25.0
#: Vertical field of view of the fixed camera: narrow, so the view is nearly orthographic.
FOV = math.radians(20.0)
#: Seconds of game time between two points of the live plots.
PLOT_EVERY_S = 5.0
#: How long a page may take to confirm it shows a frame before it is asked again.
SIGHT_TIMEOUT_S = 5.0
#: How long a round's start or end stays in the banner under the status (wall seconds).
COURSE_SHOWN_S = 8.0
_NOT_ON_SCREEN = re.compile(r"^proposal (\d+) is not on screen")
MOVE_LABELS: dict[MoveKind, str] = {
    "move_close": "close to",
    "move_to": "to (touching)",
    "move_away": "away from",
}
ACTION_LABELS = {
    "draw_attention": "Draw attention", "congratulate": "Congratulate", "encourage": "Encourage",
    "remind_rules": "Remind rules", "wait": "Wait",
}  # fmt: skip


@dataclass(frozen=True)
class Frame:
    """What every panel draws this frame (computed once, pushed per browser)."""

    view: SessionView | None
    status: str
    bubble: str
    has_proposal: bool
    proposal_id: int | None
    hint: str
    undo: str | None
    """The sentence of the command that can still be undone."""
    log: str
    started: bool


def _uuid(handle: Any) -> str | None:
    """The DOM id viser gives a GUI element (used only to style it)."""
    impl = getattr(handle, "_impl", None)
    return getattr(impl, "uuid", None)


class ClientPanel:
    """One browser's control panel. Built when it connects, removed when it leaves."""

    def __init__(self, app: TabletApp, client: viser.ClientHandle) -> None:
        self.app = app
        self.client = client
        self.id = client.client_id
        self.push = Pusher()
        self.layout = Layout("desktop", DESKTOP_PANEL_PX)
        """This browser's layout (every browser starts with the server's docked panel)."""
        gui = client.gui
        self.role = gui.add_html("")
        self.take_over = add_seat_button(gui, lambda: self.app.take_over(self.id))
        self.status = gui.add_html("")
        # the proposal card: the bubble, its answers, Undo and Remove in one folder that stays on
        # screen while the rest of the panel scrolls (sticky, see panels.big_button_css)
        self.answer_folder = gui.add_folder("The robot's proposal", expand_by_default=True)
        self._answer_order = o = self.answer_folder.order
        with self.answer_folder:
            self.bubble = gui.add_html("", order=o + 0.01)
            self.undo = gui.add_button(
                "Undo", color="gray", visible=False, icon=viser.Icon.ARROW_BACK_UP, order=o + 0.02
            )
        self.undo.on_click(lambda ev: self.app.undo(self.id))
        self.answers_pid: int | None = None
        """The proposal the answer buttons were made for (None: no proposal, disabled buttons)."""
        self.sighted_pid: int | None = None
        """The proposal this page confirmed it shows (keys answer this one, never a newer one)."""
        self._sight_asked: tuple[int | None, bool] | None = None
        self.cancel, self.skip, self.do_it, self.remove = self._make_answers(None)

        tabs = gui.add_tab_group()
        with tabs.add_tab("Teach"):
            self.hint = gui.add_html("")
            self.move_kind = gui.add_dropdown(
                "Move",
                tuple(MOVE_LABELS[k] for k in MOVE_MENU),
                initial_value=MOVE_LABELS["move_close"],
            )
            self.move_kind.on_update(self._move_kind_changed)
            self.mark = gui.add_checkbox("Taps mark features", False)
            self.mark.on_update(self._mark_changed)
            self.teach: dict[str, viser.GuiButtonHandle] = {}
            with gui.add_folder("Robot, do this", expand_by_default=True):
                for action in ("draw_attention", *PLAIN_ACTIONS):
                    b = gui.add_button(
                        ACTION_LABELS[action], color="indigo" if action != "wait" else "gray"
                    )
                    b.on_click(self._press(action))
                    self.teach[action] = b
                self.clear = gui.add_button("Clear selection", color="gray")
            self.clear.on_click(lambda ev: self.app.clear(self.id))
        with tabs.add_tab("Session"):
            self.start = gui.add_button("Start", color="green")
            self.start.on_click(lambda ev: self.app.toggle_pause(self.id))
            self.next_round = gui.add_button("Next round...", color="orange")
            self.next_round.on_click(lambda ev: self.app.confirm_next_round(self.id))
            self.condition = gui.add_dropdown("Condition", CONDITIONS, initial_value="supervised")
            self.condition.on_update(self._control_from("condition", lambda: self.condition.value))
            self.window = gui.add_dropdown(
                "Window",
                tuple(window_label(w) for w in WINDOW_CHOICES),
                initial_value=window_label(2.0),
            )
            self.window.on_update(self._control_from("window", lambda: self.window.value))
            self.child_speed = gui.add_slider(
                "Child speed", min=0.25, max=3.0, step=0.25, initial_value=1.0
            )
            self.child_speed.on_update(
                self._control_from("child_speed", lambda: float(self.child_speed.value))
            )
            self.memory = gui.add_text("Memory file", str(app.memory_path))
            self.save = gui.add_button("Save memory", color="teal")
            self.save.on_click(
                lambda ev: self.app.send_control(self.id, "save_memory", self.memory.value)
            )
            self.load = gui.add_button("Load memory", color="teal")
            self.load.on_click(
                lambda ev: self.app.send_control(self.id, "load_memory", self.memory.value)
            )
            self.reset = gui.add_button("Reset memory...", color="gray")
            self.reset.on_click(lambda ev: self.app.confirm_reset(self.id))
        with tabs.add_tab("Log"):
            self.log = gui.add_html("")
        with tabs.add_tab("Plots"):
            self.acceptance, self.interventions = add_plots(gui)
        self.acting_widgets: list[Any] = [
            *self.teach.values(), self.clear, self.start, self.next_round, self.condition, self.window,
            self.child_speed, self.save, self.load, self.reset, self.move_kind, self.mark,
        ]  # fmt: skip
        self.style = gui.add_html(self._css())
        hotkeys: tuple[tuple[str, HotkeyKey, str], ...] = (
            ("Do it", "space", "do_it"),
            ("Cancel", "escape", "cancel"),
            ("Not now", "N", "skip"),
        )
        for label, hotkey, response in hotkeys:
            cmd = gui.add_command(
                f"{label} (proposal)",
                hotkey=hotkey,
                description=f"{label} for the proposal on screen",
            )
            cmd.on_trigger(self._hotkey(response))

    # ------------------------------------------------------------------------ answer buttons
    def _make_answers(self, pid: int | None) -> tuple[viser.GuiButtonHandle, ...]:
        """Answer buttons made for proposal ``pid``: a press on them answers that proposal and no
        other. A new proposal gets new buttons, so a press meant for one that just ran (the click
        was on its way) can never land on the next one: the session sees the id the page showed."""
        gui = self.client.gui
        off = pid is None
        o = self._answer_order
        with self.answer_folder:
            cancel = gui.add_button(
                "Cancel",
                color="red",
                disabled=off,
                hint="Wrong, don't do it (-1). Esc",
                order=o + 0.1,
            )
            skip = gui.add_button(
                "Not now",
                color="yellow",
                disabled=off,
                hint="Fine, but wait (+1 wait). N",
                order=o + 0.2,
            )
            do_it = gui.add_button(
                "Do it", color="green", disabled=off, hint="Execute now (+1). Space", order=o + 0.3
            )
            remove = gui.add_button(
                "Remove this memory...", color="gray", disabled=off, order=o + 0.5
            )
        cancel.on_click(lambda ev: self.app.respond(self.id, "cancel", pressed=pid))
        skip.on_click(lambda ev: self.app.respond(self.id, "skip", pressed=pid))
        do_it.on_click(lambda ev: self.app.respond(self.id, "do_it", pressed=pid))
        remove.on_click(lambda ev: self.app.confirm_remove(self.id, pressed=pid))
        self.answers_pid = pid
        return cancel, skip, do_it, remove

    def _renew_answers(self, pid: int | None) -> None:
        old = (self.cancel, self.skip, self.do_it, self.remove)
        self.cancel, self.skip, self.do_it, self.remove = self._make_answers(pid)
        for b in old:
            self.push.forget(b)
            b.remove()
        self.push.set(self.style, "content", self._css())

    def _css(self) -> str:
        ids = {
            k: _uuid(b)
            for k, b in (("cancel", self.cancel), ("skip", self.skip), ("do_it", self.do_it))
        }
        touch = [
            u
            for u in (
                _uuid(b)
                for b in (
                    *self.teach.values(),
                    self.clear,
                    self.take_over,
                    self.start,
                    self.remove,
                    self.undo,
                )
            )
            if u
        ]
        big = [u for u in ids.values() if u]
        grid = [u for u in (_uuid(b) for b in (*self.teach.values(), self.clear)) if u]
        return panels.big_button_css(
            big=big,
            row=big if len(big) == 3 else [],
            card=ids["cancel"],
            touch=touch,
            grid=grid,
            dark_text=[ids["skip"]] if ids["skip"] else [],
        )

    def _ask_sight(self, pid: int | None, acting: bool) -> None:
        """After this frame's messages, ask the page to answer: once it has, it shows them (the
        messages are handled in order), so the proposal could be seen and the panel is live."""
        key = (pid, acting)
        if self._sight_asked == key:
            return
        self._sight_asked = key
        if acting:
            self.app.ask_sight(self, pid)

    # ------------------------------------------------------------------------ callbacks
    def _press(self, action: str) -> Callable[[Any], None]:
        return lambda ev: self.app.press(self.id, action)

    def _hotkey(self, response: str) -> Callable[[Any], None]:
        return lambda ev: self.app.hotkey(self.id, response, pressed=self.sighted_pid)

    def _move_kind_changed(self, ev: Any) -> None:
        if ev.client_id is not None:
            kind: MoveKind = {v: k for k, v in MOVE_LABELS.items()}[self.move_kind.value]
            self.app.set_move_kind(self.id, kind)

    def _mark_changed(self, ev: Any) -> None:
        if ev.client_id is not None:
            self.app.set_mark_features(self.id, bool(self.mark.value))

    def _control_from(self, name: str, value: Callable[[], Any]) -> Callable[[Any], None]:
        def cb(ev: Any) -> None:
            if ev.client_id is not None:  # None: the render thread mirroring the session's state
                self.app.send_control(self.id, name, value())

        return cb

    # ------------------------------------------------------------------------ drawing
    def update(self, f: Frame, app: TabletApp) -> None:
        p = self.push
        role = app.supervisor.roles.role(self.id)
        acting = role == "supervisor"
        p.set(
            self.role,
            "content",
            panels.role_html(role, app.supervisor.roles.attending, over=app.ending.over),
        )
        p.set(self.take_over, "visible", not acting)
        p.set(self.status, "content", f.status)
        p.set(self.bubble, "content", f.bubble)
        p.set(self.undo, "visible", acting and f.undo is not None)
        if f.undo is not None:
            p.set(self.undo, "label", f"Undo: {f.undo}")
        if f.proposal_id != self.answers_pid:
            self._renew_answers(f.proposal_id)
        for b in (self.cancel, self.skip, self.do_it, self.remove):
            p.set(b, "disabled", not (acting and f.has_proposal))
        for w in self.acting_widgets:
            p.set(w, "disabled", not acting)
        p.set(
            self.hint,
            "content",
            f.hint if acting else panels.hint_html("Observing: the board and log are live."),
        )
        p.set(self.log, "content", f.log)
        p.set(self.mark, "value", app.controls.mark_features)
        p.set(self.move_kind, "value", MOVE_LABELS[app.controls.move_kind])
        v = f.view
        if v is not None:
            label = "Start" if not f.started else ("Resume" if v.paused else "Pause")
            p.set(self.start, "label", label)
            p.set(self.start, "color", "green" if v.paused else "orange")
            p.set(self.condition, "value", v.condition)
            if v.window_s in WINDOW_CHOICES:
                p.set(self.window, "value", window_label(v.window_s))
        self._ask_sight(f.proposal_id, acting)

    def update_plots(
        self, data: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
    ) -> None:
        self.acceptance.data = data[0]
        self.interventions.data = data[1]


class TabletApp:
    """The viser server of the tablet, its board, its browsers' panels and its render thread."""

    def __init__(
        self,
        web: FoodWeb,
        *,
        supervisor: GuiSupervisor | None = None,
        host: str = "127.0.0.1",
        port: int = 8080,
        speed: float = 1.0,
        memory_path: Path | None = None,
        fps: float = FPS,
        token: str | None = None,
        on_answers: Callable[[Answers], None] | None = None,
        tlx_after_round: bool = False,
    ) -> None:
        """``on_answers``: where questionnaire answers go (e.g. ``Session.answer``, which also logs
        them after the session's end; default: the supervisor's command queue).
        ``tlx_after_round``: ask the NASA-TLX after every round, not only at the session's end."""
        self.web = web
        self.supervisor = supervisor or GuiSupervisor()
        self.speed = speed
        self.memory_path = memory_path or Path("memory.json")
        self.fps = fps
        self.controls = TabletControls(animals=web.animals, items=web.names)
        # the interlock holds until the acting page confirms it shows the session, and proposals
        # count down only once it shows them (see ask_sight)
        self._ready_client: int | None = None
        self._sight_seq = itertools.count(1)
        self._sight_last: dict[int, int] = {}
        self._sight_pool = ThreadPoolExecutor(max_workers=4, thread_name_prefix="tablet-sight")
        self.supervisor.ready = self._acting_page_ready
        self.supervisor.confirms_sight = True
        self.radii = {i.name: i.radius for i in web.items}
        # token, Host and Origin checked on every request to this port
        self.door, self.server = served_behind_door(host, port, token)
        self.pulse = Pulse(lambda: self.supervisor.roles.acting)
        self.pulse.attach(self.server)
        self.supervisor.pulse = self.pulse
        self.server.gui.configure_theme(
            show_logo=False, show_share_button=False, brand_color=(255, 140, 0)
        )
        self.server.gui.set_panel_label("Sandtray supervisor")
        self.server.gui.main_panel.dock_right()
        self.server.gui.main_panel.set_width(DESKTOP_PANEL_PX)
        pos, look = camera_pose(1.0, FOV)
        self.server.initial_camera.fov = FOV
        self.server.initial_camera.position = pos
        self.server.initial_camera.look_at = look
        self.server.initial_camera.up = (0.0, 1.0, 0.0)
        self.board = Board(
            self.server,
            web,
            on_item_tap=self.tap_item,
            on_board_tap=self.tap_board,
            on_drag=self.drag,
        )
        self._panels: dict[int, ClientPanel] = {}
        self._panels_lock = threading.Lock()
        self._log: deque[str] = deque(maxlen=50)
        self._plot_points: list[tuple[float, float, float]] = []
        self._decisions: deque[tuple[float, bool]] = deque(maxlen=10)
        self._interventions: deque[float] = deque()
        self._round_offset = 0.0
        self._last_round_t = 0.0
        self._next_plot_t = PLOT_EVERY_S
        self._plots_dirty = False
        self._motion: (
            tuple[str, tuple[float, float], tuple[float, float] | None, float, float] | None
        ) = None
        self._drag: tuple[str, tuple[float, float]] | None = None
        self._started = False
        self.ending = Ending(
            submit=self._submit_all, on_answers=on_answers, tlx_after_round=tlx_after_round
        )
        self._undo: tuple[str, float] | None = None
        """(action, until) of the supervisor's last command while it can be undone (monotonic)."""
        self._errors: deque[tuple[int | None, str]] = deque()
        self._course: deque[tuple[str, str, panels.NoticeColour, float]] = deque(maxlen=2)
        """(title, text, colour, until) of the banners telling the session's course (monotonic)."""
        self.frames = 0
        self.frame_seconds: deque[float] = deque(maxlen=2000)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.server.on_client_connect(self._connected)
        self.server.on_client_disconnect(self._disconnected)

    # ------------------------------------------------------------------------ lifecycle
    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        return page_url(self.door, self.server)

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._loop, name="tablet-render", daemon=True)
            self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self.supervisor.wake.set()
        if self._thread is not None:
            self._thread.join(2.0)
        self.pulse.stop()
        self._sight_pool.shutdown(wait=False, cancel_futures=True)
        self.server.stop()

    # ------------------------------------------------------------------------ browsers
    def _connected(self, client: viser.ClientHandle) -> None:
        self.supervisor.roles.connect(client.client_id)
        panel = ClientPanel(self, client)
        with self._panels_lock:
            self._panels[client.client_id] = panel

        @client.camera.on_update
        def _(cam: viser.CameraHandle) -> None:
            self._fix_camera(cam)

        self.supervisor.wake.set()

    def _disconnected(self, client: viser.ClientHandle) -> None:
        self.supervisor.roles.disconnect(client.client_id)
        with self._panels_lock:
            self._panels.pop(client.client_id, None)
        self.supervisor.wake.set()

    def camera_for(self, cam: viser.CameraHandle) -> tuple[tuple[float, float, float], ...]:
        """(position, look_at) of this browser's fixed camera, for its layout."""
        with self._panels_lock:
            panel = self._panels.get(cam.client.client_id)
        band = board_band(panel.layout if panel is not None else None, cam.image_height)
        return camera_pose(cam.aspect, FOV, band)

    def _fit_layout(self, cam: viser.CameraHandle) -> None:
        """Give this browser the layout of its viewport (see :mod:`supervisor_ui.gui.layout`)."""
        with self._panels_lock:
            panel = self._panels.get(cam.client.client_id)
        w, h = cam.image_width, cam.image_height
        if panel is None or w <= 0 or h <= 0:
            return
        cur = panel.layout
        wanted = layout_for(w + (cur.panel_width if cur.docked else 0.0), h)
        if wanted == cur:
            return
        panel.layout = wanted
        main = panel.client.gui.main_panel
        if wanted.panel_top is None:
            main.dock_right()
            main.set_width(wanted.panel_width)
        else:
            main.float(
                x=0, y=wanted.panel_top, width=wanted.panel_width, height=h - wanted.panel_top
            )

    def _fix_camera(self, cam: viser.CameraHandle) -> None:
        """Keep every browser's camera straight above the board: no orbit, no zoom, no pan."""
        try:
            if not cam.aspect > 0:
                return
        except (AssertionError, ZeroDivisionError):
            return
        self._fit_layout(cam)
        pos, look = self.camera_for(cam)
        dist = pos[2]
        if not np.allclose(cam.up_direction, (0.0, 1.0, 0.0)):
            cam.up_direction = (0.0, 1.0, 0.0)
        if abs(cam.fov - FOV) > 1e-4:
            cam.fov = FOV
        if not (
            np.allclose(cam.position, pos, atol=1e-4) and np.allclose(cam.look_at, look, atol=1e-4)
        ):
            cam.look_at = look
            cam.position = pos
        if abs(cam.max_orbit_distance - dist) > 1e-6 or abs(cam.min_orbit_distance - dist) > 1e-6:
            cam.max_orbit_distance = max(dist, cam.min_orbit_distance)
            cam.min_orbit_distance = dist
            cam.max_orbit_distance = dist

    def take_over(self, client: int) -> None:
        self.supervisor.roles.take_over(client)
        self.supervisor.wake.set()

    # ------------------------------------------------------------------------ what the page shows
    def _acting_page_ready(self) -> bool:
        acting = self.supervisor.roles.acting
        return acting is not None and acting == self._ready_client

    def ask_sight(self, panel: ClientPanel, pid: int | None) -> None:
        """Ask ``panel``'s page to answer once it has handled this frame (render thread)."""
        self._sight_pool.submit(self._sight, panel, pid, next(self._sight_seq))

    def _sight(self, panel: ClientPanel, pid: int | None, seq: int) -> None:
        """The round trip: viser handles a page's messages in order, so when the page answers a
        read of its storage, it has drawn everything sent before (the panel, the proposal)."""
        try:
            panel.client.local_storage.get_item("sandtray-sight", timeout=SIGHT_TIMEOUT_S)
        except (RuntimeError, TimeoutError):
            panel._sight_asked = None  # gone, or too slow: ask again next frame
            return
        if seq < self._sight_last.get(panel.id, 0) or not self.supervisor.roles.may_act(panel.id):
            return
        self._sight_last[panel.id] = seq
        panel.sighted_pid = pid
        current = self.supervisor.tracker.current
        if pid is not None and current is not None and current.id == pid:
            # queued before the page counts as ready: both reach the session in one poll
            self.supervisor.submit(Seen(pid))
        self._ready_client = panel.id
        self.supervisor.wake.set()

    # ------------------------------------------------------------------------ inputs -> commands
    def _submit(self, commands: list[Command]) -> None:
        if commands:
            self.supervisor.submit(commands)
            for cmd in commands:
                if isinstance(cmd, Select):  # the supervisor's own command: undoable for a while
                    self._undo = (
                        cmd.action,
                        time.monotonic() + UNDO_WINDOW_S / max(self.speed, 1e-6),
                    )
        self.supervisor.wake.set()

    def _submit_all(self, commands: Sequence[Command]) -> None:
        self._submit(list(commands))

    @property
    def closed(self) -> threading.Event:
        """Set when the supervisor closes the finished session on the tablet."""
        return self.ending.closed

    def wait_closed(self, *, idle_s: float = 10.0) -> None:
        """After the session's end: wait until the supervisor closes it on the tablet (summary,
        questionnaire), or until no browser has been connected for ``idle_s``."""
        alone_since: float | None = None
        while not self.closed.wait(0.25):
            if self.server.get_clients():
                alone_since = None
            elif alone_since is None:
                alone_since = time.monotonic()
            elif time.monotonic() - alone_since > idle_s:
                return

    def undo(self, client: int) -> None:
        """The Undo button: take back the command just sent (the session checks it is still young)."""
        u = self._undo
        if not self.supervisor.roles.may_act(client) or u is None:
            return
        self._undo = None
        self.supervisor.submit(Undo(u[0]))
        self.supervisor.wake.set()

    def _alive(self) -> frozenset[str]:
        v = self.supervisor.view
        return v.alive if v is not None else frozenset(self.web.names)

    def respond(self, client: int, response: Response, *, pressed: int | None) -> None:
        """An answer button of proposal ``pressed`` (None: the disabled set, no proposal)."""
        if not self.supervisor.roles.may_act(client) or pressed is None:
            return
        tracker = self.supervisor.tracker
        current = tracker.current
        out = self.controls.respond(
            response, current, pressed=pressed, ended=tracker.ended.get(pressed)
        )
        if current is None or current.id != pressed:
            self._say_too_late(pressed)
        self._submit(out)

    def _say_too_late(self, pid: int) -> None:
        """Tell the supervisor, in the bubble, that their press came after proposal ``pid`` ended."""
        tracker = self.supervisor.tracker
        current = tracker.current
        v = self.supervisor.view
        tracker.outcome = Outcome(
            too_late(tracker.ended.get(pid)),
            "bad",
            None if current is None else current.id,
            v.t if v is not None else 0.0,
        )

    def hotkey(self, client: int, response: str, *, pressed: int | None) -> None:
        """Space / Esc / N, for the proposal this page confirmed it shows. Esc with no proposal on
        screen clears the selection instead."""
        if not self.supervisor.roles.may_act(client):
            return
        if self.supervisor.tracker.current is None and pressed is None:
            if response == "cancel":
                self._submit(self.controls.clear())
            return
        self.respond(client, response, pressed=pressed)  # type: ignore[arg-type]

    def tap_item(self, name: str, client: int, at: tuple[float, float] | None = None) -> None:
        """A tap on an item; in a cluster (several items under the tap) the supervisor picks."""
        if not self.supervisor.roles.may_act(client):
            return
        v = self.supervisor.view
        under = items_under(at, v.positions, self.radii) if at is not None and v is not None else []
        if len(under) > 1:
            self._pick(client, "Which one did you tap?", under, lambda n: self._tapped(n, client))
            return
        self._tapped(name, client)

    def _tapped(self, name: str, client: int) -> None:
        if self.supervisor.roles.may_act(client):
            self._submit(self.controls.tap_item(
                name, proposal=self.supervisor.tracker.current, alive=self._alive(), now=time.monotonic()
            ))  # fmt: skip

    def tap_board(self, x: float, y: float, client: int) -> None:
        """A tap on the board plane: on (or right next to) an item counts as a tap on it."""
        if not self.supervisor.roles.may_act(client):
            return
        v = self.supervisor.view
        item = nearest_item((x, y), v.positions, self.radii) if v is not None else None
        if item is not None:
            self.tap_item(item, client, (x, y))
        else:
            self._submit(self.controls.tap_board(time.monotonic()))

    def _pick(
        self, client: int, title: str, names: list[str], on_pick: Callable[[str], None]
    ) -> None:
        """Ask which of the items under a tap was meant (a cluster). The proposal on screen, if any,
        waits meanwhile: a question must not let it run under the supervisor's fingers."""
        with self._panels_lock:
            panel = self._panels.get(client)
        if panel is None:
            return
        p = self.supervisor.tracker.current
        if p is not None:
            self._submit(self.controls.hold(p, time.monotonic()))
        gui = panel.client.gui
        with gui.add_modal(title) as modal:
            buttons = []
            for name in names:
                b = gui.add_button(panels.item_label(name, self.web), color="indigo")
                buttons.append(b)

                def chosen(ev: Any, name: str = name) -> None:
                    modal.close()
                    on_pick(name)

                b.on_click(chosen)
            none = gui.add_button("None of these", color="gray")
            gui.add_html(
                panels.big_button_css(touch=[u for u in map(_uuid, [*buttons, none]) if u])
            )

        @none.on_click
        def _(ev: Any) -> None:
            modal.close()
            self.clear(client)

    def drag(self, animal: str, phase: str, at: tuple[float, float], client: int) -> None:
        if not self.supervisor.roles.may_act(client):
            return
        now = time.monotonic()
        proposal = self.supervisor.tracker.current
        if phase == "start":
            self._drag = (animal, at)
            self._submit(self.controls.drag_started(animal, proposal=proposal, now=now))
        elif phase == "update":
            self._drag = (animal, at)
            self.supervisor.wake.set()
        else:
            self._drag = None
            v = self.supervisor.view
            under = (
                items_under(at, v.positions, self.radii, slack=0.03, exclude=animal)
                if v is not None
                else []
            )
            if len(under) > 1:
                self._pick(
                    client, f"Move the {animal} to which one?", under,
                    lambda n: self._dropped(animal, n, client),
                )  # fmt: skip
                return
            self._dropped(animal, under[0] if under else None, client)

    def _dropped(self, animal: str, target: str | None, client: int) -> None:
        if self.supervisor.roles.may_act(client):
            self._submit(self.controls.drop(
                animal, target, proposal=self.supervisor.tracker.current, alive=self._alive(),
                now=time.monotonic(),
            ))  # fmt: skip

    def press(self, client: int, action: str) -> None:
        if self.supervisor.roles.may_act(client):
            self._submit(self.controls.press(
                action, proposal=self.supervisor.tracker.current, alive=self._alive(), now=time.monotonic()
            ))  # fmt: skip

    def clear(self, client: int) -> None:
        if self.supervisor.roles.may_act(client):
            self._submit(self.controls.clear())

    def set_move_kind(self, client: int, kind: MoveKind) -> None:
        if self.supervisor.roles.may_act(client):
            self.controls.set_move_kind(kind)

    def set_mark_features(self, client: int, on: bool) -> None:
        if self.supervisor.roles.may_act(client):
            self.controls.set_mark_features(on)

    def send_control(self, client: int, name: str, value: Any = None) -> None:
        if not self.supervisor.roles.may_act(client):
            return
        try:
            cmd = control(name, value)
        except ValueError as e:
            self._errors.append((client, str(e)))
            self.supervisor.wake.set()
            return
        self._submit([cmd])

    def toggle_pause(self, client: int) -> None:
        v = self.supervisor.view
        if v is not None and v.paused:
            self._started = True
            self.send_control(client, "resume")
        else:
            self.send_control(client, "pause")

    # ------------------------------------------------------------------------ confirmations
    def _confirm(
        self,
        client: int,
        title: str,
        text: str,
        yes: str,
        on_yes: Callable[[], None],
        *,
        on_keep: Callable[[], None] | None = None,
    ) -> None:
        with self._panels_lock:
            panel = self._panels.get(client)
        if panel is None or not self.supervisor.roles.may_act(client):
            return
        gui = panel.client.gui
        with gui.add_modal(title) as modal:
            gui.add_markdown(text)
            ok = gui.add_button(yes, color="red")
            keep = gui.add_button("Keep", color="gray")

        @ok.on_click
        def _(ev: Any) -> None:
            modal.close()
            on_yes()

        @keep.on_click
        def _(ev: Any) -> None:
            modal.close()
            if on_keep is not None:
                on_keep()

    def confirm_remove(self, client: int, *, pressed: int | None) -> None:
        """Ask before removing; the proposal's countdown stops while the dialog is open."""
        if not self.supervisor.roles.may_act(client) or pressed is None:
            return
        p = self.supervisor.tracker.current
        if p is None or p.id != pressed:
            self._say_too_late(pressed)
            self.supervisor.wake.set()
            return
        self._submit(self.controls.hold(p, time.monotonic()))
        self._confirm(
            client, "Remove this memory?",
            f"Delete the robot's memory closest to **{p.sentence}** here, so it stops proposing it "
            "in situations like this one. This cannot be undone.",
            "Remove it", lambda: self.respond(client, "remove", pressed=pressed),
            on_keep=lambda: self.clear(client),
        )  # fmt: skip

    def confirm_next_round(self, client: int) -> None:
        self._confirm(
            client, "End this round?", "The round ends now and the next one starts.", "Next round",
            lambda: self.send_control(client, "next_round"),
        )  # fmt: skip

    def confirm_reset(self, client: int) -> None:
        self._confirm(
            client, "Reset the robot's memory?",
            "Everything the robot learned is forgotten (save it first to keep it).", "Reset",
            lambda: self.send_control(client, "reset_memory"),
        )  # fmt: skip

    # ------------------------------------------------------------------------ rendering
    def _loop(self) -> None:
        period = 1.0 / self.fps
        failures = 0
        while not self._stop.is_set():
            self.supervisor.wake.wait(period)
            self.supervisor.wake.clear()
            if self._stop.is_set():
                break
            t0 = time.perf_counter()
            try:
                self.render()
                failures = 0
            except Exception:  # a drawing bug must not kill the tablet; say it once per burst
                failures += 1
                if failures == 1:
                    traceback.print_exc()
            self.frame_seconds.append(time.perf_counter() - t0)
            self.frames += 1

    def render(self) -> None:
        """Draw one frame (render thread; also callable directly from tests)."""
        for ev in self.supervisor.drain_events():
            self._absorb(ev)
        self._submit_expired()
        sup = self.supervisor
        if sup.view is not None and not self.ending.over:
            self._advance_plots(self._round_offset + sup.view.t)
        v = self.ending.final_view(sup.view)
        proposal = sup.tracker.current
        outcome = sup.tracker.outcome
        fb = self.controls.feedback
        frame = Frame(
            view=v,
            status=panels.status_html(v, started=self._started) + self._course_html(),
            bubble=panels.bubble_html(
                proposal,
                outcome,
                t=v.t if v is not None else 0.0,
                paused=v.paused if v is not None else False,
                speed=self.speed,
                condition=v.condition if v is not None else "supervised",
                attending=sup.attending,
            ),
            has_proposal=proposal is not None,
            proposal_id=None if proposal is None else proposal.id,
            hint=panels.hint_html(fb.text if fb else None, fb.tone if fb else "info"),
            undo=self._undoable(),
            log=panels.log_html(list(self._log)),
            started=self._started,
        )
        if v is not None:
            self.board.update(self._board_state(v, proposal))
        with self._panels_lock:
            current = list(self._panels.values())
        plots = self._plot_data() if self._plots_dirty else None
        self._plots_dirty = False
        self.ending.render(current, sup.roles.acting, plots or self._plot_data())
        errors = list(self._errors)
        self._errors.clear()
        for panel in current:
            try:
                panel.update(frame, self)
                if plots is not None:
                    panel.update_plots(plots)
                for client, message in errors:
                    if client is None or client == panel.id:
                        panel.client.add_notification(
                            "Not done", message, color="red", auto_close_seconds=5.0
                        )
            except Exception:  # a browser that left mid-frame
                continue

    def _course_html(self) -> str:
        now = time.monotonic()
        return "".join(
            panels.course_html(title, text, colour)
            for title, text, colour, until in list(self._course)
            if now <= until or (self.ending.over and title == "Session over")
        )

    def _undoable(self) -> str | None:
        u = self._undo
        if u is None or time.monotonic() > u[1]:
            self._undo = None
            return None
        return sentence_of(u[0])

    def _submit_expired(self) -> None:
        expired = self.controls.expire(time.monotonic())
        if expired:
            self.supervisor.submit(expired)

    def _board_state(self, v: SessionView, proposal: Any) -> BoardState:
        positions = dict(v.positions)
        moving = None
        m = self._motion
        if m is not None:
            subject, origin, dest, t0, dur = m
            if v.robot_action is None or v.t > t0 + dur + 1e-6:
                self._motion = None
            else:
                moving = subject
                if dest is not None and dur > 0:
                    a = min(1.0, max(0.0, (v.t - t0) / dur))
                    positions[subject] = (
                        origin[0] + a * (dest[0] - origin[0]),
                        origin[1] + a * (dest[1] - origin[1]),
                    )
        chosen, features, _ = self.controls.snapshot()
        touched = None
        if v.last_child_touch is not None and v.t - v.last_child_touch[1] <= 1.5:
            touched = v.last_child_touch[0]
        move = None
        if proposal is not None and proposal.is_move and proposal.subject and proposal.destination:
            move = (proposal.subject, proposal.destination)
        return BoardState(
            positions=positions, energies=v.energies, alive=v.alive,
            proposal_items=frozenset(proposal.highlights) if proposal is not None else frozenset(),
            proposal_move=move, subject=chosen, features=features, touched=touched,
            robot_moving=moving, gaze=v.child_gaze, drag=self._drag,
        )  # fmt: skip

    def _absorb(self, ev: dict[str, Any]) -> None:
        """Fold one event into the log, the plots and the robot's motion."""
        kind = ev.get("type")
        t = float(ev.get("t", 0.0))
        v0 = self.supervisor.view
        self.ending.absorb(ev, rounds=v0.rounds if v0 is not None else None)
        line = panels.describe_event(ev)
        if line is not None:
            self._log.append(f"R{ev.get('round', 0)} {t:6.1f}s  {line}")
        notice = panels.course_notice(ev, v0.rounds if v0 is not None else None)
        if notice is not None:
            self._course.append((*notice, time.monotonic() + COURSE_SHOWN_S))
        if kind == "round_start":
            self._round_offset += self._last_round_t
            self._last_round_t = 0.0
            self._motion = None
        self._last_round_t = max(self._last_round_t, t)
        st = self._round_offset + t
        if kind == "response":
            r = ev.get("response")
            if r in ("none", "do_it", "cancel", "skip", "remove"):
                self._decisions.append((st, r in ("none", "do_it")))
            if r in ("cancel", "skip", "do_it", "remove"):
                self._interventions.append(st)
        elif kind == "reward" and ev.get("source") == "teacher":
            self._interventions.append(st)
        elif kind == "execute":
            action = str(ev.get("action", ""))
            key = ActionKey.parse(action)
            rest = key.items
            if rest and key.kind in HINT_KINDS:
                v = self.supervisor.view
                origin = v.positions.get(rest[0], (0.0, 0.0)) if v is not None else (0.0, 0.0)
                dest = ev.get("destination")
                self._motion = (
                    rest[0], origin, None if dest is None else (float(dest[0]), float(dest[1])),
                    t, float(ev.get("duration", 0.0)),
                )  # fmt: skip
        elif kind == "error" and ev.get("source") == "supervisor":
            late = _NOT_ON_SCREEN.match(str(ev.get("message")))
            if late is not None:  # a press that crossed the proposal's end: say so in the bubble
                self._say_too_late(int(late.group(1)))
            else:
                self._errors.append((self.supervisor.roles.acting, str(ev.get("message"))))
        elif kind == "undo":
            self.controls.feedback = Feedback(
                f"Undone: {sentence_of(str(ev.get('action')))}. The robot forgets it."
            )
        elif kind == "round_end":
            self._undo = None
        elif kind == "control" and ev.get("name") == "resume":
            self._started = True
        self._advance_plots(st)

    def _advance_plots(self, st: float) -> None:
        """Sample the plots up to session time ``st`` (also when no event comes: a quiet board)."""
        while st >= self._next_plot_t:
            self._sample_plots(self._next_plot_t)
            self._next_plot_t += PLOT_EVERY_S

    def _sample_plots(self, st: float) -> None:
        while self._interventions and self._interventions[0] < st - 60.0:
            self._interventions.popleft()
        per_min = len(self._interventions) / min(1.0, max(st, 1e-9) / 60.0)
        accepted = [ok for _, ok in self._decisions]
        ratio = sum(accepted) / len(accepted) if accepted else math.nan
        self._plot_points.append((st / 60.0, ratio, per_min))
        self._plots_dirty = True

    def _plot_data(self) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
        pts = np.array(self._plot_points[-720:], dtype=float).reshape(-1, 3)
        x = pts[:, 0]
        return (x, pts[:, 1]), (x, pts[:, 2])
