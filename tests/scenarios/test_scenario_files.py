"""Scenario files: every shipped one loads; every mistake in one is named with what is allowed."""

from __future__ import annotations

from pathlib import Path

import pytest

from scenarios.catalog import (
    ScenarioError,
    build_web,
    describe_shipped,
    load_scenario,
    shipped_profiles,
    shipped_scenarios,
)


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "mine.toml"
    path.write_text(text)
    return path


def test_every_shipped_scenario_and_profile_loads() -> None:
    assert "default" in shipped_scenarios()
    assert {"typical", "confident", "shy", "impulsive", "distractible"} <= set(shipped_profiles())
    rows = describe_shipped()
    assert all(desc for _, _, desc in rows)
    scenario, _ = load_scenario("default")
    assert scenario.name == "default" and len(build_web(scenario).items) == 21


def test_the_tutorial_has_a_smaller_web() -> None:
    scenario, _ = load_scenario("tutorial")
    web = build_web(scenario)
    assert web.animals == ("mouse", "snake", "eagle", "grasshopper")
    assert ("snake", "mouse") in web.links() and ("eagle", "frog") not in web.links()


def test_a_file_anywhere_can_be_used(tmp_path: Path) -> None:
    scenario, path = load_scenario(
        write(tmp_path, 'name = "mine"\nseed = 3\n[child]\nprofile = "shy"\n')
    )
    assert (scenario.name, scenario.seed, scenario.child.profile, path.name) == (
        "mine",
        3,
        "shy",
        "mine.toml",
    )


def test_an_unknown_scenario_name_lists_the_known_ones() -> None:
    with pytest.raises(
        ScenarioError, match=r"unknown scenario 'nope'; shipped scenarios: .*default"
    ):
        load_scenario("nope")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            'name = "x"\ncolour = "red"\n',
            r"mine.toml: colour: unknown key; allowed keys here: name, description, seed",
        ),
        (
            'name = "x"\n[rounds]\ncount = "four"\n',
            r"mine.toml: rounds.count: Input should be a valid integer",
        ),
        (
            'name = "x"\n[rounds]\ncount = 0\n',
            r"mine.toml: rounds.count: Input should be greater than or equal to 1",
        ),
        (
            'name = "x"\ncondition = "chaos"\n',
            r"condition: Input should be 'passive', 'supervised' or 'autonomous'",
        ),
        (
            'name = "x"\n[learner]\nthreshold = 1.5\n',
            r"learner.threshold: Input should be less than or equal to 1",
        ),
        (
            'name = "x"\n[game.rules]\nspeed = 2\n',
            r"game.rules.speed: unknown key; allowed keys here: animal_energy",
        ),
        (
            'name = "x"\n[game]\neats = { eagle = ["unicorn"] }\n',
            r"game: food web: 'eagle' eats unknown species \['unicorn'\]; known: ",
        ),
        (
            'name = "x"\n[game]\nitems = ["eagle", "dragon"]\n',
            r"unknown item\(s\) \['dragon'\]; the study's items: eagle, wolf",
        ),
        (
            'name = "x"\n[child]\nprofile = "sleepy"\n',
            r"child.profile: unknown child profile 'sleepy'; shipped profiles: confident",
        ),
        (
            'name = "x"\n[child.overrides]\nknowledge_prior = 2\n',
            r"child.overrides.knowledge_prior: Input should be less than or equal to 1",
        ),
        ('name = "x"\n[supervisor]\nwindow_s = -1\n', r"supervisor.window_s"),
        ("name = \n", r"mine.toml: not valid TOML"),
        ("seed = 1\n", r"mine.toml: name: Field required"),
    ],
)
def test_a_bad_file_is_named_with_the_field_and_what_is_allowed(
    tmp_path: Path, text: str, expected: str
) -> None:
    with pytest.raises(ScenarioError, match=expected):
        load_scenario(write(tmp_path, text))


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="no such scenario file"):
        load_scenario(tmp_path / "absent.toml")
