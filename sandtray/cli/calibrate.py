"""``sandtray calibrate``: fit the scripted children to the real passive children (see
:mod:`sandtray.calibration`) and write the population file. The same ``--seed`` and budget give the same
file, number for number."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from rich.table import Table

from sandtray import calibration as cal
from sandtray.atomic import write_atomic
from sandtray.cli import DOC_FORMAT, CliError, console, help_text
from scenarios.population import POPULATIONS_DIR
from scenarios.tomlout import dumps


def default_out() -> Path:
    """Where the population goes by default: the shipped file in a source checkout (next to the
    project's pyproject.toml), else ``study-2019.toml`` in the current folder (an installed
    package's folder is not a place to write into; a scenario takes the file by its path)."""
    if (POPULATIONS_DIR.parents[1] / "pyproject.toml").is_file():
        return POPULATIONS_DIR / "study-2019.toml"
    return Path("study-2019.toml")


DEFAULT_OUT = default_out()


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit the child population to the real passive children (writes study-2019.toml)",
        description=help_text(__doc__),
        formatter_class=DOC_FORMAT,
    )
    p.add_argument("--seed", type=int, default=1, help="the fit's seed (default 1)")
    p.add_argument("--children", type=_positive, default=16, help="children per evaluation")
    p.add_argument("--generations", type=_positive, default=10, help="CMA-ES generations")
    p.add_argument(
        "--population-size", type=_positive, default=8, help="CMA-ES candidates per generation"
    )
    p.add_argument(
        "--check-children", type=_positive, default=60, help="held-out children for the check"
    )
    p.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"the population file (default {DEFAULT_OUT})"
    )
    p.add_argument("--workers", type=_positive, default=os.cpu_count() or 1)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.seed < 0:
        raise CliError(f"option --seed: must be non-negative (got {args.seed})")
    if args.out.exists() and not args.out.is_file():
        raise CliError(f"--out {args.out}: exists and is not a file")
    folder = args.out.parent
    if folder.exists() and not os.access(folder, os.W_OK | os.X_OK):  # before the long fit
        raise CliError(f"--out {args.out}: cannot write to the folder {folder}")

    def progress(generation: int, best: float) -> None:
        console.print(f"generation {generation}/{args.generations}: best loss {best:.3f}")

    try:
        population = cal.calibrate(
            seed=args.seed,
            children=args.children,
            generations=args.generations,
            population_size=args.population_size,
            check_children=args.check_children,
            workers=args.workers,
            on_generation=progress,
        )
    except RuntimeError as e:
        raise CliError(str(e)) from None
    header = (
        "A child population fitted to the 2019 study's passive children.\n"
        f"Written by: sandtray calibrate --seed {args.seed} --children {args.children} "
        f"--generations {args.generations} --population-size {args.population_size} "
        f"--check-children {args.check_children}"
    )
    text = dumps(population.model_dump(exclude_none=True), header=header)
    try:  # whole or not at all: a failed write leaves the old population file as it was
        args.out.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(args.out, text)
    except OSError as e:
        raise CliError(
            f"--out {args.out}: cannot write the population ({e.strerror or e}); the file is as "
            "it was"
        ) from None
    print_fit(population.fit)
    console.print(f"Population written to {args.out}")
    return 0


def print_fit(fit: dict) -> None:
    table = Table(title=f"fit (loss {fit['loss']:.3f}; held-out children {fit['check_loss']:.3f})")
    for col in ("figure", "real", "fit children", "held-out children"):
        table.add_column(col, justify="right")
    for name, real, sim, chk in cal.fit_rows(fit):
        table.add_row(name, real, sim, chk)
    console.print(table)
