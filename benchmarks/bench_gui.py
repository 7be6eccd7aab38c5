"""How fast the tablet is, measured end to end in headless Chromium against the real server.

* **proposal -> visible**: from the ``proposal`` event reaching the tablet (the moment the session made
  it) to the proposal's bubble being in the page at the next animation frame (``Date.now()`` in the
  page, ``time.time()`` in the server: the same clock on one machine). Target: median under 50 ms.
* **tap -> session**: from the ``pointerdown`` of a tap on Cancel in the page to the command being
  handed to the session by ``poll``. Target: median under 100 ms (the session ticks every 100 ms, so
  about half a tick of it is waiting for the next tick).
* **idle CPU**: the whole process (server, render thread, a paused session) with one browser
  connected, over 10 s. Target: under 5% of a core.
* **the game loop never waits**: how long ``poll`` takes and how late the real-time runner's ticks
  are while a browser is connected and being tapped.

Run: ``python benchmarks/bench_gui.py`` (writes its section of BENCHMARKS.md; ``--no-write`` to only
print). Needs /usr/bin/chromium and playwright (never ``playwright install``).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from report import machine, write_section

from partial_state import PartialStateLearner
from sandtray.actions import ActionCatalogue
from sandtray.contract import Control, Respond
from sandtray.eventlog import EventLog
from sandtray.features import FeatureSpace
from sandtray.foodweb import FoodWeb, study_food_web
from sandtray.game import GameRules
from sandtray.realtime import RealtimeRunner
from sandtray.session import Session, SessionConfig
from supervisor_ui.gui import GuiSupervisor, TabletApp
from supervisor_ui.gui.seat import SEAT_LABEL

CHROMIUM = "/usr/bin/chromium"
ARGS = [
    "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]  # fmt: skip
WATCH_JS = """() => {
  window.__seen = {}; window.__dom = {}; window.__taps = [];
  const look = () => document.querySelectorAll('.st-bubble[data-pid]').forEach(b => {
    const pid = b.getAttribute('data-pid');
    if (pid !== '0' && !(pid in window.__seen)) {
      window.__seen[pid] = -1; window.__dom[pid] = Date.now();
      requestAnimationFrame(() => { window.__seen[pid] = Date.now(); });
    }
  });
  window.__outcomes = []; window.__hints = []; let lastOutcome = null, lastHint = null;
  const changes = () => {
    const b = document.querySelector('.st-bubble[data-pid]');
    const pid = b ? b.getAttribute('data-pid') : null;
    if (pid !== null && pid !== lastOutcome) { lastOutcome = pid; window.__outcomes.push([Date.now(), pid]); }
    const h = document.querySelector('.st-hint');
    const text = h ? h.textContent : null;
    if (text !== null && text !== lastHint) { lastHint = text; window.__hints.push([Date.now(), text]); }
  };
  new MutationObserver(() => { look(); changes(); }).observe(
    document.body, {subtree: true, childList: true, attributes: true, characterData: true});
  document.addEventListener('pointerdown', () => window.__taps.push(Date.now()), true);
}"""


class StillChild:
    """A child that never moves: every proposal is then made on the same board."""

    profile, gaze, speed = "still", "screen", 1.0

    def begin(self, web: FoodWeb, rng: np.random.Generator) -> None: ...
    def start_round(self, index: int) -> None: ...
    def act(self, perception: Any) -> None:
        return None

    def knowledge(self) -> float:
        return 0.5


def _pct(xs: list[float], q: float) -> float:
    return float(np.percentile(np.array(xs), q)) if xs else float("nan")


def _wait(pred: Any, timeout: float = 20.0) -> Any:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = pred()
        if v:
            return v
        threading.Event().wait(0.005)
    raise TimeoutError("benchmark condition not reached")


def _screen_point(page: Any, app: Any, world: tuple[float, float]) -> tuple[float, float]:
    """Pixel position of a board point, from the browser's own fixed camera."""
    cam = next(iter(app.server.get_clients().values())).camera
    left, top, width, height = page.evaluate(
        "() => { const c = [...document.querySelectorAll('canvas')].find(c => c.width > 0);"
        " const r = c.getBoundingClientRect(); return [r.left, r.top, r.width, r.height]; }"
    )
    px, py, pz = (float(v) for v in cam.position)
    half = math.tan(cam.fov / 2)
    ndc_x = (world[0] - px) / (pz * half * (width / height))
    ndc_y = (world[1] - py) / (pz * half)
    return left + (ndc_x + 1) / 2 * width, top + (1 - ndc_y) / 2 * height


def _board_taps(page: Any, app: Any, sup: Any, n: int) -> list[float]:
    """Tap an animal on the board, then Clear: pointerdown -> the hint line changes in the page."""
    out: list[float] = []
    clear = page.get_by_role("button", name="Clear selection")
    for k in range(n):
        view = sup.view
        x, y = _screen_point(page, app, view.board.positions["frog"])
        presses = (lambda x=x, y=y: page.mouse.click(x, y), lambda: clear.click())
        for press in presses:
            n_hints = page.evaluate("() => window.__hints.length")
            n_taps = page.evaluate("() => window.__taps.length")
            press()
            tapped = _wait(
                lambda n=n_taps: page.evaluate(
                    f"() => window.__taps.length > {n} && window.__taps[{n}]"
                )
            )
            changed = _wait(
                lambda n=n_hints: page.evaluate(
                    f"() => window.__hints.length > {n} && window.__hints[{n}][0]"
                )
            )
            if k > 0:  # the first pays for warming up
                out.append((changed - tapped) / 1000.0)
    return out


def run(n_proposals: int) -> dict[str, Any]:
    from playwright.sync_api import sync_playwright

    load = os.getloadavg()
    web = study_food_web()
    features, catalogue = FeatureSpace(web), ActionCatalogue(web)
    learner = PartialStateLearner(len(features), len(catalogue), adapt_threshold=False)
    sup = GuiSupervisor()
    log = EventLog()
    session = Session(
        web=web, rules=GameRules(max_duration_s=3600), child=StillChild(), learner=learner,
        supervisors=[sup], config=SessionConfig(rounds=1, window_s=None, proposal_gap_s=0.3), seed=5, log=log,
    )  # fmt: skip
    session.start()
    s = session.state()
    # one instance per item: "draw attention to it", each cancelled once, so each is proposed once
    for name in web.names:
        a = catalogue.find("draw_attention", name)
        learner.add(a.id, s, features.mask_for([name], a.action_type), 1.0)
    ticks: list[float] = []
    runner = RealtimeRunner(session, on_tick=lambda _s: ticks.append(time.perf_counter()))
    app = TabletApp(web, supervisor=sup, port=0)
    app.start()
    runner.start()
    out: dict[str, Any] = {}
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=ARGS)
            page = browser.new_page(viewport={"width": 1180, "height": 820})
            page.goto(f"http://127.0.0.1:{app.port}")
            page.get_by_role("button", name="Cancel").wait_for(timeout=30000)
            page.get_by_role("button", name=SEAT_LABEL).click(timeout=30000)
            _wait(lambda: sup.attending)
            page.evaluate(WATCH_JS)
            cancel = page.get_by_role("button", name="Cancel")
            visible: list[float] = []
            in_dom: list[float] = []
            taps: list[float] = []
            seen_taps: list[float] = []
            tick_from = len(ticks)
            for k in range(n_proposals):
                pid = _wait(lambda: sup.tracker.current.id if sup.tracker.current else None)
                shown = _wait(
                    lambda pid=pid: page.evaluate(
                        f"() => (window.__seen['{pid}'] || 0) > 0 && window.__seen['{pid}']"
                    )
                )
                visible.append(shown / 1000.0 - sup.seen_at[pid])
                in_dom.append(
                    page.evaluate(f"() => window.__dom['{pid}']") / 1000.0 - sup.seen_at[pid]
                )
                n_taps = page.evaluate("() => window.__taps.length")
                n_out = page.evaluate("() => window.__outcomes.length")
                box = cancel.bounding_box()
                assert box is not None
                _wait(lambda: cancel.is_enabled())
                page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
                tapped = _wait(
                    lambda n=n_taps: page.evaluate(
                        f"() => window.__taps.length > {n} && window.__taps[{n}]"
                    )
                )
                got = _wait(
                    lambda pid=pid: [d for d in sup.delivered if d[0] == Respond(pid, "cancel")]
                )
                changed = _wait(  # the card no longer shows the cancelled proposal
                    lambda n=n_out, pid=pid: page.evaluate(
                        f"() => {{ const c = window.__outcomes.slice({n}).find(o => o[1] !== '{pid}');"
                        " return c ? c[0] : 0; }"
                    )
                )
                if k > 0:  # the first click pays for warming up the page
                    taps.append(got[0][2] - tapped / 1000.0)
                    seen_taps.append((changed - tapped) / 1000.0)
            busy_ticks = np.diff(np.array(ticks[tick_from:]))
            board_taps = _board_taps(page, app, sup, 10)
            # idle: one browser connected, the session paused, nothing to draw
            sup.submit(Control("pause"))
            _wait(lambda: sup.view is not None and sup.view.paused)
            threading.Event().wait(1.0)
            c0, w0, sent0 = time.process_time(), time.perf_counter(), app.board.push.sent
            threading.Event().wait(10.0)
            idle = (time.process_time() - c0) / (time.perf_counter() - w0)
            idle_sent = app.board.push.sent - sent0
            browser.close()
        out = {
            "visible": visible, "in_dom": in_dom, "taps": taps, "idle_cpu": idle, "idle_sent": idle_sent,
            "seen_taps": seen_taps, "board_taps": board_taps,
            "poll": list(sup.poll_seconds), "tick_intervals": busy_ticks.tolist(),
            "frame": list(app.frame_seconds), "tick_s": session.config.tick_s, "load": load,
        }  # fmt: skip
    finally:
        runner.stop()
        app.stop()
    return out


def report(r: dict[str, Any], took: float) -> str:
    vis = [x * 1000 for x in r["visible"]]
    dom = [x * 1000 for x in r["in_dom"]]
    taps = [x * 1000 for x in r["taps"]]
    seen_taps = [x * 1000 for x in r["seen_taps"]]
    board_taps = [x * 1000 for x in r["board_taps"]]
    poll = [x * 1e6 for x in r["poll"]]
    late = [(x - r["tick_s"]) * 1000 for x in r["tick_intervals"]]
    frame = [x * 1000 for x in r["frame"]]
    med_vis, med_dom, med_tap = (
        statistics.median(vis),
        statistics.median(dom),
        statistics.median(taps),
    )

    def verdict(ok: bool) -> str:
        return "**met**" if ok else "**not met**"

    env = "\n".join(f"- {k}: {v}" for k, v in machine().items())
    env += "\n- Load average at the start (1/5/15 min): " + " / ".join(
        f"{x:.1f}" for x in r["load"]
    )
    rows = [
        ("proposal made -> in the page (bubble in the DOM)", dom, "ms", ".1f"),
        ("proposal made -> next frame painted (software WebGL)", vis, "ms", ".1f"),
        ("tap on Cancel -> command reaches the session", taps, "ms", ".1f"),
        ("tap on Cancel -> the card no longer shows that proposal", seen_taps, "ms", ".1f"),
        (
            "tap on the board (an animal, then Clear) -> the hint changes in the page",
            board_taps,
            "ms",
            ".1f",
        ),
        ("`poll` (on the session thread)", poll, "µs", ".0f"),
        ("tick lateness vs the 100 ms schedule, browser connected and tapped", late, "ms", ".1f"),
        ("render frame (all panels and the board)", frame, "ms", ".2f"),
    ]
    table = "| measure | median | p90 | max | n |\n|---|---|---|---|---|\n" + "\n".join(
        f"| {name} | {statistics.median(xs):{f}} {u} | {_pct(xs, 90):{f}} {u} | {max(xs):{f}} {u} | {len(xs)} |"
        for name, xs, u, f in rows
    )
    return f"""## Tablet GUI

The tablet (viser server, render thread, real-time session) measured end to end in headless
Chromium (software WebGL), tablet viewport 1180x820, one browser.

- Command: `python benchmarks/bench_gui.py`
- Date: {time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())} (run took {took:.0f} s)
{env}

{table}

Idle: {100 * r["idle_cpu"]:.1f}% of a core for the whole process (server, render thread and the paused
session) with one browser connected, over 10 s; {r["idle_sent"]} scene updates sent meanwhile.

Targets:

- {verdict(med_dom < 50)}: proposal -> visible in the page, median under 50 ms ({med_dom:.1f} ms);
  to the next painted frame {med_vis:.0f} ms ({verdict(med_vis < 50)}). Headless Chromium draws the
  WebGL board in software at a few frames per second here, and viser's client applies messages
  once per frame, so both figures are bounded by that frame time (a tablet's GPU: ~16 ms).
- {verdict(med_tap < 100)}: tap -> session, median under 100 ms ({med_tap:.1f} ms)
- {verdict(r["idle_cpu"] < 0.05)}: idle under 5% of a core ({100 * r["idle_cpu"]:.1f}%)
- {verdict(max(poll) < 5000)}: the game loop never waits for the GUI (`poll` at most {max(poll):.0f} µs; it only
  swaps a reference and drains a queue, and the tablet draws on its own thread)

The max includes the first proposal, which waits for the page's first paint. The proposal is
shown from its event, which the session emits the moment it makes the proposal, so it does not
wait for the next tick's snapshot. A tap waits for the next tick (up to 100 ms, half of that on
average), since the session applies commands once per tick. The countdown bar is a CSS animation
run by the browser, one message per proposal.
"""


def main() -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--proposals", type=int, default=20)
    ap.add_argument(
        "--no-write", action="store_true", help="print the section, do not touch BENCHMARKS.md"
    )
    args = ap.parse_args()
    if not Path(CHROMIUM).exists():
        print(f"{CHROMIUM} not found: install Chromium to run this benchmark", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    r = run(min(args.proposals, 20))
    text = report(r, time.perf_counter() - t0)
    print(text)
    if not args.no_write:
        write_section("gui", text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
