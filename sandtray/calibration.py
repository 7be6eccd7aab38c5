"""Calibrating the scripted children on the real study's passive condition.

The real children who played with a *passive* robot (25 children, 4 rounds each; figures from the
study's public per-child data, see ``REAL_PASSIVE``) are the only ones whose behaviour owes nothing to
the robot, so they are what the child model is fitted to. The supervised and autonomous conditions are
then predictions of the calibrated model, never fitted.

The fit: a population (:mod:`scenarios.population`) whose varying parameters are logit-normal, each
with a fitted location and, for some, a fitted spread. An evaluation simulates ``children`` passive
sessions of the shipped ``default`` scenario, one per fixed seed, so the same population is always the
same set of children (common random numbers): the objective is a deterministic function of the
numbers, CMA-ES (the ``cmaes`` package) minimises it, and the fit is reproduced exactly from its seed.
The objective is the mean squared standardised error of the simulated figures against the real ones;
each mean is scaled by its standard error over 25 children, each spread by the standard error of a
standard deviation, the counts without a published spread by 10% of their value.

A fit is checked on children it never saw (``check_children`` other seeds): the shipped file records
both, so an overfitted population shows itself.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from typing import Any

from sandtray.metrics import normalised_gain
from scenarios.catalog import load_scenario
from scenarios.population import ParamDistribution, Population
from scenarios.schema import Scenario

#: The real passive condition: mean and sd over the 25 children, per round (STUDY-FACTS.md).
REAL_CHILDREN = 25
REAL_PASSIVE: dict[str, Any] = {
    "unique_eatings": [(7.68, 2.98), (8.44, 2.89), (10.04, 3.24), (9.80, 2.91)],
    "duration_min": [(1.60, 0.49), (1.68, 0.53), (1.66, 0.59), (1.69, 0.62)],
    "failed_interactions": 23.5,
    "eatings": 18.5,
    "normalised_gain": (0.12, 0.14),
}


@dataclass(frozen=True)
class Fitted:
    """A parameter the fit moves: its range, and whether its spread over children is fitted too."""

    name: str
    low: float
    high: float
    spread: bool


#: What the fit moves. Every other number is the base profile's.
FITTED: tuple[Fitted, ...] = (
    Fitted("knowledge_prior", 0.0, 1.0, True),
    Fitted("misconception", 0.0, 0.5, False),
    Fitted("act_rate_per_s", 0.05, 2.0, True),
    Fitted("guess_rate", 0.0, 1.0, False),
    Fitted("impulsivity", 0.0, 1.0, False),
    Fitted("hunger_focus", 0.0, 4.0, False),
    Fitted("learn_from_feed", 0.0, 1.0, True),
)
#: Where the search starts: a guess from the real figures, not a fit. Real children made about 42
#: contacts in a 1.6-minute round (0.4 a second), most of them wrong (23.5 failed, 18.5 eatings), so
#: they act fast and impulsively; their rounds end by predation, so they do not favour hungry animals
#: much; and they learn little (12% of what they did not know).
START = {
    "knowledge_prior": 0.4,
    "misconception": 0.1,
    "act_rate_per_s": 0.6,
    "guess_rate": 0.8,
    "impulsivity": 0.3,
    "hunger_focus": 0.5,
    "learn_from_feed": 0.08,
}
BASE_PROFILE = "typical"
BASE_SCENARIO = "default"
#: Seeds of the fit's children and of the check's: disjoint for every fit seed.
FIT_SEED_BASE = 1_000_000
CHECK_SEED_BASE = 2_000_000
MU_BOUND = 5.0
SIGMA_BOUND = 2.5


def _logit(p: float) -> float:
    p = min(max(p, 1e-3), 1 - 1e-3)
    return math.log(p / (1 - p))


def fit_seeds(seed: int, n: int) -> list[int]:
    return [FIT_SEED_BASE + 1000 * seed + k for k in range(n)]


def check_seeds(seed: int, n: int) -> list[int]:
    return [CHECK_SEED_BASE + 1000 * seed + k for k in range(n)]


# ================================================================================ the population
def initial_vector() -> list[float]:
    """The start of the search: :data:`START`, with a modest spread."""
    x: list[float] = []
    for f in FITTED:
        x.append(_logit((START[f.name] - f.low) / (f.high - f.low)))
        if f.spread:
            x.append(0.5)
    return x


def bounds() -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for f in FITTED:
        out.append((-MU_BOUND, MU_BOUND))
        if f.spread:
            out.append((0.0, SIGMA_BOUND))
    return out


def population_of(
    x: Sequence[float], *, description: str = "", fit: dict[str, Any] | None = None
) -> Population:
    """The population a search vector stands for (and its parameters' means and sds)."""
    params: dict[str, ParamDistribution] = {}
    it = iter(x)
    for f in FITTED:
        mu = float(next(it))
        sigma = float(next(it)) if f.spread else 0.0
        dist = ParamDistribution(low=f.low, high=f.high, mu=mu, sigma=sigma)
        mean, sd = _moments(dist)
        params[f.name] = dist.model_copy(update={"mean": round(mean, 4), "sd": round(sd, 4)})
    return Population(description=description, base=BASE_PROFILE, params=params, fit=fit or {})


def _moments(dist: ParamDistribution) -> tuple[float, float]:
    """Mean and sd of a logit-normal by Gauss-Hermite quadrature (deterministic)."""
    import numpy as np

    z, w = np.polynomial.hermite_e.hermegauss(40)
    w = w / w.sum()
    v = np.array([dist.value(float(zi)) for zi in z])
    mean = float((w * v).sum())
    return mean, float(math.sqrt(max((w * (v - mean) ** 2).sum(), 0.0)))


# ================================================================================ simulating
def passive_scenario(population: Population, seed: int) -> Scenario:
    """The passive session of child ``seed`` of the population: the shipped default scenario, with the
    child's drawn numbers as overrides of the base profile (what ``profile = NAME`` would give)."""
    scenario, _ = load_scenario(BASE_SCENARIO)
    data = scenario.model_dump()
    data["seed"] = seed
    data["condition"] = "passive"
    data["child"]["profile"] = population.base
    data["child"]["overrides"] = population.values(seed)
    return Scenario.model_validate(data)


def child_record(population_json: str, seed: int) -> dict[str, Any]:
    """One simulated passive child: per round (unique eatings, minutes, failures, eatings) and tests."""
    from sandtray.build import build_session
    from sandtray.metrics import summarise

    population = Population.model_validate_json(population_json)
    session = build_session(passive_scenario(population, seed))
    session.run()
    s = summarise(session.log.events)
    return {
        "rounds": [
            {
                "unique_eatings": r["unique_eatings"],
                "duration_min": r["duration_s"] / 60.0,
                "failed_interactions": r["failed_interactions"],
                "eatings": r["eatings"],
            }
            for r in s["rounds"]
        ],
        "pre": s.get("knowledge_pre"),
        "post": s.get("knowledge_post"),
    }


def _mean_sd(values: Sequence[float]) -> tuple[float, float]:
    return statistics.fmean(values), statistics.stdev(values) if len(values) > 1 else 0.0


def figures(records: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The simulated children's figures, in the shape of :data:`REAL_PASSIVE`."""
    n_rounds = len(REAL_PASSIVE["unique_eatings"])
    out: dict[str, Any] = {}
    for key in ("unique_eatings", "duration_min"):
        out[key] = [
            _mean_sd([r["rounds"][i][key] for r in records if len(r["rounds"]) > i])
            for i in range(n_rounds)
        ]
    for key in ("failed_interactions", "eatings"):
        out[key] = statistics.fmean(rnd[key] for r in records for rnd in r["rounds"])
    gains = [g for r in records if (g := normalised_gain(r["pre"], r["post"])) is not None]
    out["normalised_gain"] = _mean_sd(gains)
    return out


def z_scores(sim: dict[str, Any]) -> dict[str, float]:
    """Each simulated figure's distance from the real one, in units of the real figure's uncertainty."""
    n = REAL_CHILDREN
    se_sd = 1.0 / math.sqrt(2 * (n - 1))
    z: dict[str, float] = {}
    for key in ("unique_eatings", "duration_min"):
        for i, ((m, s), (sm, ss)) in enumerate(zip(REAL_PASSIVE[key], sim[key], strict=True), 1):
            z[f"{key}_r{i}_mean"] = (sm - m) / (s / math.sqrt(n))
            z[f"{key}_r{i}_sd"] = (ss - s) / (s * se_sd)
    for key in ("failed_interactions", "eatings"):
        z[key] = (sim[key] - REAL_PASSIVE[key]) / (0.1 * REAL_PASSIVE[key])
    (m, s), (sm, ss) = REAL_PASSIVE["normalised_gain"], sim["normalised_gain"]
    z["normalised_gain_mean"] = (sm - m) / (s / math.sqrt(n))
    z["normalised_gain_sd"] = (ss - s) / (s * se_sd)
    return z


def loss(sim: dict[str, Any]) -> float:
    zs = z_scores(sim)
    return statistics.fmean(v * v for v in zs.values())


# ================================================================================ the search
Mapper = Callable[[Callable[..., Any], Sequence[Any], Sequence[Any]], list[Any]]


def evaluate(population: Population, seeds: Sequence[int], mapper: Mapper) -> dict[str, Any]:
    js = population.model_dump_json()
    records = mapper(child_record, [js] * len(seeds), list(seeds))
    return figures(records)


def _rounded(sim: dict[str, Any]) -> dict[str, Any]:
    def r(v: Any) -> Any:
        if isinstance(v, float):
            return round(v, 4)
        if isinstance(v, (list, tuple)):
            return [r(x) for x in v]
        return v

    return {k: r(v) for k, v in sim.items()}


def optimiser_version() -> str:
    try:
        return f"cmaes {version('cmaes')}"
    except PackageNotFoundError:
        return "cmaes (unknown version)"


def calibrate(
    *,
    seed: int,
    children: int,
    generations: int,
    population_size: int,
    check_children: int,
    workers: int,
    on_generation: Callable[[int, float], None] | None = None,
) -> Population:
    """Fit the population; the result records the fit's settings and figures (see the module)."""
    try:
        import numpy as np
        from cmaes import CMA
    except ImportError:
        raise RuntimeError(
            'the calibration needs the cmaes package: pip install -e ".[calibrate]"'
        ) from None
    seeds = fit_seeds(seed, children)
    with ProcessPoolExecutor(workers) as pool:

        def mapper(fn: Callable[..., Any], *args: Sequence[Any]) -> list[Any]:
            return list(pool.map(fn, *args, chunksize=max(1, len(args[0]) // workers)))

        opt = CMA(
            mean=np.array(initial_vector()),
            sigma=0.6,
            bounds=np.array(bounds()),
            seed=seed,
            population_size=population_size,
        )
        best_x, best_loss = list(initial_vector()), math.inf
        for g in range(generations):
            batch = []
            for _ in range(opt.population_size):
                x = opt.ask()
                value = loss(evaluate(population_of(x.tolist()), seeds, mapper))
                batch.append((x, value))
                if value < best_loss:
                    best_x, best_loss = x.tolist(), value
            opt.tell(batch)
            if on_generation is not None:
                on_generation(g + 1, best_loss)
        best = population_of(best_x)
        fit_figures = evaluate(best, seeds, mapper)
        check_figures = evaluate(best, check_seeds(seed, check_children), mapper)
    fit = {
        "seed": seed,
        "optimiser": optimiser_version(),
        "objective": "mean squared standardised error against the real passive children",
        "children": children,
        "generations": generations,
        "population_size": opt.population_size,
        "check_children": check_children,
        "scenario": BASE_SCENARIO,
        "loss": round(best_loss, 4),
        "check_loss": round(loss(check_figures), 4),
        "real": _rounded(REAL_PASSIVE),
        "simulated": _rounded(fit_figures),
        "checked": _rounded(check_figures),
    }
    description = (
        "Children like the 2019 study's passive condition: per-child numbers drawn from "
        "distributions fitted by sandtray calibrate"
    )
    return population_of(best_x, description=description, fit=fit)


def fit_rows(fit: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """The fit's figures as text rows, (figure, real, fit children, held-out children): one table
    for the terminal (``sandtray calibrate``) and the study report."""

    def ms(v: object) -> str:
        if isinstance(v, (list, tuple)):
            return f"{v[0]:.2f} ({v[1]:.2f})"
        return f"{float(v):.2f}"  # type: ignore[arg-type]

    out = []
    real, sim, chk = fit["real"], fit["simulated"], fit["checked"]
    for key in ("unique_eatings", "duration_min"):
        for i in range(len(real[key])):
            out.append((f"{key} r{i + 1}", ms(real[key][i]), ms(sim[key][i]), ms(chk[key][i])))
    for key in ("failed_interactions", "eatings", "normalised_gain"):
        out.append((key, ms(real[key]), ms(sim[key]), ms(chk[key])))
    return out
