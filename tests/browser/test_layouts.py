"""Every tablet: portrait and landscape tablets with touch and a desktop with a mouse. Every touch
target is at least 44 px, the board is whole and as large as the layout allows, and the proposal card
with its buttons stays on screen whatever the panel is scrolled to."""

from __future__ import annotations

from typing import Any

import pytest

from tests.browser.conftest import TIMEOUT_S, VIEWPORTS, Tablet, wait_until

MS = TIMEOUT_S * 1000
MIN_PX = 44
#: Interactive elements of the panel (and of viser's own header).
TARGETS_JS = """() => [...document.querySelectorAll(
    'button, [role="tab"], .mantine-Input-input, .mantine-Checkbox-input, .mantine-Slider-root')]
  .filter(e => e.offsetParent !== null && getComputedStyle(e).visibility !== 'hidden')
  .map(e => { const r = e.getBoundingClientRect();
              return [(e.textContent || e.getAttribute('aria-label') || e.className).trim().slice(0, 30),
                      Math.round(r.width), Math.round(r.height)]; })
  .filter(([_, w, h]) => w > 0 && h > 0)"""
SCROLL_DOWN_JS = """() => { for (const v of document.querySelectorAll('.mantine-ScrollArea-viewport'))
  v.scrollTop = v.scrollHeight; }"""


def _on_screen(box: dict[str, float] | None, width: int, height: int) -> bool:
    return (
        box is not None
        and box["x"] >= 0
        and box["x"] + box["width"] <= width
        and box["y"] >= 0
        and box["y"] + box["height"] <= height
    )


def _card_on_screen(page: Any, width: int, height: int) -> None:
    for name in ("Cancel", "Not now", "Do it"):
        box = page.get_by_role("button", name=name, exact=True).bounding_box()
        assert _on_screen(box, width, height), (name, box)
    box = page.locator(".st-bubble").first.bounding_box()
    assert _on_screen(box, width, height), box


@pytest.mark.parametrize("name", list(VIEWPORTS))
def test_every_layout(make_tablet: Any, browser: Any, name: str) -> None:
    ctx = VIEWPORTS[name]
    width, height = ctx["viewport"]["width"], ctx["viewport"]["height"]
    t: Tablet = make_tablet(window_s=None)
    page = t.open(browser, context=ctx)
    ev = wait_until(lambda: t.events("proposal"), what="a proposal")[0]
    page.locator(f'.st-bubble[data-pid="{ev["id"]}"]').wait_for(timeout=MS)
    assert page.get_by_role("button", name="Cancel").is_enabled()
    # the board: whole, on screen, and every item a target of at least 44 px
    view = t.supervisor.view
    assert view is not None
    left = t.screen_point(page, (0.0, 0.0))
    right = t.screen_point(page, (1.0, 0.5625))
    assert 0 <= left[0] < right[0] <= width and 0 <= right[1] < left[1] <= height
    per_unit = (right[0] - left[0]) / 1.0
    smallest = min(i.radius for i in t.session.web.items)
    assert 2 * (smallest + 0.02) * per_unit >= MIN_PX  # the disc plus the tap slack around it
    if name == "portrait":  # the board above the panel, at the page's full width
        assert right[0] - left[0] > 0.9 * width
        panel = page.get_by_text("You are the supervisor").bounding_box()
        assert panel is not None and panel["y"] > left[1]
    t.shot(page, f"tablet-{name}")  # docs/img/tablet-*.png are copies of these
    # every touch target in every tab, and the card stays on screen when the panel is scrolled
    for tab in ("Teach", "Session", "Log", "Plots"):
        page.get_by_role("tab", name=tab).click(timeout=MS)
        page.wait_for_timeout(300)  # the tab's content is laid out
        targets = page.evaluate(TARGETS_JS)
        assert len(targets) >= 8  # the header, the card, the tabs and the tab's own
        small = [tgt for tgt in targets if min(tgt[1], tgt[2]) < MIN_PX]
        assert small == [], f"{name}, {tab} tab: targets under {MIN_PX} px: {small}"
        page.evaluate(SCROLL_DOWN_JS)
        page.wait_for_timeout(200)
        _card_on_screen(page, width, height)
    assert t.errors == []


def test_both_plots_on_a_768_px_screen_in_session_minutes(make_tablet: Any, browser: Any) -> None:
    t: Tablet = make_tablet(window_s=None, speed=4.0)  # the plots update every few session seconds
    page = t.open(browser, context=VIEWPORTS["landscape"])
    wait_until(lambda: t.session.t > 11.0 and len(t.app.plots.points) >= 2, what="two plot points")
    page.get_by_role("tab", name="Plots").click(timeout=MS)
    page.locator(".uplot").nth(1).wait_for(timeout=MS)
    page.evaluate(SCROLL_DOWN_JS)
    shown = len(t.app.plots.points)
    wait_until(lambda: len(t.app.plots.points) >= shown + 2, what="the plots to be updated twice")
    page.wait_for_timeout(300)
    for k in range(2):  # as wide as the panel however often they are updated
        box = page.locator(".uplot").nth(k).bounding_box()
        assert _on_screen(box, 1024, 768), (k, box)
    _card_on_screen(page, 1024, 768)
    panel = t.app._panels[t.client_of(page)]
    for plot in (panel.acceptance, panel.interventions):
        assert plot.scales is not None and plot.scales["x"]["time"] is False  # minutes, not dates
        assert plot.axes is not None and plot.axes[0]["label"] == "session minutes"
    t.shot(page, "tablet-plots")
    assert t.errors == []
