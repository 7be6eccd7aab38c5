"""``sandtray study``: the real study's design, simulated: per child, a supervised session teaches a
memory, then the same kind of child meets the robot acting alone on that memory, and a passive
robot. Sessions run in parallel on every core; every session keeps its own log."""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from sandtray.cli import CliError, console
from sandtray.eventlog import EventLog
from sandtray.metrics import summarise
from scenarios.catalog import DEFAULT_SCENARIO, load_scenario

CONDITIONS = ("supervised", "autonomous", "passive")
#: Seeds of the test sessions are offset, so the child met alone is not the one that taught.
TEST_SEED_OFFSET = 10_000


def _seeds(text: str) -> list[int]:
    seeds: list[int] = []
    try:
        for part in text.split(","):
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                seeds += range(lo, hi + 1)
            else:
                seeds.append(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"seeds are like 1-10 or 1,4,9; got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"seeds must be non-negative; got {text!r}")
    return seeds


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "study",
        help="simulate a whole study: supervised, then autonomous and passive, per seed",
        description=__doc__,
    )
    p.add_argument("--scenario", default=DEFAULT_SCENARIO, help="a shipped name or a .toml path")
    p.add_argument("--seeds", type=_seeds, default=_seeds("1-10"), help="e.g. 1-25 or 1,2,7")
    p.add_argument("--rounds", type=int, help="override the number of rounds per session")
    p.add_argument(
        "--out", type=Path, required=True, help="the study's folder (must be new or empty)"
    )
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes")
    p.set_defaults(func=run)


def _session(
    scenario_ref: str, seed: int, condition: str, rounds: int | None, folder: str
) -> dict[str, Any]:
    """One session in a worker process; returns its summary."""
    from sandtray.cli.wiring import build_session, with_overrides

    scenario, path = load_scenario(scenario_ref)
    test_seed = seed if condition == "supervised" else seed + TEST_SEED_OFFSET
    scenario = with_overrides(scenario, seed=test_seed, condition=condition, rounds=rounds)
    out = Path(folder) / f"seed-{seed}" / condition
    out.mkdir(parents=True, exist_ok=True)
    memory = Path(folder) / f"seed-{seed}" / "memory.npz"
    log = EventLog(out / "events.jsonl")
    try:
        session = build_session(
            scenario,
            scenario_file=path,
            log=log,
            memory=memory if condition == "autonomous" else None,
        )
        session.run()
    finally:
        log.close()
    summary = summarise(log.events)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if condition == "supervised":
        session.learner.save(memory)
    return {"seed": seed, "condition": condition, "summary": summary}


def run(args: argparse.Namespace) -> int:
    load_scenario(args.scenario)  # fail before anything is written
    if args.rounds is not None and args.rounds < 1:
        raise CliError(f"option --rounds: must be at least 1 (got {args.rounds})")
    if args.workers < 1:
        raise CliError(f"option --workers: must be at least 1 (got {args.workers})")
    out: Path = args.out
    if out.exists() and any(out.iterdir()):
        raise CliError(f"--out {out}: not empty; a study gets a folder of its own")
    out.mkdir(parents=True, exist_ok=True)
    results: list[dict[str, Any]] = []
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns, console=console) as progress, ProcessPoolExecutor(args.workers) as pool:
        task = progress.add_task("sessions", total=3 * len(args.seeds))

        def submit(seed: int, condition: str) -> Future[dict[str, Any]]:
            return pool.submit(_session, args.scenario, seed, condition, args.rounds, str(out))

        teaching = {submit(seed, "supervised"): seed for seed in args.seeds}
        tests = [submit(seed, "passive") for seed in args.seeds]
        for done in as_completed(teaching):
            results.append(done.result())
            progress.advance(task)
            tests.append(submit(teaching[done], "autonomous"))
        for done in as_completed(tests):
            results.append(done.result())
            progress.advance(task)
    results.sort(key=lambda r: (r["seed"], CONDITIONS.index(r["condition"])))
    _write_results(out, results)
    _print_study(results)
    plotted = _plot(out, _aggregate(results))
    console.print(
        f"Study written to {out} (results.csv, study.json{', study.png' if plotted else ''}, "
        "one folder per seed)"
    )
    return 0


def _plot(out: Path, agg: dict[str, Any]) -> bool:
    """study.png, if matplotlib is installed (``pip install -e ".[plots]"``)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        console.print('No plot: matplotlib is not installed (pip install -e ".[plots]")')
        return False
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    sup = agg["supervised"]["rounds"]
    x = range(1, len(sup) + 1)
    axes[0].plot(x, [r["acceptance_ratio"] for r in sup], marker="o", label="acceptance ratio")
    axes[0].plot(x, [r["autonomy"] for r in sup], marker="s", label="autonomy")
    axes[0].set(title="supervised: the robot's proposals", xlabel="round", ylim=(0, 1))
    axes[0].legend()
    axes[1].plot(x, [r["teacher_selected"] for r in sup], marker="o", label="actions chosen")
    axes[1].plot(
        x, [r["interventions_per_min"] for r in sup], marker="s", label="interventions / min"
    )
    axes[1].set(title="supervised: the supervisor's load", xlabel="round")
    axes[1].legend()
    for condition in CONDITIONS:
        rounds = agg[condition]["rounds"]
        axes[2].plot(
            range(1, len(rounds) + 1),
            [r["unique_eatings"] for r in rounds],
            marker="o",
            label=condition,
        )
    axes[2].set(title="unique eatings", xlabel="round")
    axes[2].legend()
    for ax in axes:
        ax.set_xticks(list(x))
    fig.tight_layout()
    fig.savefig(out / "study.png", dpi=110)
    plt.close(fig)
    return True


def _write_results(out: Path, results: list[dict[str, Any]]) -> None:
    with (out / "results.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        fields = [k for k in results[0]["summary"]["rounds"][0] if k != "round"]
        writer.writerow(["seed", "condition", "round", *fields, "knowledge_pre", "knowledge_post"])
        for r in results:
            s = r["summary"]
            for rnd in s["rounds"]:
                row = [r["seed"], r["condition"], rnd["round"], *[rnd[k] for k in fields]]
                writer.writerow([*row, s.get("knowledge_pre"), s.get("knowledge_post")])
    (out / "study.json").write_text(json.dumps(_aggregate(results), indent=2) + "\n")


def _mean(values: list[float | None]) -> float | None:
    present = [v for v in values if v is not None]
    return statistics.fmean(present) if present else None


def _aggregate(results: list[dict[str, Any]]) -> dict[str, Any]:
    agg: dict[str, Any] = {}
    for condition in CONDITIONS:
        summaries = [r["summary"] for r in results if r["condition"] == condition]
        n_rounds = max(len(s["rounds"]) for s in summaries)
        per_round = []
        for i in range(n_rounds):
            rounds = [s["rounds"][i] for s in summaries if len(s["rounds"]) > i]
            per_round.append({k: _mean([r[k] for r in rounds]) for k in rounds[0] if k != "round"})
        gains = [s["knowledge_post"] - s["knowledge_pre"] for s in summaries]
        agg[condition] = {
            "sessions": len(summaries),
            "rounds": per_round,
            "knowledge_gain": _mean(gains),
        }
    return agg


def _print_study(results: list[dict[str, Any]]) -> None:
    agg = _aggregate(results)
    table = Table(title=f"study: {len(results) // 3} seeds, means per round")
    for col in (
        "condition",
        "round",
        "acc. ratio",
        "teacher",
        "interv./min",
        "uniq. eat",
        "points",
    ):
        table.add_column(col, justify="right")
    for condition in CONDITIONS:
        for i, r in enumerate(agg[condition]["rounds"], 1):
            table.add_row(
                condition if i == 1 else "",
                str(i),
                *[
                    "-" if r[k] is None else format(r[k], spec)
                    for k, spec in (
                        ("acceptance_ratio", ".2f"),
                        ("teacher_selected", ".1f"),
                        ("interventions_per_min", ".1f"),
                        ("unique_eatings", ".1f"),
                        ("points", ".0f"),
                    )
                ],
            )
    console.print(table)
    gains = ", ".join(f"{c} {agg[c]['knowledge_gain']:+.2f}" for c in CONDITIONS)
    console.print(f"knowledge gain (post - pre): {gains}")
