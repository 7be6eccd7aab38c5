"""The non-experts' attention per method, set from the inputs a minute the papers report.

Seed 001's Table 1 gives medians of 141 inputs in 8.97 minutes of teaching under SPARC and 248 in
16.3 under Interactive RL: 15.7 and 15.2 inputs a minute. How often a teacher looks at a window
(1 - its attention lapses) is the one number of the model that no paper states; it is set, per
method, to the value at which the simulated non-experts give those inputs a minute (the same
statistic: median inputs over median teaching time), on the study's choice seeds only and at its
first initial Q. Performance plays no part: it stays a prediction. ``sandtray kitchen calibrate``
runs this and prints the values that ``studies/kitchen.toml`` then holds.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from kitchen.compare import PUBLISHED_PROCESS, KitchenStudy, run_one
from sandtray.eventlog import EventLog


@dataclass(frozen=True)
class Calibrated:
    method: str
    attention: float
    inputs_per_min: float
    """What the simulated teachers give at ``attention``."""
    target: float
    seeds: tuple[int, ...]
    reached: bool
    """False if even full attention (or none) cannot give the target: ``attention`` is the bound."""


def inputs_per_minute(rows: list[dict[str, Any]]) -> float:
    """Median inputs over median teaching time (minutes), as the papers' medians give it."""
    time = statistics.median(float(r["teaching_time_min"]) for r in rows)
    return statistics.median(float(r["inputs"]) for r in rows) / time if time > 0 else 0.0


def calibrate_attention(
    study: KitchenStudy,
    method: str,
    *,
    teacher_name: str = "non-expert",
    iterations: int = 9,
    on_step: Callable[[float, float], None] | None = None,
) -> Calibrated:
    """Bisect the attention of ``teacher_name`` under ``method`` in [0, 1] until its inputs a
    minute on the choice seeds meet the published figure (to 1/2^iterations)."""
    seeds = tuple(sorted(study.choice_list()))
    if not seeds:
        raise ValueError("the study has no choice seeds to calibrate on (choice_seeds)")
    target = PUBLISHED_PROCESS[method]["inputs_per_min"]
    assert target is not None
    base = study.profiles()[teacher_name]
    config = study.config(method)

    def rate(attention: float) -> float:
        profile = (
            replace(base, attention_sparc=attention)
            if method == "sparc"
            else replace(base, attention_irl=attention)
        )
        rows = [run_one(method, profile, s, config, EventLog()) for s in seeds]
        r = inputs_per_minute(rows)
        if on_step is not None:
            on_step(attention, r)
        return r

    lo, hi = 0.0, 1.0
    top = rate(hi)
    if top < target:
        return Calibrated(method, hi, top, target, seeds, reached=False)
    at, got = hi, top
    for _ in range(iterations):
        mid = round((lo + hi) / 2, 6)
        r = rate(mid)
        if r < target:
            lo = mid
        else:
            hi, at, got = mid, mid, r
    return Calibrated(method, round(at, 3), got, target, seeds, reached=True)
