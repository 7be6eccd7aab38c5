"""One browser's control panel on the tablet: what it shows and which of its inputs go where.

Built when a browser connects and removed when it leaves (:class:`~supervisor_ui.gui.app.TabletApp`
keeps one per browser). The panel draws a :class:`Frame` the app computes once per frame for all
browsers, through its own :class:`~supervisor_ui.gui.board.Pusher`, so a browser gets only what
changed for it; its role (supervisor or observer) decides what it may press. Every input is handed
to the app, which checks the role and turns it into commands.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import viser

from sandtray.actions import MoveKind
from sandtray.contract import CONDITIONS, Response, SessionView
from sandtray.reasons import REASONS
from supervisor_ui.gui import panels
from supervisor_ui.gui.board import Pusher
from supervisor_ui.gui.controls import (
    MOVE_MENU,
    PLAIN_ACTIONS,
    WINDOW_CHOICES,
    window_label,
)
from supervisor_ui.gui.dom import uuid_of
from supervisor_ui.gui.layout import DESKTOP_PANEL_PX, Layout
from supervisor_ui.gui.plots import PlotData, add_plots
from supervisor_ui.gui.seat import add_seat_button

if TYPE_CHECKING:
    from supervisor_ui.gui.app import TabletApp

#: The keys of the answer hotkeys: values of viser's ``add_command(hotkey=...)``, whose type
#: (``HotkeyKey``) viser keeps in a private module, so the few keys used here are named again.
Hotkey = Literal["space", "escape", "N"]
#: The colours of the answer buttons, for ``add_button(color=...)`` (viser's type is private too).
ButtonColour = Literal["red", "yellow", "green", "gray"]
MOVE_LABELS: dict[MoveKind, str] = {
    "move_close": "close to",
    "move_to": "to (touching)",
    "move_away": "away from",
}
#: The answer buttons: label, colour, hint, what a press does, place in the card (the card's
#: order plus this). ``remove...`` opens the confirmation dialog.
ANSWERS: tuple[
    tuple[str, ButtonColour, str | None, Response | Literal["remove..."], float], ...
] = (
    ("Cancel", "red", "Wrong, don't do it (-1). Esc", "cancel", 0.1),
    ("Not now", "yellow", "Fine, but wait (+1 wait). N", "skip", 0.2),
    ("Do it", "green", "Execute now (+1). Space", "do_it", 0.3),
    ("Remove this memory...", "gray", None, "remove...", 0.5),
)
#: Where the reasons sit in the card: under its answers, after a small "Why?" label.
WHY_AT = 0.6
Callback = Callable[[Any], None]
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
    reasons: frozenset[str] = frozenset()
    """The reasons marked for the proposal on screen (names of :data:`REASONS`)."""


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
        with self.answer_folder:
            self.why = gui.add_html(panels.WHY_LABEL, order=o + WHY_AT)
        self.reasons: dict[str, viser.GuiButtonHandle] = {}
        """The reason buttons, made with the answer buttons for the same proposal."""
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
        hotkeys: tuple[tuple[str, Hotkey, str], ...] = (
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
        buttons = []
        with self.answer_folder:
            for label, colour, hint, response, at in ANSWERS:
                b = gui.add_button(label, color=colour, disabled=off, hint=hint, order=o + at)
                b.on_click(self._answer(response, pid))
                buttons.append(b)
            for k, (reason, words) in enumerate(REASONS.items()):
                r = gui.add_button(
                    words, color="gray", disabled=off, order=o + WHY_AT + 0.01 * (k + 1)
                )
                r.on_click(self._reason(reason, pid))
                self.reasons[reason] = r
        cancel, skip, do_it, remove = buttons
        self.answers_pid = pid
        return cancel, skip, do_it, remove

    def _renew_answers(self, pid: int | None) -> None:
        old = (self.cancel, self.skip, self.do_it, self.remove, *self.reasons.values())
        self.cancel, self.skip, self.do_it, self.remove = self._make_answers(pid)
        for b in old:
            self.push.forget(b)
            b.remove()
        self.push.set(self.style, "content", self._css())

    def _css(self, marked: frozenset[str] = frozenset()) -> str:
        """The panel's style; ``marked``: the reasons drawn as marked."""
        ids = {
            k: uuid_of(b)
            for k, b in (("cancel", self.cancel), ("skip", self.skip), ("do_it", self.do_it))
        }
        touch = [
            u
            for u in (
                uuid_of(b)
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
        grid = [u for u in (uuid_of(b) for b in (*self.teach.values(), self.clear)) if u]
        chips = [u for u in (uuid_of(b) for b in self.reasons.values()) if u]
        chips_on = [u for u in (uuid_of(self.reasons[r]) for r in marked) if u]
        return panels.big_button_css(
            big=big,
            row=big if len(big) == 3 else [],
            card=ids["cancel"],
            touch=touch,
            grid=grid,
            dark_text=[ids["skip"]] if ids["skip"] else [],
            chips=chips,
            chips_on=chips_on,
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
    def _answer(self, response: Response | Literal["remove..."], pid: int | None) -> Callback:
        if response == "remove...":  # asks first (the countdown holds meanwhile)
            return lambda ev: self.app.confirm_remove(self.id, pressed=pid)
        return lambda ev: self.app.respond(self.id, response, pressed=pid)

    def _reason(self, reason: str, pid: int | None) -> Callback:
        return lambda ev: self.app.toggle_reason(self.id, reason, pressed=pid)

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
        # always in its place, disabled while there is nothing to undo: its coming and going would
        # move the answer buttons under the supervisor's finger while they are live
        p.set(self.undo, "visible", acting)
        p.set(self.undo, "disabled", f.undo is None)
        p.set(self.undo, "label", "Undo" if f.undo is None else f"Undo: {f.undo}")
        if f.proposal_id != self.answers_pid:
            self._renew_answers(f.proposal_id)
        for b in (self.cancel, self.skip, self.do_it, self.remove, *self.reasons.values()):
            p.set(b, "disabled", not (acting and f.has_proposal))
        for reason, b in self.reasons.items():
            p.set(b, "icon", viser.Icon.CHECK if reason in f.reasons else None)
        p.set(self.style, "content", self._css(f.reasons))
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

    def update_plots(self, data: PlotData) -> None:
        self.acceptance.data = data[0]
        self.interventions.data = data[1]
