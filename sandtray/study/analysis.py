"""The study's figures, computed from the tidy table alone (:mod:`sandtray.study.table`).

Definitions the report relies on:

* **Teacher inputs**: every reaction of the teacher, a refusal (cancel, not now, remove), a *Do it* or
  an action of its own (the event log's interventions).
* **Inputs to reach an acceptance**: along one robot's teaching, round after round (a carried chain:
  child 1's rounds, then child 2's, ...; per-child: each child's own), the teacher inputs spent up to
  and including the first round in which at least ``MIN_PROPOSALS`` proposals were made and the share
  accepted reached the target. A robot that never reaches it is *censored*: it needed more than all
  the inputs it got, and counts as infinitely many in a median.
* **Confidence intervals**: 95%, Student's t over the seeds' means (each seed is a whole replication);
  with a single seed, over the children instead (and the report says so). The t quantile is scipy's
  exact one; a figure that cannot be negative (a count, points, a duration, a share) has its lower
  bound cut at 0.
"""

from __future__ import annotations

import math
import statistics
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from typing import Any

#: A round's acceptance counts only with at least this many proposals (one accepted of one is not 100%).
MIN_PROPOSALS = 5
#: The real study (STUDY-FACTS.md): round 1 per condition, and the teacher's load per child.
REAL_ROUND1 = {
    "passive": {"unique_eatings": 7.7, "points": 767.8, "duration_min": 1.6},
    "supervised": {"unique_eatings": 10.1, "points": 870.8, "duration_min": 1.91},
    "autonomous": {"unique_eatings": 10.2, "points": 840.6, "duration_min": 1.83},
}
REAL_TEACHER_PER_CHILD = {"accepted": 17.2, "refused": 41.7, "teacher_selected": 25.8}
REAL_GAIN = {"passive": (0.12, 0.14), "supervised": (0.11, 0.12), "autonomous": (0.14, 0.12)}

Row = dict[str, Any]
#: How the report words a check's outcome (None: the study cannot tell, e.g. it lacks the modes).
VERDICTS = {True: "holds", False: "does not hold", None: "not shown"}

#: Figures that cannot be negative (counts, points, durations, shares): their intervals stop at 0.
NON_NEGATIVE = frozenset(
    {"unique_eatings", "eatings", "failed_interactions", "points", "duration_s", "duration_min",
     "proposals", "accepted", "refused", "teacher_selected", "interventions",
     "interventions_per_min", "acceptance"}
)  # fmt: skip


def t95(df: int) -> float:
    """The two-sided 95% quantile of Student's t with ``df`` degrees of freedom (scipy's exact
    value; nan below one degree of freedom)."""
    if df < 1:
        return math.nan
    from scipy.stats import t

    return float(t.ppf(0.975, df))


def mean_ci(
    values: Sequence[float], *, floor: float | None = None
) -> tuple[float, float, float, int]:
    """(mean, low, high, n) of a 95% t interval; nan bounds with a single value. ``floor``: the
    least value the figure can take (0 for a count): a bound beyond it says nothing and is cut."""
    vals = [v for v in values if v is not None and not math.isnan(v)]
    if not vals:
        return (math.nan, math.nan, math.nan, 0)
    m = statistics.fmean(vals)
    if len(vals) < 2:
        return (m, math.nan, math.nan, 1)
    half = t95(len(vals) - 1) * statistics.stdev(vals) / math.sqrt(len(vals))
    low = m - half if floor is None else max(m - half, floor)
    return (m, low, m + half, len(vals))


def _group(rows: Iterable[Row], key: Callable[[Row], Any]) -> dict[Any, list[Row]]:
    out: dict[Any, list[Row]] = defaultdict(list)
    for r in rows:
        out[key(r)].append(r)
    return dict(out)


def arms(rows: Sequence[Row]) -> list[tuple[str, str]]:
    """(teacher, mode) pairs of the supervised condition, in the table's order."""
    seen: list[tuple[str, str]] = []
    for r in rows:
        if r["condition"] == "supervised" and (r["teacher"], r["mode"]) not in seen:
            seen.append((r["teacher"], r["mode"]))
    return seen


def _ratio(num: float, den: float) -> float:
    return num / den if den else math.nan


def _supervised(rows: Sequence[Row], teacher: str, mode: str) -> list[Row]:
    return [
        r
        for r in rows
        if r["condition"] == "supervised" and (r["teacher"], r["mode"]) == (teacher, mode)
    ]


def _rates(rs: Sequence[Row]) -> dict[str, float]:
    """Acceptance and interventions per minute of these rounds, pooled."""
    minutes = sum(r["duration_s"] for r in rs) / 60.0
    return {
        "acceptance": _ratio(sum(r["accepted"] for r in rs), sum(r["proposals"] for r in rs)),
        "interventions_per_min": _ratio(sum(r["interventions"] for r in rs), minutes),
    }


def per_round(rows: Sequence[Row], teacher: str, mode: str) -> list[dict[str, float]]:
    """Supervised: acceptance (pooled over children) and interventions/min by round index."""
    groups = _group(_supervised(rows, teacher, mode), lambda r: r["round"])
    return [{"round": rnd, **_rates(rs)} for rnd, rs in sorted(groups.items())]


def per_child(rows: Sequence[Row], teacher: str, mode: str) -> list[dict[str, float]]:
    """Supervised, by child index: acceptance, interventions/min and the teacher's load per child
    (accepted, refused, chosen: summed over the child's rounds, averaged over seeds)."""
    out = []
    for child, rs in sorted(_group(_supervised(rows, teacher, mode), lambda r: r["child"]).items()):
        seeds = len({r["seed"] for r in rs})
        out.append(
            {
                "child": child,
                **_rates(rs),
                "accepted": sum(r["accepted"] for r in rs) / seeds,
                "refused": sum(r["refused"] for r in rs) / seeds,
                "teacher_selected": sum(r["teacher_selected"] for r in rs) / seeds,
            }
        )
    return out


def inputs_to_reach(
    rows: Sequence[Row], teacher: str, mode: str, target: float
) -> list[dict[str, Any]]:
    """Per robot taught (see the module docstring): the inputs it needed, or None if censored."""
    sel = _supervised(rows, teacher, mode)
    carried = bool(sel) and sel[0]["memory"] == "carried"
    robots = _group(
        sel, (lambda r: (r["seed"],)) if carried else (lambda r: (r["seed"], r["child"]))
    )
    out = []
    for robot, rs in sorted(robots.items()):
        spent, reached = 0, None
        for r in sorted(rs, key=lambda r: (r["child"], r["round"])):
            spent += r["interventions"]
            if r["proposals"] >= MIN_PROPOSALS and r["accepted"] / r["proposals"] >= target:
                reached = spent
                break
        out.append({"robot": robot, "inputs": reached, "spent": spent})
    return out


def median_inputs(robots: Sequence[dict[str, Any]]) -> float:
    vals = sorted(math.inf if r["inputs"] is None else float(r["inputs"]) for r in robots)
    return statistics.median(vals) if vals else math.nan


def outcomes(rows: Sequence[Row], figure: str, *, round_: int | None = None) -> dict[str, Any]:
    """A child outcome per condition (and teacher/mode arm): mean with its 95% CI over seeds (over
    children with one seed). ``round_`` None: the mean over rounds of each child."""
    out: dict[str, Any] = {}
    for (cond, teacher, mode), rs in _group(
        rows, lambda r: (r["condition"], r["teacher"], r["mode"])
    ).items():
        if round_ is not None:
            rs = [r for r in rs if r["round"] == round_]
        per_child_value: dict[tuple[int, int], list[float]] = defaultdict(list)
        for r in rs:
            v = r[figure]
            if v is not None:
                per_child_value[(r["seed"], r["child"])].append(float(v))
        children = {k: statistics.fmean(v) for k, v in per_child_value.items() if v}
        seeds = sorted({k[0] for k in children})
        if len(seeds) > 1:
            over = "seeds"
            values = [statistics.fmean(v for k, v in children.items() if k[0] == s) for s in seeds]
        else:
            over = "children"
            values = list(children.values())
        label = cond if cond == "passive" else f"{cond} ({teacher}, {mode})"
        m, lo, hi, n = mean_ci(values, floor=0.0 if figure in NON_NEGATIVE else None)
        out[label] = {"condition": cond, "teacher": teacher, "mode": mode, "mean": m,
                      "low": lo, "high": hi, "n": n, "over": over}  # fmt: skip
    return out


def passive_figures(rows: Sequence[Row]) -> dict[str, Any]:
    """The study's own passive children in the calibration's shape (a check on fresh children)."""
    from sandtray.calibration import figures

    sel = [r for r in rows if r["condition"] == "passive"]
    records = []
    for _, rs in sorted(_group(sel, lambda r: (r["seed"], r["child"])).items()):
        rs = sorted(rs, key=lambda r: r["round"])
        records.append(
            {
                "rounds": [
                    {
                        "unique_eatings": r["unique_eatings"],
                        "duration_min": r["duration_s"] / 60.0,
                        "failed_interactions": r["failed_interactions"],
                        "eatings": r["eatings"],
                    }
                    for r in rs
                ],
                "pre": rs[0]["knowledge_pre"],
                "post": rs[0]["knowledge_post"],
            }
        )
    if len(records) < 2 or any(len(r["rounds"]) < 4 for r in records):
        return {}
    return figures(records)


# ================================================================================ checks
def check(spec: Any, rows: Sequence[Row], modes: Sequence[str]) -> dict[str, Any]:
    """Whether a paper's direction holds in this study, with the numbers it rests on."""
    from sandtray.study.design import BASELINES

    result: dict[str, Any] = {"claim": spec.claim, "source": spec.source, "kind": spec.kind}
    if spec.kind == "beats-passive":
        table = outcomes(rows, spec.figure, round_=spec.round)
        passive = table.get("passive")
        others = [v for v in table.values() if v["condition"] in spec.conditions]
        if passive is None or not others:
            return {
                **result,
                "holds": None,
                "detail": "the study has no passive or no such condition",
            }
        lines, holds = [], True
        for o in others:
            better = o["mean"] > passive["mean"]
            holds = holds and better
            lines.append(
                f"{o['condition']} ({o['teacher']}, {o['mode']}) {o['mean']:.2f} "
                f"{'>' if better else '<='} passive {passive['mean']:.2f}"
            )
        return {
            **result,
            "holds": holds,
            "detail": f"{spec.figure}, round {spec.round}: " + "; ".join(lines),
        }
    # fewer-inputs
    if spec.mode == "improved":
        candidates = [m for m in modes if m not in BASELINES]
        if not candidates:
            return {**result, "holds": None, "detail": "no mode other than the baselines in this study "
                    "(its modes: " + ", ".join(modes) + ")"}  # fmt: skip
    else:
        candidates = [spec.mode]
    if spec.than not in modes or any(c not in modes for c in candidates):
        return {
            **result,
            "holds": None,
            "detail": f"the study does not run {spec.than} and {', '.join(candidates)}",
        }
    lines, holds, decided = [], True, False
    teachers = sorted({r["teacher"] for r in rows if r["condition"] == "supervised"})
    for teacher in teachers:
        base = inputs_to_reach(rows, teacher, spec.than, spec.acceptance)
        b = median_inputs(base)
        for mode in candidates:
            robots = inputs_to_reach(rows, teacher, mode, spec.acceptance)
            m = median_inputs(robots)
            decided = decided or not (math.isinf(m) and math.isinf(b))
            holds = holds and m < b
            lines.append(
                f"{teacher}: {mode} {_fmt_inputs(m)} (reached by {_reached(robots)}) vs {spec.than} "
                f"{_fmt_inputs(b)} (reached by {_reached(base)})"
            )
    detail = f"median teacher inputs to reach {spec.acceptance:.0%} acceptance: " + "; ".join(lines)
    if not decided:
        detail += " (no robot of either mode reached it: the study cannot tell them apart)"
        return {**result, "holds": None, "detail": detail}
    return {**result, "holds": holds, "detail": detail}


def _fmt_inputs(v: float) -> str:
    return "never" if math.isinf(v) else f"{v:.0f}"


def _reached(robots: Sequence[dict[str, Any]]) -> str:
    return f"{sum(r['inputs'] is not None for r in robots)}/{len(robots)} robots"
