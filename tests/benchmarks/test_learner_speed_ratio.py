"""Regression guard: the learner must stay far ahead of the reference Algorithm 1.

It asserts a ratio measured in the same process, so a slow machine slows both sides alike; still a
timing check, so it is marked ``slow`` and runs with ``pytest -m slow``, not in the default suite. The
full figures live in BENCHMARKS.md (benchmarks/bench_learner.py).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

from bench_learner import make_data

from partial_state import PartialStateLearner, ReferenceLearner

N_INSTANCES, N_FEATURES, N_ACTIONS = 2_000, 210, 625
MIN_RATIO = 20.0


def _median_time(fn, states: np.ndarray, reps: int) -> float:  # type: ignore[no-untyped-def]
    times = []
    for i in range(reps):
        s = states[i % len(states)]
        t = time.perf_counter()
        fn(s)
        times.append(time.perf_counter() - t)
    return float(np.median(times))


@pytest.mark.slow
def test_learner_is_at_least_20x_faster_than_reference() -> None:
    rng = np.random.default_rng(2024)
    actions, states, masks, rewards = make_data(rng, N_INSTANCES, N_FEATURES, N_ACTIONS)
    ours = PartialStateLearner(N_FEATURES, N_ACTIONS, adapt_threshold=False, threshold=-2.0)
    for a, s, m, r in zip(actions, states, masks, rewards, strict=True):
        ours.add(int(a), s, m, float(r))
    ref = ReferenceLearner.from_instances(
        N_FEATURES, N_ACTIONS, actions, states, masks, rewards, threshold=-2.0
    )
    assert len(ours) == len(ref) == N_INSTANCES

    queries = rng.random((7, N_FEATURES), dtype=np.float32).astype(np.float64)
    # the guard must not pass vacuously: both must pick the same action on the same states
    for q in queries:
        p = ours.propose(q)
        assert p is not None
        assert p.action == ref.propose(q)

    ref_t = _median_time(ref.propose, queries, reps=7)
    ours_t = _median_time(ours.propose, queries, reps=70)
    ratio = ref_t / ours_t
    assert ratio >= MIN_RATIO, f"only {ratio:.1f}x faster than the reference (need {MIN_RATIO}x)"
