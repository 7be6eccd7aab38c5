"""The page side of viser's GUI elements: the DOM id of each, to style it.

viser 1.1 has no size or style option for buttons and sliders, so the pages carry small
``<style>`` blocks that address elements by the id viser gives them. viser keeps that id on the
handle's internal state; this is the one place that reads it (None where a handle has none).
"""

from __future__ import annotations

from typing import Any


def uuid_of(handle: Any) -> str | None:
    """The DOM id viser gives a GUI element (used only to style it), or None if it has none."""
    return getattr(getattr(handle, "_impl", None), "uuid", None)
