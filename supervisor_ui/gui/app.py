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

import math
import secrets
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import viser
import viser.uplot
from viser._messages import HotkeyKey

from sandtray.api.access import check_token, is_loopback
from sandtray.foodweb import FoodWeb
from sandtray.supervision import CONDITIONS, Command, Response, SessionView
from supervisor_ui.gui import panels
from supervisor_ui.gui.board import Board, BoardState, Pusher, camera_pose, nearest_item
from supervisor_ui.gui.controls import (
    MOVE_KINDS,
    PLAIN_ACTIONS,
    WINDOW_CHOICES,
    MoveKind,
    TabletControls,
    control,
    window_label,
)
from supervisor_ui.gui.door import Door, guarded
from supervisor_ui.gui.pulse import Pulse
from supervisor_ui.gui.seat import add_seat_button
from supervisor_ui.gui.supervisor import GuiSupervisor

FPS = 25.0
#: Vertical field of view of the fixed camera: narrow, so the view is nearly orthographic.
FOV = math.radians(20.0)
#: Seconds of game time between two points of the live plots.
PLOT_EVERY_S = 5.0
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
    hint: str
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
        gui = client.gui
        self.role = gui.add_html("")
        self.take_over = add_seat_button(gui, lambda: self.app.take_over(self.id))
        self.status = gui.add_html("")
        self.bubble = gui.add_html("")
        with gui.add_folder("Your answer", expand_by_default=True):
            self.cancel = gui.add_button(
                "Cancel", color="red", disabled=True, hint="Wrong, don't do it (-1). Esc"
            )
            self.skip = gui.add_button(
                "Not now", color="yellow", disabled=True, hint="Fine, but wait (+1 wait). N"
            )
            self.do_it = gui.add_button(
                "Do it", color="green", disabled=True, hint="Execute now (+1). Space"
            )
        self.remove = gui.add_button("Remove this memory...", color="gray", disabled=True)
        self.cancel.on_click(lambda ev: self.app.respond(self.id, "cancel"))
        self.skip.on_click(lambda ev: self.app.respond(self.id, "skip"))
        self.do_it.on_click(lambda ev: self.app.respond(self.id, "do_it"))
        self.remove.on_click(lambda ev: self.app.confirm_remove(self.id))

        tabs = gui.add_tab_group()
        with tabs.add_tab("Teach"):
            self.hint = gui.add_html("")
            self.move_kind = gui.add_dropdown(
                "Move",
                tuple(MOVE_LABELS[k] for k in MOVE_KINDS),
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
            empty = (np.zeros(1), np.zeros(1))
            self.acceptance = gui.add_uplot(
                empty,
                (viser.uplot.Series(label="minutes"), viser.uplot.Series(label="accepted", stroke="#2f9e44", width=2)),
                title="Acceptance (last 10 proposals)", aspect=2.0,
                scales={"y": viser.uplot.Scale(auto=False, range=(0.0, 1.0))},
            )  # fmt: skip
            self.interventions = gui.add_uplot(
                empty,
                (viser.uplot.Series(label="minutes"), viser.uplot.Series(label="per min", stroke="#e8590c", width=2)),
                title="Interventions per minute (last 60 s)", aspect=2.0,
            )  # fmt: skip
        self.acting_widgets: list[Any] = [
            *self.teach.values(), self.clear, self.start, self.next_round, self.condition, self.window,
            self.child_speed, self.save, self.load, self.reset, self.move_kind, self.mark,
        ]  # fmt: skip
        ids = {
            k: _uuid(b)
            for k, b in (("cancel", self.cancel), ("skip", self.skip), ("do_it", self.do_it))
        }
        touch = [
            u
            for u in (
                _uuid(b) for b in (*self.teach.values(), self.clear, self.take_over, self.start)
            )
            if u
        ]
        big = [u for u in ids.values() if u]
        grid = [u for u in (_uuid(b) for b in (*self.teach.values(), self.clear)) if u]
        self.style = gui.add_html(
            panels.big_button_css(
                big=big,
                row=big if len(big) == 3 else [],
                touch=touch,
                grid=grid,
                dark_text=[ids["skip"]] if ids["skip"] else [],
            )
        )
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

    # ------------------------------------------------------------------------ callbacks
    def _press(self, action: str) -> Callable[[Any], None]:
        return lambda ev: self.app.press(self.id, action)

    def _hotkey(self, response: str) -> Callable[[Any], None]:
        return lambda ev: self.app.hotkey(self.id, response)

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
        p.set(self.role, "content", panels.role_html(role, app.supervisor.roles.attending))
        p.set(self.take_over, "visible", not acting)
        p.set(self.status, "content", f.status)
        p.set(self.bubble, "content", f.bubble)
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
    ) -> None:
        self.web = web
        self.supervisor = supervisor or GuiSupervisor()
        self.speed = speed
        self.memory_path = memory_path or Path("memory.json")
        self.fps = fps
        self.controls = TabletControls(animals=web.animals, items=web.names)
        self.radii = {i.name: i.radius for i in web.items}
        if token is None and not is_loopback(host):
            token = secrets.token_urlsafe(18)
        self.door = Door(host, check_token(token))
        """Token, Host and Origin checks on every request to the tablet's port."""
        self.server = guarded(
            self.door, lambda: viser.ViserServer(host=host, port=port, verbose=False)
        )
        self.pulse = Pulse(lambda: self.supervisor.roles.acting)
        self.pulse.attach(self.server)
        self.supervisor.pulse = self.pulse
        self.server.gui.configure_theme(
            show_logo=False, show_share_button=False, brand_color=(255, 140, 0)
        )
        self.server.gui.set_panel_label("Sandtray supervisor")
        self.server.gui.main_panel.dock_right()
        self.server.gui.main_panel.set_width(440)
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
        self._errors: deque[tuple[int | None, str]] = deque()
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
        host = self.server.get_host()
        shown = "localhost" if host in ("127.0.0.1", "::1", "localhost") else host
        return self.door.url(f"http://{shown}:{self.port}")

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

    def _fix_camera(self, cam: viser.CameraHandle) -> None:
        """Keep every browser's camera straight above the board: no orbit, no zoom, no pan."""
        try:
            aspect = cam.aspect
        except (AssertionError, ZeroDivisionError):
            return
        pos, look = camera_pose(aspect, FOV)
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

    # ------------------------------------------------------------------------ inputs -> commands
    def _submit(self, commands: list[Command]) -> None:
        if commands:
            self.supervisor.submit(commands)
        self.supervisor.wake.set()

    def _alive(self) -> frozenset[str]:
        v = self.supervisor.view
        return v.alive if v is not None else frozenset(self.web.names)

    def respond(self, client: int, response: Response) -> None:
        if self.supervisor.roles.may_act(client):
            self._submit(self.controls.respond(response, self.supervisor.tracker.current))

    def hotkey(self, client: int, response: str) -> None:
        """Space / Esc / N. Esc with no proposal on screen clears the selection instead."""
        if not self.supervisor.roles.may_act(client):
            return
        if self.supervisor.tracker.current is None:
            if response == "cancel":
                self._submit(self.controls.clear())
            return
        self._submit(self.controls.respond(response, self.supervisor.tracker.current))  # type: ignore[arg-type]

    def tap_item(self, name: str, client: int) -> None:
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
            self.tap_item(item, client)
        else:
            self._submit(self.controls.tap_board(time.monotonic()))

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
            target = (
                nearest_item(at, v.positions, self.radii, slack=0.03, exclude=animal)
                if v is not None
                else None
            )
            self._submit(
                self.controls.drop(animal, target, proposal=proposal, alive=self._alive(), now=now)
            )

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
        self, client: int, title: str, text: str, yes: str, on_yes: Callable[[], None]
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

        keep.on_click(lambda ev: modal.close())

    def confirm_remove(self, client: int) -> None:
        p = self.supervisor.tracker.current
        if p is None:
            return
        self._confirm(
            client, "Remove this memory?",
            f"Delete the robot's memory closest to **{p.sentence}** here, so it stops proposing it "
            "in situations like this one. This cannot be undone.",
            "Remove it", lambda: self._submit(self.controls.respond("remove", p)),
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
        v = sup.view
        proposal = sup.tracker.current
        outcome = sup.tracker.outcome
        fb = self.controls.feedback
        frame = Frame(
            view=v,
            status=panels.status_html(v, started=self._started),
            bubble=panels.bubble_html(
                proposal,
                outcome,
                t=v.t if v is not None else 0.0,
                paused=v.paused if v is not None else False,
                speed=self.speed,
                condition=v.condition if v is not None else "supervised",
            ),
            has_proposal=proposal is not None,
            hint=panels.hint_html(fb.text if fb else None, fb.tone if fb else "info"),
            log=panels.log_html(list(self._log)),
            started=self._started,
        )
        if v is not None:
            self.board.update(self._board_state(v, proposal))
        with self._panels_lock:
            current = list(self._panels.values())
        plots = self._plot_data() if self._plots_dirty else None
        self._plots_dirty = False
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
        line = panels.describe_event(ev)
        if line is not None:
            self._log.append(f"R{ev.get('round', 0)} {t:6.1f}s  {line}")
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
            head, *rest = action.split(":")
            if rest and head in ("move_to", "move_close", "move_away", "draw_attention"):
                v = self.supervisor.view
                origin = v.positions.get(rest[0], (0.0, 0.0)) if v is not None else (0.0, 0.0)
                dest = ev.get("destination")
                self._motion = (
                    rest[0], origin, None if dest is None else (float(dest[0]), float(dest[1])),
                    t, float(ev.get("duration", 0.0)),
                )  # fmt: skip
        elif kind == "error" and ev.get("source") == "supervisor":
            self._errors.append((self.supervisor.roles.acting, str(ev.get("message"))))
        elif kind == "control" and ev.get("name") == "resume":
            self._started = True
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
