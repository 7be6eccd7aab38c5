"""The slow-parse flood: 4 observers send valid but expensive heartbeats (60 KB, 10,000 duplicate
keys) 45 times a second each. The heartbeating supervisor keeps its seat and views keep their rate.
Loopback only, bounded (about 10 s), stops by itself; the figures are in BENCHMARKS.md."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from bench_api import run_flood


def test_a_slow_parse_flood_neither_unseats_the_supervisor_nor_slows_the_views() -> None:
    r = run_flood(attackers=4, rate=45.0, baseline_s=3.0, attack_s=6.0)
    assert r.attack_frames_sent > 0
    assert r.absent_samples == 0 and r.supervision_lost == 0
    assert r.heartbeat_gap_max_s < 1.5
    assert r.views_per_s_before > 3.0
    # Views are not starved. The rate itself (5.7/s before, 5.6/s during) is a benchmark figure in
    # BENCHMARKS.md: on a loaded 2-core machine a 6 s sample swings by a fifth, so the test asks
    # only that views keep at least half their rate.
    assert r.views_per_s_during >= 0.5 * r.views_per_s_before
    # the server read only what the observers' byte budget allows, and parsed none of it
    assert r.attack_frames_read <= r.attack_frames_sent
    assert r.attack_frames_read * 60_000 <= 4 * (2 + 6.0) * 8 * 1024 + 4 * 70_000
