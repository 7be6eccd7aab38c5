"""The NASA-TLX form in a viser GUI: six 0-100 sliders in a dialog, answered with one Submit.

World-agnostic: it knows the questionnaire (:mod:`sandtray.questionnaire`) and viser, nothing of any
game. A study world calls :func:`add_tlx_form` on one browser's ``client.gui`` and gets the
:class:`~sandtray.questionnaire.TlxAnswers` in ``on_submit`` (called on viser's thread: keep it
short, e.g. queue the answers for the session).

A rating is only taken from a slider the person moved: *Submit* stays disabled until all six have
been rated, so an untouched default can never be recorded as an answer.
"""

from __future__ import annotations

import html
import threading
from collections.abc import Callable
from typing import Any

import viser
from viser._gui_handles import GuiModalHandle

from sandtray.questionnaire import KEYS, SCALES, STEP, TlxAnswers

CSS = """<style>
.tlx-q{font-size:15px;line-height:1.3;margin:10px 8px 0;color:#212529}
.tlx-q b{font-size:16px}
.tlx-intro{font-size:14px;margin:0 8px 6px;color:#495057}
.tlx-left{font-size:14px;margin:8px;color:#c92a2a;font-weight:700}
.tlx-left.done{color:#2f9e44}
.mantine-Modal-body .mantine-Slider-root{min-height:44px}
.mantine-Modal-body .mantine-Slider-thumb{width:30px;height:30px}
.mantine-Modal-body .mantine-Slider-track{height:10px}
</style>"""


class TlxForm:
    """The open form: :meth:`close` it (e.g. when the session is shut down)."""

    def __init__(self, modal: GuiModalHandle, on_submit: Callable[[TlxAnswers], None]):
        self._modal = modal
        self._on_submit = on_submit
        self._lock = threading.Lock()
        self.rated: dict[str, int] = {}
        """The scales the person has rated so far (moved their slider)."""
        self.answers: TlxAnswers | None = None
        """Set once submitted."""
        self.submit: viser.GuiButtonHandle | None = None
        self.left: viser.GuiHtmlHandle | None = None

    @property
    def open(self) -> bool:
        return self.answers is None and not getattr(self, "_closed", False)

    def close(self) -> None:
        self._closed = True
        self._modal.close()

    def _rate(self, key: str, value: Any) -> None:
        with self._lock:
            self.rated[key] = int(value)
            left = [k for k in KEYS if k not in self.rated]
        if self.left is not None:
            self.left.content = _left_html(left)
        if self.submit is not None:
            self.submit.disabled = bool(left)

    def _submitted(self) -> None:
        with self._lock:
            if self.answers is not None or len(self.rated) < len(KEYS):
                return
            self.answers = TlxAnswers.from_mapping(self.rated)
            answers = self.answers
        self._modal.close()
        self._on_submit(answers)


def _left_html(left: list[str]) -> str:
    if not left:
        return '<div class="tlx-left done">All six rated: press Submit.</div>'
    titles = ", ".join(s.title for s in SCALES if s.key in left)
    return (
        f'<div class="tlx-left">Rate every scale: {len(left)} of 6 left ({html.escape(titles)}).'
        " To answer 50, move the slider away and back.</div>"
    )


def add_tlx_form(
    gui: viser.GuiApi,
    *,
    on_submit: Callable[[TlxAnswers], None],
    title: str = "How was it? (NASA-TLX)",
    intro: str = "Rate the task you just did: move each slider to where it fits.",
) -> TlxForm:
    """Open the NASA-TLX dialog in ``gui`` (one browser's ``client.gui``) and return its handle."""
    modal = gui.add_modal(title)
    form = TlxForm(modal, on_submit)
    with modal:
        gui.add_html(CSS + f'<div class="tlx-intro">{html.escape(intro)}</div>')
        for scale in SCALES:
            gui.add_html(
                f'<div class="tlx-q"><b>{html.escape(scale.title)}</b>: '
                f"{html.escape(scale.question)}</div>"
            )
            slider = gui.add_slider(
                scale.title, min=0, max=100, step=STEP, initial_value=50,
                marks=((0, scale.low), (50, ""), (100, scale.high)),
            )  # fmt: skip
            slider.on_update(_rater(form, scale.key, slider))
        form.left = gui.add_html(_left_html(list(KEYS)))
        form.submit = gui.add_button("Submit", color="green", disabled=True)
        form.submit.on_click(lambda ev: form._submitted())
        uuid = getattr(getattr(form.submit, "_impl", None), "uuid", None)
        if uuid:
            gui.add_html(
                f'<style>[id="{uuid}"]{{height:52px!important;font-size:18px!important}}</style>'
            )
    return form


def _rater(form: TlxForm, key: str, slider: Any) -> Callable[[Any], None]:
    def cb(ev: Any) -> None:
        if ev.client_id is not None:  # the person moved it (not the server setting it)
            form._rate(key, slider.value)

    return cb
