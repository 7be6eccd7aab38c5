"""The tablet says what a session played on the child's screen waits for."""

from __future__ import annotations

import dataclasses

from sandtray.contract import WAITINGS
from supervisor_ui.gui.panels import WAITING_LABELS, status_html
from tests.doubles import session_view


def test_the_status_line_names_what_the_game_waits_for_from_the_child() -> None:
    assert set(WAITING_LABELS) == set(WAITINGS)
    view = session_view(3.0)
    assert "st-paused" not in status_html(view, started=True)
    waiting = dataclasses.replace(view, waiting="pre_test", paused=True)
    line = status_html(waiting, started=False)
    assert "THE CHILD'S TEST" in line
    assert "PRESS START" in line  # and the supervisor still has to press Start
