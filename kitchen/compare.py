"""The papers' comparison, simulated: both methods, both kinds of teacher, across seeds.

Each session keeps its own event log; the tidy table (one row per session) and the report are
computed from those logs. The report puts the simulated medians next to seed 001's Table 1 (the
non-experts) and seed 000's Table 2 (the expert), and says for each measure whether the simulated
difference points the same way as the published one. The teachers are not fitted to the papers:
whatever the directions, they are reported as they come out.
"""

from __future__ import annotations

import csv
import html
import json
import math
import statistics
import tomllib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from kitchen.metrics import summarise
from kitchen.session import METHODS, KitchenConfig, KitchenSession
from kitchen.teachers import PROFILES, TeacherProfile
from kitchen.teachers import teacher as simulated_teacher
from sandtray import bounds
from sandtray.eventlog import EventLog

#: The measures, as (column, label, lower is better).
MEASURES: tuple[tuple[str, str, bool], ...] = (
    ("performance", "Performance (steps, 0-6)", False),
    ("teaching_time_min", "Teaching time (min)", True),
    ("failures", "Failures while teaching", True),
    ("inputs", "Inputs", True),
)
#: Seed 001, Table 1: medians of the non-experts (n = 20 per method), IRL vs SPARC.
PUBLISHED_NON_EXPERT: dict[str, tuple[float, float]] = {
    "performance": (0, 6),
    "teaching_time_min": (16.3, 8.97),
    "failures": (9, 3),
    "inputs": (248, 141),
}
#: Seed 000, Table 2: the expert's means (SD) over 5 runs, IRL vs SPARC (inputs not reported).
PUBLISHED_EXPERT: dict[str, tuple[str, str]] = {
    "performance": ("6 (0)", "6 (0)"),
    "teaching_time_min": ("4.5 (0.67)", "0.60 (0.03)"),
    "failures": ("3.2 (0.84)", "0 (0)"),
}
WORKLOAD_NOTE = (
    "Workload (NASA-TLX, seed 000 5.1.5, the first system used): IRL 12.9 (2.33) vs SPARC 8.95 "
    "(3.02), apparently on the form's 0-20 scale (64.5 vs 44.8 on the 0-100 scale of the raw TLX "
    "here). It is asked of a person after the test in the browser (`sandtray kitchen serve`, the "
    "`questionnaire` event and `tlx` in `summary.json`); simulated teachers have no workload."
)
COLUMNS = (
    "method", "teacher", "seed", "performance", "teaching_time_min", "failures", "inputs",
    "commands", "guidance", "rewards", "late_inputs", "refused_inputs", "episodes", "successes",
    "teaching_end", "test_outcome", "test_steps", "proposals", "proposals_accepted",
)  # fmt: skip


# ------------------------------------------------------------------------------ the study file
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Unit = Annotated[float, Field(ge=0.0, le=1.0)]
Positive = Annotated[float, Field(gt=0.0)]


class TeacherOverrides(_Strict):
    likelihood: Unit | None = None
    consistency: Unit | None = None
    reaction_median_s: Positive | None = None
    reaction_sigma: Annotated[float, Field(ge=0.0)] | None = None
    careful_share: Unit | None = None


class SessionOverrides(_Strict):
    window_s: Positive = 2.0
    action_s: Positive = 0.5
    time_limit_min: Positive = 25.0
    test_max_steps: Annotated[int, Field(ge=1)] = 100


class KitchenStudy(_Strict):
    """``studies/kitchen.toml``: what to run. Every field has the default documented in
    ``docs/kitchen.md``; a file only needs what it changes."""

    seeds: str = "1-20"
    methods: list[str] = Field(default_factory=lambda: list(METHODS))
    teachers: dict[str, TeacherOverrides] = Field(
        default_factory=lambda: {name: TeacherOverrides() for name in PROFILES}
    )
    session: SessionOverrides = SessionOverrides()

    @field_validator("methods")
    @classmethod
    def _methods(cls, v: list[str]) -> list[str]:
        _some_of("methods", list(v), METHODS)
        return v

    @field_validator("teachers")
    @classmethod
    def _teachers(cls, v: dict[str, TeacherOverrides]) -> dict[str, TeacherOverrides]:
        _some_of("teachers", list(v), PROFILES)
        return v

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: str) -> str:
        parse_seeds(v)
        return v

    def seed_list(self) -> list[int]:
        return parse_seeds(self.seeds)

    def profiles(self) -> dict[str, TeacherProfile]:
        out = {}
        for name, o in self.teachers.items():
            changes = {k: v for k, v in o.model_dump().items() if v is not None}
            out[name] = replace(PROFILES[name], **changes)
        return out

    def config(self, method: str) -> KitchenConfig:
        s = self.session
        return KitchenConfig(
            method=method,  # type: ignore[arg-type]
            window_s=s.window_s,
            action_s=s.action_s,
            time_limit_s=s.time_limit_min * 60.0,
            test_max_steps=s.test_max_steps,
        )


def _some_of(field: str, names: list[str], allowed: Iterable[str]) -> None:
    """At least one name, each of them allowed: else a ValueError naming the allowed ones."""
    allowed = list(allowed)
    if not names or any(n not in allowed for n in names):
        raise ValueError(f"{field} must be some of {', '.join(allowed)}, got {names}")


def parse_seeds(text: str) -> list[int]:
    """``1-20`` or ``1,4,9`` (or both: ``1-5,9``); the platform's one rule for seed lists."""
    return bounds.parse_seeds(text)


def load_study(path: Path) -> KitchenStudy:
    """The study file, or a ValueError that names the file and the bad field."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: not valid TOML ({e})") from None
    try:
        return KitchenStudy.model_validate(data)
    except ValidationError as e:
        first = e.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "(top level)"
        raise ValueError(f"{path}: {where}: {first['msg']}") from None


# ------------------------------------------------------------------------------ running
def run_one(
    method: str, profile: TeacherProfile, seed: int, config: KitchenConfig, log: EventLog
) -> dict[str, Any]:
    """One simulated session; its row, computed from its log."""
    session = KitchenSession(
        simulated_teacher(profile, seed),
        config=config,
        seed=seed,
        log=log,
        teacher_name=profile.name,
    )
    session.run()
    row = summarise(log.events)
    return {c: row.get(c) for c in COLUMNS}


def run_study(
    study: KitchenStudy,
    out: Path,
    *,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every (method, teacher, seed); write ``out/logs/*.jsonl``, ``runs.csv``,
    ``summary.csv``, ``report.md`` (and ``report.png`` if matplotlib is there)."""
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    profiles = study.profiles()
    for method in study.methods:
        for name, profile in profiles.items():
            for seed in study.seed_list():
                log = EventLog(logs / f"{method}-{name}-s{seed}.jsonl")
                try:
                    row = run_one(method, profile, seed, study.config(method), log)
                finally:
                    log.close()
                rows.append(row)
                if on_done is not None:
                    on_done(row)
    write_outputs(out, rows, study)
    return rows


#: Griffith et al. (2013)'s grid, as seed 004 reports it: the sensitivity of the comparison to the
#: non-expert's likelihood and consistency.
SENSITIVITY_GRID: tuple[tuple[float, float], ...] = tuple(
    (likelihood, consistency) for likelihood in (0.5, 1.0) for consistency in (0.55, 0.8, 1.0)
)


def run_sensitivity(
    study: KitchenStudy,
    out: Path,
    *,
    teacher_name: str = "non-expert",
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """The comparison again for each (likelihood, consistency) of :data:`SENSITIVITY_GRID`, the
    other parameters as in ``study``; ``sensitivity.csv`` and a section of its own
    (``sensitivity.md``). Logs are not kept (the rows are computed from them in memory)."""
    base = study.profiles()[teacher_name]
    rows: list[dict[str, Any]] = []
    for likelihood, consistency in SENSITIVITY_GRID:
        profile = replace(base, likelihood=likelihood, consistency=consistency)
        for method in study.methods:
            for seed in study.seed_list():
                row = run_one(method, profile, seed, study.config(method), EventLog(keep=None))
                row.update(likelihood=likelihood, consistency=consistency)
                rows.append(row)
                if on_done is not None:
                    on_done(row)
    cols = ("likelihood", "consistency", *COLUMNS)
    with (out / "sensitivity.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=cols, lineterminator="\n")
        w.writeheader()
        w.writerows({c: r.get(c) for c in cols} for r in rows)
    (out / "sensitivity.md").write_text(sensitivity_markdown(rows, teacher_name), encoding="utf-8")
    return rows


def sensitivity_markdown(rows: Sequence[dict[str, Any]], teacher_name: str) -> str:
    header = ["L", "C", *(f"{label.split(' (')[0]} IRL vs SPARC" for _, label, _ in MEASURES),
              "directions as published"]  # fmt: skip
    table = []
    for likelihood, consistency in SENSITIVITY_GRID:
        cell = [
            r for r in rows if r["likelihood"] == likelihood and r["consistency"] == consistency
        ]
        cells, same = [], 0
        for col, _, lower in MEASURES:
            irl = _median(r[col] for r in cell if r["method"] == "irl")
            sparc = _median(r[col] for r in cell if r["method"] == "sparc")
            cells.append(f"{_fmt(irl)} vs {_fmt(sparc)}")
            same += _direction(irl, sparc, lower) == "SPARC better"
        table.append([f"{likelihood:g}", f"{consistency:g}", *cells, f"{same} of {len(MEASURES)}"])
    return "\n".join([
        f"## Sensitivity: the {teacher_name}'s likelihood L and consistency C",
        "",
        "Medians, IRL vs SPARC, over the same seeds, for Griffith et al.'s values of L and C (seed "
        "004); every other parameter as in the study. Published (seed 001, Table 1): SPARC better "
        "on all four.",
        "",
        _md_table(header, table),
        "",
    ])  # fmt: skip


# ------------------------------------------------------------------------------ statistics
def rank_sum(a: Sequence[float], b: Sequence[float]) -> tuple[float, float]:
    """Wilcoxon rank-sum z (normal approximation, tie-corrected; positive when ``a`` ranks higher)
    and the effect size r = z / sqrt(n), as seed 001's Table 1 reports them."""
    x = np.concatenate([np.asarray(a, float), np.asarray(b, float)])
    n1, n2 = len(a), len(b)
    n = n1 + n2
    if n1 == 0 or n2 == 0:
        return math.nan, math.nan
    order = x.argsort(kind="stable")
    ranks = np.empty(n)
    ranks[order] = np.arange(1, n + 1)
    vals, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
    ranks = np.array([ranks[inverse == k].mean() for k in range(len(vals))])[inverse]
    w = ranks[:n1].sum()
    mean = n1 * (n + 1) / 2
    var = n1 * n2 / 12 * ((n + 1) - ((counts**3 - counts).sum()) / (n * (n - 1)))
    if var <= 0:
        return 0.0, 0.0
    z = (w - mean) / math.sqrt(var)
    return z, z / math.sqrt(n)


def _median(values: Iterable[Any]) -> float | None:
    v = [float(x) for x in values if x is not None]
    return statistics.median(v) if v else None


def _mean(values: Sequence[Any]) -> float | None:
    return round(statistics.mean(float(x) for x in values), 4) if values else None


def _mean_sd(values: Iterable[Any]) -> str:
    v = [float(x) for x in values if x is not None]
    if not v:
        return "-"
    sd = statistics.stdev(v) if len(v) > 1 else 0.0
    return f"{statistics.mean(v):.2f} ({sd:.2f})"


def _fmt(x: float | None) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.3g}" if abs(x) < 1000 else f"{x:.0f}"


def _direction(irl: float | None, sparc: float | None, lower_better: bool) -> str:
    if irl is None or sparc is None:
        return "-"
    if irl == sparc:
        return "equal"
    sparc_better = sparc < irl if lower_better else sparc > irl
    return "SPARC better" if sparc_better else "IRL better"


def summary_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Medians per (teacher, method) and measure, with the rank-sum z between methods."""
    out = []
    for teacher in dict.fromkeys(r["teacher"] for r in rows):
        by = {m: [r for r in rows if r["teacher"] == teacher and r["method"] == m] for m in METHODS}
        for col, label, lower in MEASURES:
            irl = [r[col] for r in by["irl"] if r[col] is not None]
            sparc = [r[col] for r in by["sparc"] if r[col] is not None]
            z, eff = rank_sum(irl, sparc)
            out.append({
                "teacher": teacher, "measure": col, "label": label, "n_irl": len(irl),
                "n_sparc": len(sparc), "median_irl": _median(irl), "median_sparc": _median(sparc),
                "mean_sd_irl": _mean_sd(irl), "mean_sd_sparc": _mean_sd(sparc),
                "mean_irl": _mean(irl), "mean_sparc": _mean(sparc),
                "z": None if math.isnan(z) else round(z, 3),
                "effect_size": None if math.isnan(eff) else round(eff, 3),
                "direction": _direction(_median(irl), _median(sparc), lower),
            })  # fmt: skip
    return out


# ------------------------------------------------------------------------------ writing
def write_outputs(out: Path, rows: Sequence[dict[str, Any]], study: KitchenStudy) -> None:
    with (out / "runs.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    summary = summary_rows(rows)
    with (out / "summary.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(summary[0]) if summary else [], lineterminator="\n")
        w.writeheader()
        w.writerows(summary)
    plotted = write_plot(out / "report.png", rows)
    (out / "report.md").write_text(report_markdown(rows, summary, study, plotted), encoding="utf-8")
    (out / "study.json").write_text(
        json.dumps(
            {
                "study": study.model_dump(),
                "profiles": {k: asdict(v) for k, v in study.profiles().items()},
            },
            indent=2,
        )
        + "\n",
        encoding="utf-8",
    )


def comparison_table(summary: Sequence[dict[str, Any]], teacher: str) -> list[list[str]]:
    """Rows of the side-by-side table for one kind of teacher (markdown-ready cells)."""
    table = []
    for s in summary:
        if s["teacher"] != teacher:
            continue
        col = s["measure"]
        if teacher == "expert":
            pub = PUBLISHED_EXPERT.get(col)
            published = f"{pub[0]} vs {pub[1]}" if pub else "not reported"
            pub_dir = {
                "performance": "equal",
                "teaching_time_min": "SPARC better",
                "failures": "SPARC better",
            }.get(col, "-")
            sim = f"{s['mean_sd_irl']} vs {s['mean_sd_sparc']}"
            lower = next(lb for c, _, lb in MEASURES if c == col)
            sim_dir = _direction(s["mean_irl"], s["mean_sparc"], lower)
        else:
            p = PUBLISHED_NON_EXPERT[col]
            published = f"{_fmt(p[0])} vs {_fmt(p[1])}"
            lower = next(lb for c, _, lb in MEASURES if c == col)
            pub_dir = _direction(p[0], p[1], lower)
            sim = f"{_fmt(s['median_irl'])} vs {_fmt(s['median_sparc'])}"
            sim_dir = s["direction"]
        same = "yes" if pub_dir == sim_dir else ("-" if pub_dir == "-" else "**no**")
        table.append(
            [
                s["label"], published, pub_dir, sim, sim_dir, same,
                _fmt(s["z"]), _fmt(s["effect_size"]),
            ]
        )  # fmt: skip
    return table


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(html.escape(c, quote=False) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def report_markdown(
    rows: Sequence[dict[str, Any]],
    summary: Sequence[dict[str, Any]],
    study: KitchenStudy,
    plotted: bool,
) -> str:
    seeds = study.seed_list()
    parts = [
        "# Sophie's Kitchen: SPARC vs Interactive RL, simulated teachers",
        "",
        f"{len(rows)} sessions: methods {', '.join(study.methods)}; teachers "
        f"{', '.join(study.teachers)}; seeds {study.seeds} ({len(seeds)} per cell). "
        "Logs in `logs/`, one row per session in `runs.csv`, medians in `summary.csv`.",
        "",
        "Published figures are seed 001's Table 1 (non-experts, medians, n = 20) and seed 000's "
        "Table 2 (the expert, mean (SD) of 5 runs). Simulated: medians (non-experts) or mean (SD) "
        "(expert), IRL vs SPARC; the direction compares medians (non-experts) or means (expert). "
        "*z* and *r*: Wilcoxon rank-sum IRL vs SPARC on the simulated "
        "sessions (positive: IRL higher). The teachers are not fitted to the papers.",
    ]
    header = ["measure", "published IRL vs SPARC", "published", "simulated IRL vs SPARC",
              "simulated", "same direction", "z", "r"]  # fmt: skip
    for teacher, title in (("non-expert", "Non-experts (seed 001, Table 1)"),
                           ("expert", "The expert (seed 000, Table 2)")):  # fmt: skip
        if teacher in study.teachers and set(study.methods) == set(METHODS):
            parts += ["", f"## {title}", "", _md_table(header, comparison_table(summary, teacher))]
            if teacher == "non-expert":
                parts += ["", WORKLOAD_NOTE]
    parts += ["", "## Every cell", ""]
    cells = []
    for teacher in study.teachers:
        for method in study.methods:
            rs = [r for r in rows if r["teacher"] == teacher and r["method"] == method]
            if not rs:
                continue
            succ = sum(r["performance"] == 6 for r in rs)
            ready = sum(r["teaching_end"] == "ready" for r in rs)
            cells.append([
                teacher, method, str(len(rs)),
                *(_fmt(_median(r[c] for r in rs)) for c, _, _ in MEASURES),
                f"{succ}/{len(rs)}", f"{ready}/{len(rs)}",
                _fmt(_median(r["late_inputs"] for r in rs)),
            ])  # fmt: skip
    parts.append(
        _md_table(
            ["teacher", "method", "n", "performance", "time (min)", "failures", "inputs",
             "taught to 6", "stopped as ready", "late inputs"],
            cells,
        )
    )  # fmt: skip
    if plotted:
        parts += ["", "![the four measures per session](report.png)"]
    return "\n".join(parts) + "\n"


def write_plot(path: Path, rows: Sequence[dict[str, Any]]) -> bool:
    """Every session as a point, medians as bars, like seed 001's Figure 2; False without
    matplotlib (the ``plots`` extra)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    teachers = list(dict.fromkeys(r["teacher"] for r in rows))
    fig, axes = plt.subplots(1, len(MEASURES), figsize=(3.2 * len(MEASURES), 3.4))
    rng = np.random.default_rng(0)
    groups = [(t, m) for t in teachers for m in ("irl", "sparc")]
    for ax, (col, label, _) in zip(np.atleast_1d(axes), MEASURES, strict=True):
        for k, (t, m) in enumerate(groups):
            vals = [float(r[col]) for r in rows if r["teacher"] == t and r["method"] == m
                    and r[col] is not None]  # fmt: skip
            if not vals:
                continue
            xs = k + rng.uniform(-0.15, 0.15, len(vals))
            ax.scatter(xs, vals, s=14, color="#adb5bd" if m == "irl" else "#ffa94d", zorder=2)
            med = statistics.median(vals)
            ax.plot([k - 0.3, k + 0.3], [med, med], color="black", lw=2.5, zorder=3)
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels([f"{m.upper()}\n{t}" for t, m in groups], fontsize=8)
        ax.set_title(label, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True
