"""Simulated teachers behave as documented, and the comparison runs end to end from the CLI."""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from kitchen.compare import KitchenStudy, load_study, parse_seeds, rank_sum
from kitchen.metrics import summarise
from kitchen.session import KitchenConfig, KitchenSession, KitchenView, Reward, Tap, WindowView
from kitchen.teachers import PROFILES, SimulatedTeacher, teacher
from kitchen.world import INITIAL_STATE, transition
from sandtray.cli import main

ROOT = Path(__file__).resolve().parents[2]


def run(method: str, who: str, seed: int, **config: float) -> dict:
    s = KitchenSession(teacher(who, seed), config=KitchenConfig(method=method, **config), seed=seed,  # type: ignore[arg-type]
                       teacher_name=who)  # fmt: skip
    s.run()
    return summarise(s.log.events)


def test_the_expert_teaches_sparc_without_a_failure_and_stops_after_one_cake() -> None:
    for seed in (1, 2, 3):
        r = run("sparc", "expert", seed)
        assert r["failures"] == 0 and r["successes"] == 1 and r["teaching_end"] == "ready"
        assert r["performance"] == 6 and r["inputs"] == r["commands"] > 0
        assert r["teaching_time_min"] < 2.0


def test_the_expert_teaches_irl_with_rewards_and_guidance() -> None:
    r = run("irl", "expert", 1)
    assert r["teaching_end"] == "ready" and r["rewards"] > 0 and r["guidance"] > 0
    assert r["commands"] == 0


def test_expert_reaction_times_match_the_documented_study_figures() -> None:
    t = teacher("expert", 0)
    rts = np.array([t._reaction() for _ in range(4000)])
    assert np.median(rts) == pytest.approx(1.11, abs=0.03)
    assert np.percentile(rts, 90) == pytest.approx(1.54, abs=0.06)
    assert np.percentile(rts, 10) == pytest.approx(0.80, abs=0.05)


def _window_after(action: str, method: str = "irl") -> KitchenView:
    after = transition(INITIAL_STATE, action)
    w = WindowView(7, 0.0, 2.0, None, (), action)
    return KitchenView(0.0, method, "teaching", after, 1, w, (INITIAL_STATE, action, after),  # type: ignore[arg-type]
                       0.0, 0, 0, 0, None)  # fmt: skip


def test_non_experts_reward_inconsistently_at_the_documented_rates() -> None:
    prof = PROFILES["non-expert"]
    t = SimulatedTeacher(prof, np.random.default_rng(5))
    view = _window_after("pick_up:bowl")  # a right action
    rewards = [
        inp.value for _ in range(3000) for _, inp in t._plan(view) if isinstance(inp, Reward)
    ]
    assert len(rewards) / 3000 == pytest.approx(prof.likelihood, abs=0.03)
    assert np.mean(np.array(rewards) > 0) == pytest.approx(prof.consistency, abs=0.03)
    wrong = _window_after("move_right")
    bad = [inp.value for _ in range(2000) for _, inp in t._plan(wrong) if isinstance(inp, Reward)]
    assert np.mean(np.array(bad) < 0) == pytest.approx(prof.consistency, abs=0.04)


def test_non_experts_are_sometimes_too_slow_for_the_window() -> None:
    late = sum(
        run("sparc", "non-expert", seed, time_limit_s=300)["late_inputs"] for seed in (1, 2, 3)
    )
    assert late > 0
    t = teacher("non-expert", 0)
    share = np.mean([t._reaction() > 2.0 for _ in range(4000)])
    assert 0.05 < share < 0.3


def test_a_careful_teacher_waits_for_a_cake_baked_without_commands() -> None:
    careful = dataclasses.replace(PROFILES["expert"], careful_share=1.0)
    t = SimulatedTeacher(careful, np.random.default_rng(0))
    assert t.careful
    t.observe({"type": "episode_start"})
    t.observe({"type": "input", "result": "accepted", "kind": "command"})
    t.observe({"type": "episode_end", "outcome": "success"})
    assert not t.ready
    t.observe({"type": "episode_start"})
    t.observe({"type": "episode_end", "outcome": "success"})
    assert t.ready


def test_sparc_corrections_tap_a_right_target() -> None:
    t = SimulatedTeacher(PROFILES["expert"], np.random.default_rng(1))
    w = WindowView(3, 0.0, 2.0, "move_right", ("table",), None)
    view = KitchenView(0.0, "sparc", "teaching", INITIAL_STATE, 1, w, None, 0.0, 0, 0, 0, None)
    ((at, tap),) = t._plan(view)
    assert isinstance(tap, Tap) and tap.target == "bowl" and tap.window == 3 and 0 < at < 5


def test_bad_profiles_and_teachers_are_named() -> None:
    with pytest.raises(ValueError, match="likelihood must be in"):
        dataclasses.replace(PROFILES["expert"], likelihood=1.5)
    with pytest.raises(ValueError, match="unknown teacher 'novice'; allowed: expert, non-expert"):
        teacher("novice", 1)


def test_rank_sum_and_seed_parsing() -> None:
    z, r = rank_sum([5, 6, 7, 8], [1, 2, 3, 4])
    assert z > 2 and 0 < r < 1
    assert rank_sum([1, 1], [1, 1]) == (0.0, 0.0)
    assert parse_seeds("1-3,9") == [1, 2, 3, 9]
    with pytest.raises(ValueError, match="seeds are like"):
        parse_seeds("a-b")


def test_the_shipped_study_file_is_the_defaults() -> None:
    study = load_study(ROOT / "studies" / "kitchen.toml")
    assert study.profiles() == KitchenStudy().profiles() == PROFILES
    assert study.config("irl") == KitchenConfig(method="irl")


def test_compare_smoke_writes_the_table_report_and_logs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "cmp"
    assert main(["kitchen", "compare", "--seeds", "1-2", "--out", str(out)]) == 0
    rows = list(csv.DictReader((out / "runs.csv").open()))
    assert len(rows) == 8
    assert {(r["method"], r["teacher"]) for r in rows} == {
        (m, t) for m in ("sparc", "irl") for t in ("expert", "non-expert")
    }
    assert len(list((out / "logs").glob("*.jsonl"))) == 8
    report = (out / "report.md").read_text()
    for published in ("16.3 vs 8.97", "248 vs 141", "4.5 (0.67) vs 0.60 (0.03)"):
        assert published in report
    try:
        import matplotlib  # noqa: F401

        assert (out / "report.png").stat().st_size > 5000
    except ImportError:
        pass
    # a second run into the same folder is refused, losing nothing
    assert main(["kitchen", "compare", "--seeds", "1", "--out", str(out)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert len(list(csv.DictReader((out / "runs.csv").open()))) == 8


def test_compare_names_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["kitchen", "compare", "--teachers", "novice", "--out", str(tmp_path / "x")]) == 2
    assert "--teachers: teachers must be some of expert, non-expert" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_the_sensitivity_grid_reruns_the_non_experts_over_griffith_s_values(tmp_path: Path) -> None:
    from kitchen.compare import SENSITIVITY_GRID, SessionOverrides, run_sensitivity

    study = KitchenStudy(seeds="1", session=SessionOverrides(time_limit_min=1.0))
    rows = run_sensitivity(study, tmp_path)
    assert len(rows) == len(SENSITIVITY_GRID) * 2 == 12
    assert {(r["likelihood"], r["consistency"]) for r in rows} == set(SENSITIVITY_GRID)
    assert all(r["teaching_time_min"] <= 1.1 for r in rows)
    text = (tmp_path / "sensitivity.md").read_text()
    assert text.count("\n| 0.5 |") == 3 and text.count("\n| 1 |") == 3
    assert len(list(csv.DictReader((tmp_path / "sensitivity.csv").open()))) == 12
