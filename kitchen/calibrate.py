"""The non-experts' three unstated numbers, each set from a process figure the papers report.

No paper states how often a teacher looks at a window, how many let Sophie show she can bake
before the test *meaning to*, or how many command every SPARC action; the papers report what came
of them. Each is set, in turn, to the value at which the simulated non-experts give that figure,
on the study's choice seeds only, at its first initial Q, the numbers set before it in place:

1. the **attention** (1 - the share of windows the teacher does not look at), a person's, from
   Interactive RL's inputs a minute (seed 001's Table 1: 248 inputs in 16.3 minutes, median over
   median), where every input is asked for (a reward after each action, guidance before the next);
2. the **careful share** from the 37.5% of SPARC's participants who "let the robot complete the
   task without giving a single command before starting the test" (seed 000 6.3.3);
3. the **forcing share** (the teachers who command every SPARC action, seed 000 6.3.3) from
   SPARC's inputs a minute (141 in 8.97 minutes).

Performance plays no part: it stays a prediction. ``sandtray kitchen calibrate`` runs this and
prints the values that ``studies/kitchen.toml`` then holds.
"""

from __future__ import annotations

import statistics
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

from kitchen.compare import PUBLISHED_PROCESS, KitchenStudy, run_one
from kitchen.teachers import TeacherProfile
from sandtray.eventlog import EventLog

#: What is calibrated, in this order: (method, the profile's field, the figure it is set from).
STEPS: tuple[tuple[str, str, str], ...] = (
    ("irl", "attention", "inputs_per_min"),
    ("sparc", "careful_share", "baked_alone"),
    ("sparc", "forcing_share", "inputs_per_min"),
)


@dataclass(frozen=True)
class Calibrated:
    method: str
    field: str
    value: float
    figure: str
    """What it is set from: ``inputs_per_min`` or ``baked_alone``."""
    got: float
    """What the simulated teachers give at ``value``."""
    target: float
    seeds: tuple[int, ...]
    reached: bool
    """False if neither end of [0, 1] brackets the target: ``value`` is the nearer bound."""


def inputs_per_minute(rows: list[dict[str, Any]]) -> float:
    """Median inputs over median teaching time (minutes), as the papers' medians give it."""
    time = statistics.median(float(r["teaching_time_min"]) for r in rows)
    return statistics.median(float(r["inputs"]) for r in rows) / time if time > 0 else 0.0


def baked_alone(rows: list[dict[str, Any]]) -> float:
    """The share of sessions in which Sophie baked a cake with no command or guidance."""
    return sum(int(r["unaided_successes"]) > 0 for r in rows) / len(rows) if rows else 0.0


FIGURES: dict[str, Callable[[list[dict[str, Any]]], float]] = {
    "inputs_per_min": inputs_per_minute,
    "baked_alone": baked_alone,
}


def calibrate(
    study: KitchenStudy,
    method: str,
    field: str,
    figure: str,
    *,
    profile: TeacherProfile | None = None,
    teacher_name: str = "non-expert",
    iterations: int = 9,
    on_step: Callable[[float, float], None] | None = None,
) -> Calibrated:
    """Bisect ``field`` of the teacher (``profile``, default the study's) in [0, 1] until its
    ``figure`` (:data:`FIGURES`) under ``method`` on the choice seeds meets the published one (to
    1/2^iterations). Each of :data:`STEPS` raises its figure."""
    seeds = tuple(sorted(study.choice_list()))
    if not seeds:
        raise ValueError("the study has no choice seeds to calibrate on (choice_seeds)")
    target = PUBLISHED_PROCESS[method][figure]
    assert target is not None
    base = profile if profile is not None else study.profiles()[teacher_name]
    config = study.config(method)
    measure = FIGURES[figure]

    def rate(value: float) -> float:
        p = replace(base, **{field: value})  # type: ignore[arg-type]
        r = measure([run_one(method, p, s, config, EventLog()) for s in seeds])
        if on_step is not None:
            on_step(value, r)
        return r

    def done(value: float, got: float, reached: bool) -> Calibrated:
        return Calibrated(method, field, value, figure, got, target, seeds, reached)

    lo, hi = 0.0, 1.0
    top = rate(hi)
    if top < target:
        return done(hi, top, False)
    bottom = rate(lo)
    if bottom >= target:
        return done(lo, bottom, False)
    at, got = hi, top
    for _ in range(iterations):
        mid = round((lo + hi) / 2, 6)
        r = rate(mid)
        if r < target:
            lo = mid
        else:
            hi, at, got = mid, mid, r
    return done(round(at, 3), got, True)


def calibrate_all(
    study: KitchenStudy,
    *,
    teacher_name: str = "non-expert",
    passes: int = 2,
    on_step: Callable[[str, str, float, float], None] | None = None,
) -> list[Calibrated]:
    """Every step of :data:`STEPS` in turn, each with the values set before it; ``passes`` times
    over, since each number moves the others' figures a little (the careful share the inputs a
    minute, the attention the cakes baked alone). The last pass's results."""
    profile = study.profiles()[teacher_name]
    out: list[Calibrated] = []
    for method, field, figure in STEPS * passes:

        def step(value: float, r: float, method: str = method, field: str = field) -> None:
            if on_step is not None:
                on_step(method, field, value, r)

        c = calibrate(study, method, field, figure, profile=profile, on_step=step)
        out.append(c)
        profile = replace(profile, **{c.field: c.value})  # type: ignore[arg-type]
    return out[-len(STEPS) :]
