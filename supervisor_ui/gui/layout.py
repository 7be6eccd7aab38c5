"""Where the board and the panel go on each screen: desktop, landscape tablet, portrait tablet.

viser docks its control panel on the left or right only; on a portrait tablet a docked panel would
leave the board a narrow strip (362 px of 820). There the panel floats over the bottom of the page
at full width instead, and the camera draws the board in the free band above it, as large as the
width allows. Each browser gets its own layout from its own viewport (the size of its canvas, as its
camera reports it, plus the docked panel's width).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from supervisor_ui.gui.board import VIEW_MAX, VIEW_MIN

LayoutKind = Literal["desktop", "landscape", "portrait"]
#: Panel widths of the docked layouts (px).
DESKTOP_PANEL_PX = 440.0
LANDSCAPE_PANEL_PX = 390.0
#: Below this viewport width a landscape screen is a tablet (narrower panel, larger board).
DESKTOP_MIN_PX = 1200.0
#: The board's share of the height in portrait may not leave the panel less than this (px).
PORTRAIT_MIN_PANEL_PX = 560.0


@dataclass(frozen=True)
class Layout:
    kind: LayoutKind
    panel_width: float
    panel_top: float | None = None
    """Portrait only: the floating panel's top edge (px from the page's top); the board is above."""

    @property
    def docked(self) -> bool:
        return self.panel_top is None


def layout_for(width: float, height: float) -> Layout:
    """The layout for a viewport of ``width`` x ``height`` CSS pixels."""
    if width < height:
        view_w, view_h = VIEW_MAX[0] - VIEW_MIN[0], VIEW_MAX[1] - VIEW_MIN[1]
        board = min(width * view_h / view_w, height - PORTRAIT_MIN_PANEL_PX)
        return Layout("portrait", float(math.floor(width)), panel_top=float(math.ceil(board)))
    if width < DESKTOP_MIN_PX:
        return Layout("landscape", LANDSCAPE_PANEL_PX)
    return Layout("desktop", DESKTOP_PANEL_PX)


def board_band(layout: Layout | None, canvas_height: float) -> float:
    """The share of the canvas height (from the top) in which the board is drawn."""
    if layout is None or layout.panel_top is None or canvas_height <= 0:
        return 1.0
    return max(0.2, min(1.0, layout.panel_top / canvas_height))
