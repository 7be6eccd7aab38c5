"""The papers' comparison, simulated: both methods, both kinds of teacher, both initial values of
the learner, across seeds.

Each session keeps its own event log; the tidy table (one row per session) and the report are
computed from those logs. The report puts the simulated figures next to seed 001's Table 1 (the
non-experts) and seed 000's Table 2 (the expert). A direction counts only when the Wilcoxon
rank-sum test (scipy's Mann-Whitney U, two-sided, tie-corrected) says p < .05; the effect size is
seed 001's r = z / sqrt(n). The seeds on which any choice was made (``choice_seeds``: the teachers'
calibration, the model's development) are reported apart from the held-out ones. The teachers are
not fitted to the papers' results: performance is a prediction, reported as it comes out.
"""

from __future__ import annotations

import csv
import html
import json
import math
import statistics
import tomllib
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from kitchen.learner import ALPHA, GAMMA, INITIAL_Q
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
#: Seed 001, Table 1: medians of the non-experts (n = 20 per method), IRL vs SPARC, all four
#: significant (p < .05, Wilcoxon rank sum), with their z and effect size r.
PUBLISHED_NON_EXPERT: dict[str, tuple[float, float, float, float]] = {
    "performance": (0, 6, -4.2, -0.67),
    "teaching_time_min": (16.3, 8.97, 2.53, 0.4),
    "failures": (9, 3, 4.06, 0.641),
    "inputs": (248, 141, 1.98, 0.312),
}
#: Seed 000, Table 2: the expert's means (SD) over 5 runs, IRL vs SPARC (inputs not reported);
#: time and failures differ (t-test, p < .001), performance is 6 in every run of both.
PUBLISHED_EXPERT: dict[str, tuple[str, str, str]] = {
    "performance": ("6 (0)", "6 (0)", "equal"),
    "teaching_time_min": ("4.5 (0.67)", "0.60 (0.03)", "SPARC better"),
    "failures": ("3.2 (0.84)", "0 (0)", "SPARC better"),
}
#: What the papers report of their non-experts' teaching, per method (the teachers' process
#: figures; see docs/kitchen.md): inputs a minute (seed 001's median inputs over its median time)
#: and the share who let Sophie bake alone before the test (seed 000, 6.3.3; SPARC only).
PUBLISHED_PROCESS: dict[str, dict[str, float | None]] = {
    "sparc": {"inputs_per_min": 141 / 8.97, "baked_alone": 0.375},
    "irl": {"inputs_per_min": 248 / 16.3, "baked_alone": None},
}
SIGNIFICANCE = 0.05
WORKLOAD_NOTE = (
    "Workload (NASA-TLX, seed 000 5.1.5, the first system used): IRL 12.9 (2.33) vs SPARC 8.95 "
    "(3.02), apparently on the form's 0-20 scale (64.5 vs 44.8 on the 0-100 scale of the raw TLX "
    "here). It is asked of a person after the test in the browser (`sandtray kitchen serve`, the "
    "`questionnaire` event and `tlx` in `summary.json`); simulated teachers have no workload."
)
COLUMNS = (
    "method", "teacher", "initial_q", "seed", "performance", "teaching_time_min", "failures",
    "inputs", "commands", "guidance", "rewards", "late_inputs", "refused_inputs", "episodes",
    "successes", "unaided_successes", "teaching_end", "stopped_because", "test_outcome",
    "test_steps", "proposals", "proposals_accepted",
)  # fmt: skip
TEST_ENDS = ("success", "failure", "stopped", "step_limit")
"""How a test run ends: a cake, a failure, the teacher stopped it (a loop), the step cap."""


# ------------------------------------------------------------------------------ the study file
class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Unit = Annotated[float, Field(ge=0.0, le=1.0)]
Positive = Annotated[float, Field(gt=0.0)]
NonNegative = Annotated[float, Field(ge=0.0)]


class TeacherOverrides(_Strict):
    attention: Unit | None = None
    consistency: Unit | None = None
    forcing_share: Unit | None = None
    reaction_median_s: Positive | None = None
    reaction_sigma: NonNegative | None = None
    careful_share: Unit | None = None
    patience_median_min: Positive | None = None
    patience_sigma: NonNegative | None = None
    two_action_share: Unit | None = None
    stuck_repeat: Unit | None = None


class SessionOverrides(_Strict):
    window_s: Positive = 2.0
    reward_wait_s: Positive = 2.0
    guidance_wait_s: Positive = 2.0
    action_s: Positive = 0.5
    time_limit_min: Positive = 25.0
    test_max_steps: Annotated[int, Field(ge=1)] = 100


class LearnerSettings(_Strict):
    alpha: Annotated[float, Field(gt=0.0, le=1.0)] = ALPHA
    gamma: Annotated[float, Field(ge=0.0, lt=1.0)] = GAMMA
    initial_q: list[float] = Field(default_factory=lambda: [INITIAL_Q, 0.0])
    """Every value is a cell of its own: seed 003's 0.5, and 0."""

    @field_validator("initial_q")
    @classmethod
    def _some(cls, v: list[float]) -> list[float]:
        if not v or len(set(v)) != len(v) or not all(math.isfinite(x) for x in v):
            raise ValueError(f"initial_q must be distinct finite numbers, at least one; got {v}")
        return v


class KitchenStudy(_Strict):
    """``studies/kitchen.toml``: what to run. Every field has the default documented in
    ``docs/kitchen.md``; a file only needs what it changes."""

    seeds: str = "1-100"
    choice_seeds: str = "1-20"
    """The seeds any choice was made on (calibration, development): reported apart."""
    methods: list[str] = Field(default_factory=lambda: list(METHODS))
    teachers: dict[str, TeacherOverrides] = Field(
        default_factory=lambda: {name: TeacherOverrides() for name in PROFILES}
    )
    session: SessionOverrides = SessionOverrides()
    learner: LearnerSettings = LearnerSettings()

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

    @field_validator("seeds", "choice_seeds")
    @classmethod
    def _seeds(cls, v: str) -> str:
        if v.strip():
            parse_seeds(v)
        return v

    def seed_list(self) -> list[int]:
        return parse_seeds(self.seeds)

    def choice_list(self) -> set[int]:
        return set(parse_seeds(self.choice_seeds)) if self.choice_seeds.strip() else set()

    def profiles(self) -> dict[str, TeacherProfile]:
        out = {}
        for name, o in self.teachers.items():
            changes = {k: v for k, v in o.model_dump().items() if v is not None}
            out[name] = replace(PROFILES[name], **changes)
        return out

    def config(self, method: str, initial_q: float | None = None) -> KitchenConfig:
        s, learner = self.session, self.learner
        return KitchenConfig(
            method=method,  # type: ignore[arg-type]
            window_s=s.window_s,
            reward_wait_s=s.reward_wait_s,
            guidance_wait_s=s.guidance_wait_s,
            action_s=s.action_s,
            time_limit_s=s.time_limit_min * 60.0,
            test_max_steps=s.test_max_steps,
            alpha=learner.alpha,
            gamma=learner.gamma,
            initial_q=learner.initial_q[0] if initial_q is None else initial_q,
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
    row["initial_q"] = config.initial_q
    return {c: row.get(c) for c in COLUMNS}


def run_study(
    study: KitchenStudy,
    out: Path,
    *,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every (initial Q, method, teacher, seed); write ``out/logs/*.jsonl``, ``runs.csv``,
    ``summary.csv``, ``report.md`` (and ``report.png`` if matplotlib is there)."""
    logs = out / "logs"
    logs.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    profiles = study.profiles()
    for q in study.learner.initial_q:
        for method in study.methods:
            for name, profile in profiles.items():
                for seed in study.seed_list():
                    log = EventLog(logs / f"{method}-{name}-q{q:g}-s{seed}.jsonl")
                    try:
                        row = run_one(method, profile, seed, study.config(method, q), log)
                    finally:
                        log.close()
                    rows.append(row)
                    if on_done is not None:
                        on_done(row)
    write_outputs(out, rows, study)
    return rows


# ------------------------------------------------------------------------------ statistics
def rank_sum(a: Sequence[float], b: Sequence[float]) -> tuple[float, float, float]:
    """Wilcoxon rank-sum (scipy's Mann-Whitney U, two-sided, normal approximation with the tie
    correction): (z, p, r). z is positive when ``a`` ranks higher; r = z / sqrt(n) as seed 001's
    Table 1 reports it. NaNs when a side is empty; (0, 1, 0) when every value is the same."""
    from scipy.stats import mannwhitneyu, norm

    n1, n2 = len(a), len(b)
    if n1 == 0 or n2 == 0:
        return math.nan, math.nan, math.nan
    if len(set(map(float, a)) | set(map(float, b))) == 1:
        return 0.0, 1.0, 0.0
    res = mannwhitneyu(a, b, alternative="two-sided", method="asymptotic", use_continuity=False)
    p = float(res.pvalue)
    z = float(norm.isf(p / 2)) * (1.0 if res.statistic > n1 * n2 / 2 else -1.0)
    if res.statistic == n1 * n2 / 2:
        z = 0.0
    return z, p, z / math.sqrt(n1 + n2)


def share_test(a: Sequence[bool], b: Sequence[bool]) -> float:
    """Fisher's exact test (two-sided) of two shares: its p."""
    from scipy.stats import fisher_exact

    table = [[sum(a), len(a) - sum(a)], [sum(b), len(b) - sum(b)]]
    return float(fisher_exact(table).pvalue)


def _median(values: Iterable[Any]) -> float | None:
    v = [float(x) for x in values if x is not None]
    return statistics.median(v) if v else None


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


def _p(p: float | None) -> str:
    if p is None or math.isnan(p):
        return "-"
    return "< .001" if p < 0.001 else f"{p:.3f}".lstrip("0")


def direction(z: float, p: float, lower_better: bool) -> str:
    """Which method the test favours, counted only when significant (p < .05)."""
    if math.isnan(p) or p >= SIGNIFICANCE:
        return "no difference"
    irl_higher = z > 0
    return "SPARC better" if irl_higher == lower_better else "IRL better"


def group_of(seed: int, study: KitchenStudy) -> str:
    return "choice" if seed in study.choice_list() else "held out"


GROUPS = ("held out", "choice", "all")
"""The seed groups the summary reports: held out, the seeds any choice was made on, both."""


def summary_rows(rows: Sequence[dict[str, Any]], study: KitchenStudy) -> list[dict[str, Any]]:
    """Per (seed group, teacher, initial Q) and measure: n, medians, mean (SD), the rank-sum test
    IRL vs SPARC (z, p, r) and the direction it supports; plus the share of tests reaching all 6
    steps (Fisher's exact test)."""
    out = []
    for group in GROUPS:
        grouped = [r for r in rows if group == "all" or group_of(r["seed"], study) == group]
        for teacher in dict.fromkeys(r["teacher"] for r in rows):
            for q in dict.fromkeys(r["initial_q"] for r in rows):
                cell = [r for r in grouped if r["teacher"] == teacher and r["initial_q"] == q]
                by = {m: [r for r in cell if r["method"] == m] for m in METHODS}
                if not by["irl"] or not by["sparc"]:
                    continue
                base = {"group": group, "teacher": teacher, "initial_q": q}
                for col, label, lower in MEASURES:
                    irl = [r[col] for r in by["irl"] if r[col] is not None]
                    sparc = [r[col] for r in by["sparc"] if r[col] is not None]
                    z, p, eff = rank_sum(irl, sparc)
                    out.append({
                        **base, "measure": col, "label": label, "n_irl": len(irl),
                        "n_sparc": len(sparc), "median_irl": _median(irl),
                        "median_sparc": _median(sparc), "mean_sd_irl": _mean_sd(irl),
                        "mean_sd_sparc": _mean_sd(sparc),
                        "z": None if math.isnan(z) else round(z, 3),
                        "p": None if math.isnan(p) else p,
                        "effect_size": None if math.isnan(eff) else round(eff, 3),
                        "direction": direction(z, p, lower),
                    })  # fmt: skip
                six_irl = [r["performance"] == 6 for r in by["irl"]]
                six_sparc = [r["performance"] == 6 for r in by["sparc"]]
                p6 = share_test(six_irl, six_sparc)
                diff = np.mean(six_irl) - np.mean(six_sparc)
                out.append({
                    **base, "measure": "reached_6", "label": "Tests reaching all 6 steps",
                    "n_irl": len(six_irl), "n_sparc": len(six_sparc),
                    "median_irl": float(np.mean(six_irl)), "median_sparc": float(np.mean(six_sparc)),
                    "mean_sd_irl": "", "mean_sd_sparc": "", "z": None, "p": p6,
                    "effect_size": round(float(diff), 3),
                    "direction": direction(float(diff), p6, False),
                })  # fmt: skip
    return out


def _summary(
    summary: Sequence[dict[str, Any]], group: str, teacher: str, q: float
) -> list[dict[str, Any]]:
    return [
        s
        for s in summary
        if s["group"] == group and s["teacher"] == teacher and s["initial_q"] == q
    ]


def comparison_table(
    summary: Sequence[dict[str, Any]], teacher: str, q: float, group: str = "held out"
) -> list[list[str]]:
    """Rows of the side-by-side table for one kind of teacher, initial Q and seed group, in plain
    text (the report's Markdown bolds a "no")."""
    table = []
    for s in _summary(summary, group, teacher, q):
        col = s["measure"]
        n = f"{s['n_irl']}+{s['n_sparc']}"
        if col == "reached_6":
            sim = f"{s['median_irl']:.0%} vs {s['median_sparc']:.0%}"
            pub = "-" if teacher == "expert" else "12.5% vs >= 50%"
            pub_dir = "-"
            stats = ["", _p(s["p"]), f"{s['effect_size']:+.2f}"]
        elif teacher == "expert":
            published = PUBLISHED_EXPERT.get(col)
            pub = f"{published[0]} vs {published[1]}" if published else "not reported"
            pub_dir = published[2] if published else "-"
            sim = f"{s['mean_sd_irl']} vs {s['mean_sd_sparc']}"
            stats = [_fmt(s["z"]), _p(s["p"]), _fmt(s["effect_size"])]
        else:
            irl, sparc, _, _ = PUBLISHED_NON_EXPERT[col]
            pub = f"{_fmt(irl)} vs {_fmt(sparc)}"
            pub_dir = "SPARC better"
            sim = f"{_fmt(s['median_irl'])} vs {_fmt(s['median_sparc'])}"
            stats = [_fmt(s["z"]), _p(s["p"]), _fmt(s["effect_size"])]
        sim_dir = s["direction"]
        if pub_dir == "-":
            same = "-"
        elif pub_dir == "equal":
            same = "yes" if sim_dir == "no difference" else "no"
        else:
            same = "yes" if sim_dir == pub_dir else "no"
        table.append([s["label"], pub, pub_dir, n, sim, *stats, sim_dir, same])
    return table


TABLE_HEADER = ("measure", "published IRL vs SPARC", "published", "n", "simulated IRL vs SPARC",
                "z", "p", "r", "simulated", "same")  # fmt: skip


def process_table(rows: Sequence[dict[str, Any]], q: float, study: KitchenStudy) -> list[list[str]]:
    """The non-experts' teaching beside what the papers report of it, per method (held-out
    seeds): inputs a minute, the share who saw Sophie bake alone before the test, why teaching
    ended, how the test ended."""
    table = []
    for method in ("sparc", "irl"):
        rs = [r for r in rows if r["teacher"] == "non-expert" and r["method"] == method
              and r["initial_q"] == q and group_of(r["seed"], study) == "held out"]  # fmt: skip
        if not rs:
            continue
        pub = PUBLISHED_PROCESS[method]
        time_med = _median(r["teaching_time_min"] for r in rs) or 0.0
        rate = (_median(r["inputs"] for r in rs) or 0.0) / time_med if time_med else math.nan
        alone = np.mean([r["unaided_successes"] > 0 for r in rs])
        why = Counter(r["stopped_because"] for r in rs)
        ends = Counter(r["test_outcome"] for r in rs)
        published_alone = pub["baked_alone"]
        table.append([
            method.upper(), f"{pub['inputs_per_min']:.1f}", f"{rate:.1f}",
            "-" if published_alone is None else f"{published_alone:.1%}", f"{alone:.1%}",
            ", ".join(f"{k} {v}" for k, v in sorted(why.items())),
            ", ".join(f"{k} {ends.get(k, 0)}" for k in TEST_ENDS),
        ])  # fmt: skip
    return table


PROCESS_HEADER = ("method", "inputs/min published", "simulated", "baked alone published",
                  "simulated", "teaching ended", "test ended")  # fmt: skip


# ------------------------------------------------------------------------------ writing
def write_outputs(out: Path, rows: Sequence[dict[str, Any]], study: KitchenStudy) -> None:
    with (out / "runs.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    summary = summary_rows(rows, study)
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


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    def cell(c: str) -> str:
        c = html.escape(c, quote=False)
        return "**no**" if c == "no" else c

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _seeds_text(seeds: Iterable[int]) -> str:
    """``1-20, 31`` for a set of seeds."""
    s = sorted(set(seeds))
    parts, start = [], None
    for i, x in enumerate(s):
        if start is None:
            start = x
        if i + 1 == len(s) or s[i + 1] != x + 1:
            parts.append(f"{start}" if start == x else f"{start}-{x}")
            start = None
    return ", ".join(parts) or "none"


def report_markdown(
    rows: Sequence[dict[str, Any]],
    summary: Sequence[dict[str, Any]],
    study: KitchenStudy,
    plotted: bool,
) -> str:
    seeds = study.seed_list()
    held = [s for s in seeds if s not in study.choice_list()]
    chosen = [s for s in seeds if s in study.choice_list()]
    qs = list(dict.fromkeys(r["initial_q"] for r in rows))
    parts = [
        "# Sophie's Kitchen: SPARC vs Interactive RL, simulated teachers",
        "",
        f"{len(rows)} sessions: methods {', '.join(study.methods)}; teachers "
        f"{', '.join(study.teachers)}; initial Q {', '.join(f'{q:g}' for q in qs)}; seeds "
        f"{study.seeds} ({len(seeds)} per cell). Held out: seeds {_seeds_text(held)}; the seeds "
        f"any choice was made on (calibration, development): {_seeds_text(chosen)}, reported "
        "apart. Logs in `logs/`, one row per session in `runs.csv`, every test in `summary.csv`.",
        "",
        "Published: seed 001's Table 1 (non-experts, medians, n = 20 per method, all four "
        "differences significant) and seed 000's Table 2 (the expert, mean (SD) of 5 runs). "
        "Simulated: medians (non-experts) or mean (SD) (expert), IRL vs SPARC; *z*, *p* and *r*: "
        "Wilcoxon rank-sum IRL vs SPARC (positive z: IRL higher; r = z / sqrt(n)); a direction "
        "counts only when p < .05. *Tests reaching all 6 steps*: shares, Fisher's exact test, "
        "the difference as effect (published: 12.5% of IRL participants succeeded, seed 000 6.1; "
        "SPARC's median is 6, so at least half). The teachers are not fitted to the papers' "
        "results: performance is a prediction.",
    ]
    for q in qs:
        for group, seeds_of in (("held out", held), ("choice", chosen)):
            if not seeds_of:
                continue
            where = (
                f"held-out seeds {_seeds_text(seeds_of)}"
                if group == "held out"
                else f"the seeds the choices were made on, {_seeds_text(seeds_of)}"
            )
            for teacher, title in (("non-expert", "Non-experts (seed 001, Table 1)"),
                                   ("expert", "The expert (seed 000, Table 2)")):  # fmt: skip
                table = comparison_table(summary, teacher, q, group)
                if teacher not in study.teachers or not table:
                    continue
                parts += ["", f"## {title}: initial Q {q:g}, {where}", ""]
                parts.append(_md_table(TABLE_HEADER, table))
                if teacher == "non-expert" and group == "held out":
                    parts += [
                        "",
                        "Their teaching beside what the papers report of it (held-out seeds; the "
                        "inputs a minute are what the attention (IRL) and the forcing share "
                        "(SPARC) were calibrated to, on the choice seeds):",
                        "",
                        _md_table(PROCESS_HEADER, process_table(rows, q, study)),
                    ]
    parts += ["", WORKLOAD_NOTE, "", "## Every cell (all seeds)", ""]
    cells = []
    for q in qs:
        for teacher in study.teachers:
            for method in study.methods:
                rs = [r for r in rows if r["teacher"] == teacher and r["method"] == method
                      and r["initial_q"] == q]  # fmt: skip
                if not rs:
                    continue
                ends = Counter(r["test_outcome"] for r in rs)
                cells.append([
                    f"{q:g}", teacher, method, str(len(rs)),
                    *(_fmt(_median(r[c] for r in rs)) for c, _, _ in MEASURES),
                    f"{sum(r['performance'] == 6 for r in rs)}/{len(rs)}",
                    " / ".join(str(ends.get(k, 0)) for k in TEST_ENDS),
                    _fmt(_median(r["late_inputs"] for r in rs)),
                ])  # fmt: skip
    parts.append(
        _md_table(
            ["initial Q", "teacher", "method", "n", "performance", "time (min)", "failures",
             "inputs", "taught to 6", "test: success / failure / stopped / step limit",
             "late inputs"],
            cells,
        )
    )  # fmt: skip
    if plotted:
        parts += ["", "![the four measures per session](report.png)"]
    return "\n".join(parts) + "\n"


def write_plot(path: Path, rows: Sequence[dict[str, Any]]) -> bool:
    """Every session as a point, medians as bars, like seed 001's Figure 2 (one row of panels per
    initial Q); False without matplotlib (the ``plots`` extra)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    teachers = list(dict.fromkeys(r["teacher"] for r in rows))
    qs = list(dict.fromkeys(r["initial_q"] for r in rows))
    fig, axes = plt.subplots(
        len(qs), len(MEASURES), figsize=(3.2 * len(MEASURES), 3.2 * len(qs)), squeeze=False
    )
    rng = np.random.default_rng(0)
    groups = [(t, m) for t in teachers for m in ("irl", "sparc")]
    for row_axes, q in zip(axes, qs, strict=True):
        for ax, (col, label, _) in zip(row_axes, MEASURES, strict=True):
            for k, (t, m) in enumerate(groups):
                vals = [float(r[col]) for r in rows if r["teacher"] == t and r["method"] == m
                        and r["initial_q"] == q and r[col] is not None]  # fmt: skip
                if not vals:
                    continue
                xs = k + rng.uniform(-0.15, 0.15, len(vals))
                ax.scatter(xs, vals, s=8, alpha=0.5,
                           color="#adb5bd" if m == "irl" else "#ffa94d", zorder=2)  # fmt: skip
                med = statistics.median(vals)
                ax.plot([k - 0.3, k + 0.3], [med, med], color="black", lw=2.5, zorder=3)
            ax.set_xticks(range(len(groups)))
            ax.set_xticklabels([f"{m.upper()}\n{t}" for t, m in groups], fontsize=8)
            ax.set_title(f"{label}, initial Q {q:g}", fontsize=9)
            ax.set_ylabel(label.split(" (")[0], fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True
