"""Child populations: per-child numbers from fitted distributions, selectable like a profile, and the
shipped study-2019 population's fit reproduced from its record."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from sandtray import calibration as cal
from sandtray.build import with_overrides
from sandtray.cli import main
from scenarios.catalog import ScenarioError, child_params, load_population, load_scenario


def test_a_population_draws_one_child_per_seed_within_its_ranges() -> None:
    pop = load_population("study-2019")
    assert pop.values(7) == pop.values(7)
    assert pop.values(7) != pop.values(8)
    for seed in range(50):
        for name, v in pop.values(seed).items():
            dist = pop.params[name]
            assert dist.low <= v <= dist.high
    spread = [pop.values(s)["knowledge_prior"] for s in range(200)]
    assert max(spread) - min(spread) > 0.1  # children differ, not one average child


def test_a_scenario_selects_the_population_like_a_profile() -> None:
    scenario, _ = load_scenario("default")
    data = scenario.model_dump()
    data["child"]["profile"] = "study-2019"
    from scenarios.schema import Scenario

    one = Scenario.model_validate(data)
    pop = load_population("study-2019")
    for seed in (3, 4):
        params = child_params(with_overrides(one, seed=seed))
        for name, v in pop.values(seed).items():
            assert getattr(params, name) == v
    # overrides still apply on top of the drawn child
    data["child"]["overrides"] = {"guess_rate": 0.01}
    assert child_params(Scenario.model_validate(data)).guess_rate == 0.01


def test_the_shipped_fit_is_what_its_children_do() -> None:
    """The figures recorded in study-2019.toml are reproduced by simulating the fit's own children."""
    pop = load_population("study-2019")
    fit = pop.fit
    seeds = cal.fit_seeds(fit["seed"], fit["children"])
    sim = cal.evaluate(pop, seeds, lambda fn, *args: list(map(fn, *args)))
    assert cal._rounded(sim) == fit["simulated"]
    assert round(cal.loss(sim), 4) == fit["loss"]


def test_calibrate_is_reproducible_from_its_seed(tmp_path: Path) -> None:
    argv = ["calibrate", "--seed", "3", "--children", "2", "--generations", "1"]
    argv += ["--population-size", "4", "--check-children", "2", "--workers", "2"]
    assert main([*argv, "--out", str(tmp_path / "a.toml")]) == 0
    assert main([*argv, "--out", str(tmp_path / "b.toml")]) == 0
    a = (tmp_path / "a.toml").read_text()
    assert a == (tmp_path / "b.toml").read_text()
    pop = load_population(tmp_path / "a.toml")
    assert pop.fit["seed"] == 3 and not math.isnan(pop.fit["loss"])


def test_normalised_gain_is_the_share_of_missing_knowledge_recovered() -> None:
    assert cal.normalised_gain(0.4, 0.52) == pytest.approx(0.2)
    assert cal.normalised_gain(1.0, 1.0) is None


def test_a_bad_population_file_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "pop.toml"
    path.write_text('base = "typical"\n[params.knowledge_prir]\nlow = 0.0\nhigh = 1.0\n')
    with pytest.raises(ScenarioError) as e:
        load_population(path)
    assert "unknown parameter(s) ['knowledge_prir']; allowed: knowledge_prior" in str(e.value)
    assert "\n" not in str(e.value)
    with pytest.raises(ScenarioError, match="unknown child population 'nobody'"):
        load_population("nobody")
