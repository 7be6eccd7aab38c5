"""Every screen: portrait and landscape tablets with touch, a desktop with a mouse, and a phone.
On a tablet the board, the proposal with its answers, the round's status and the teaching buttons
are on screen without scrolling, whatever tab is open; every touch target is at least 44 px, a
slider answers across its whole height; a phone is told it needs a tablet."""

from __future__ import annotations

from typing import Any

import pytest

from supervisor_ui.gui.seat import SEAT_LABEL
from tests.browser.conftest import PHONE, TIMEOUT_S, VIEWPORTS, WIDE_DESKTOP, Tablet, wait_until

MS = TIMEOUT_S * 1000
MIN_PX = 44
SCREENS = {**VIEWPORTS, "desktop": WIDE_DESKTOP}
#: Interactive elements of the panel (and of viser's own panel controls).
TARGETS_JS = """() => [...document.querySelectorAll(
    'button, [role="tab"], .mantine-Input-input, .mantine-Checkbox-input, .mantine-Slider-root,'
    + ' [aria-label="Minimize panel"], [aria-label="Collapse panel area"],'
    + ' [aria-label="Expand panel area"]')]
  .filter(e => e.offsetParent !== null && getComputedStyle(e).visibility !== 'hidden')
  .map(e => { const r = e.getBoundingClientRect();
              return [(e.textContent || e.getAttribute('aria-label') || e.className).trim().slice(0, 30),
                      Math.round(r.width), Math.round(r.height)]; })
  .filter(([_, w, h]) => w > 0 && h > 0)"""
#: Whether any scroll area of the panel (not the tabs' own) could scroll.
PANEL_SCROLLS_JS = """() => [...document.querySelectorAll('.mantine-ScrollArea-viewport')]
  .filter(v => !v.closest('[role="tablist"] + div') && v.getBoundingClientRect().height > 0)
  .map(v => v.scrollHeight - v.clientHeight)"""


def _on_screen(box: dict[str, float] | None, width: int, height: int) -> bool:
    return (
        box is not None
        and box["x"] >= -0.5
        and box["x"] + box["w"] <= width + 0.5
        and box["y"] >= -0.5
        and box["y"] + box["h"] <= height + 0.5
    )


#: Where the essentials are, read in one go (an element the page is redrawing has no box for an
#: instant): the card, its answers, the round's status, Pause and the teaching buttons.
ESSENTIALS_JS = """(teach) => {
  const box = e => { if (!e) return null; const r = e.getBoundingClientRect();
                     return r.width > 0 ? [r.x, r.y, r.width, r.height] : null; };
  const button = name => [...document.querySelectorAll('button')]
    .find(b => b.textContent.trim() === name && b.offsetParent !== null);
  const names = ['Cancel', 'Not now', 'Do it', 'Pause', ...(teach ? TEACH : [])];
  const out = {card: box(document.querySelector('.st-bubble')),
               status: box(document.querySelector('.st-status'))};
  for (const n of names) out[n] = box(button(n));
  return out;
}""".replace("TEACH", "['Draw attention', 'Congratulate', 'Encourage', 'Remind rules', 'Wait']")


@pytest.mark.parametrize("name", list(SCREENS))
def test_every_screen_shows_the_essentials_without_scrolling(
    make_tablet: Any, browser: Any, name: str
) -> None:
    ctx = SCREENS[name]
    width, height = ctx["viewport"]["width"], ctx["viewport"]["height"]
    t: Tablet = make_tablet(window_s=None)
    page = t.open(browser, context=ctx)
    ev = wait_until(lambda: t.events("proposal"), what="a proposal")[0]
    page.locator(f'.st-bubble[data-pid="{ev["id"]}"]').wait_for(timeout=MS)
    # the board: whole, on screen, and every item a target of at least 44 px
    left = t.screen_point(page, (-0.055, -0.055))
    right = t.screen_point(page, (1.055, 0.5625 + 0.055))
    assert -0.5 <= left[0] < right[0] <= width + 0.5 and -0.5 <= right[1] < left[1] <= height + 0.5
    per_unit = (right[0] - left[0]) / 1.11
    smallest = min(i.radius for i in t.session.web.items)
    assert 2 * (smallest + 0.02) * per_unit >= MIN_PX  # the disc plus the tap slack around it
    if name == "portrait":  # the board above the panel, at the page's full width
        assert right[0] - left[0] > 0.95 * width
        role = page.get_by_text("You are the supervisor").bounding_box()
        assert role is not None and role["y"] > left[1]
    t.shot(page, f"tablet-{name}")  # docs/img/tablet-*.png are copies of these
    at = page.evaluate(ESSENTIALS_JS, True)
    for tab in ("Teach", "Session", "Log", "Plots"):
        t.press(page, page.get_by_role("tab", name=tab))
        page.get_by_role("tab", name=tab, selected=True).wait_for(timeout=MS)
        page.wait_for_function(  # the tabs got the height left under the card
            "() => document.documentElement.style.getPropertyValue('--st-tabs') !== ''"
        )
        page.wait_for_timeout(300)  # the tab's content is laid out
        shown = page.evaluate(ESSENTIALS_JS, tab == "Teach")
        for key, box in shown.items():  # all on screen, and none moved
            assert box is not None and _on_screen(
                dict(zip("xywh", box, strict=True)), width, height
            )
            assert box == at[key], (name, tab, key, box, at[key])
        assert max(page.evaluate(PANEL_SCROLLS_JS)) <= 1, (name, tab, "the panel scrolls")
        targets = page.evaluate(TARGETS_JS)
        small = [tgt for tgt in targets if min(tgt[1], tgt[2]) < MIN_PX]
        assert small == [], f"{name}, {tab} tab: targets under {MIN_PX} px: {small}"
    if name in VIEWPORTS:  # the tablets, by touch
        _a_slider_answers_across_its_whole_height(t, page)
    assert t.errors == []


def _a_slider_answers_across_its_whole_height(t: Tablet, page: Any) -> None:
    """A tap near the top edge of the child's speed slider, well above its
    thin track, at 90% of its width, sets the speed."""
    t.press(page, page.get_by_role("tab", name="Session"))
    slider = page.locator(".mantine-Slider-root").first
    slider.wait_for(timeout=MS)
    slider.scroll_into_view_if_needed(timeout=MS)  # in the Session tab, which scrolls inside
    page.wait_for_function(  # laid out where it stays: its box no longer moves
        """(el) => { const y = el.getBoundingClientRect().y;
                     const same = el.__lastY === y; el.__lastY = y; return same; }""",
        arg=slider.element_handle(),
        polling=100,
        timeout=MS,
    )
    box = slider.bounding_box()
    assert box is not None and box["height"] >= MIN_PX
    track = page.locator(".mantine-Slider-track").first.bounding_box()
    assert track is not None and box["y"] + 3 < track["y"]
    t.tap(page, box["x"] + 0.9 * box["width"], box["y"] + 3)
    sent = wait_until(lambda: t.events("control", name="child_speed"), what="the new speed")[0]
    assert sent["value"] > 2.0


def test_a_phone_is_told_it_needs_a_tablet_and_cannot_take_the_seat(
    make_tablet: Any, browser: Any
) -> None:
    t: Tablet = make_tablet(teach=None)
    page = t.open(browser, context=PHONE, seat=False)
    notice = page.get_by_text("This screen is too small for the supervisor's tablet")
    notice.wait_for(timeout=MS)
    assert "390 x 844" in page.locator(".mantine-Modal-body").inner_text()
    assert page.get_by_role("button", name=SEAT_LABEL).count() == 0
    t.app.take_over(t.client_of(page))  # even pressed through viser's protocol: refused
    assert t.supervisor.roles.acting is None
    t.shot(page, "tablet-phone")
    assert t.errors == []
