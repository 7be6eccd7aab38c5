"""Load: 8 clients (supervisors and observers) plus the expert bot over the wire, the session at 10x
real time for 60 s of game time. No client may miss, repeat or reorder a message, and what the
server holds for them stays bounded."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from bench_api import run_load


def test_eight_clients_and_a_bot_at_ten_times_real_time() -> None:
    r = run_load(speed=10.0, game_s=60.0, supervisors=3, observers=5)
    assert r.clients == 9
    assert r.game_s >= 60.0
    assert r.problems == [] and r.bot_gaps == 0
    assert r.events > 20 and r.latencies_s.size == 9 * r.events  # every event reached every client
    assert r.bot_commands > 0  # the bot did supervise
    assert r.max_queued < 1000  # nothing piles up on the server
    assert r.rss_growth_mib < 100
    assert r.percentile(99) < 1.0  # generous: the figure itself is in BENCHMARKS.md
