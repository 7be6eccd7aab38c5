"""Crafted scenario files: each is refused with one line per problem that names the file and the
field, before anything runs, and nothing is written to ``--out``. Generated files (hypothesis) never
get past the loader with anything but a :class:`ScenarioError` or a valid scenario."""

from __future__ import annotations

import codecs
import tomllib
from pathlib import Path

import hypothesis.strategies as st
import pytest
from hypothesis import HealthCheck, given, settings

from sandtray.cli import main
from scenarios.catalog import ScenarioError, load_scenario

NAME = 'name = "x"\n'

CASES: dict[str, tuple[bytes, tuple[str, ...]]] = {
    "binary": (bytes(range(256)) * 4, ("not UTF-8 text",)),
    "utf-16": (codecs.BOM_UTF16_LE + NAME.encode("utf-16-le"), ("not UTF-8 text",)),
    "deeply nested": (
        (NAME + "z = " + "[" * 50_000 + "]" * 50_000 + "\n").encode(),
        ("nested too deeply",),
    ),
    "huge": (NAME.encode() + b"# " + b"x" * 2_000_000 + b"\n", ("larger than",)),
    "seed = true": (NAME.encode() + b"seed = true\n", ("seed: Input should be a valid integer",)),
    'tick_s = "0.5"': (
        NAME.encode() + b'tick_s = "0.5"\n',
        ("tick_s: Input should be a valid number",),
    ),
    "count = 1.0": (
        NAME.encode() + b"[rounds]\ncount = 1.0\n",
        ("rounds.count: Input should be a valid integer",),
    ),
    'adapt_threshold = "yes"': (
        NAME.encode() + b'[learner]\nadapt_threshold = "yes"\n',
        ("learner.adapt_threshold: Input should be a valid boolean",),
    ),
    "inf": (
        NAME.encode() + b"[rounds]\nmax_duration_s = inf\n",
        ("max_duration_s: Input should be a finite number",),
    ),
    "nan": (
        NAME.encode() + b"[game.rules]\neat_gain = nan\n",
        ("eat_gain: Input should be a finite number",),
    ),
    "nan override": (
        NAME.encode() + b"[child.overrides]\nknowledge_prior = nan\n",
        ("child.overrides.knowledge_prior: must be a finite number",),
    ),
    "tick_s = 1e-6": (
        NAME.encode() + b"tick_s = 1e-6\n",
        ("tick_s: Input should be greater than or equal to 0.01",),
    ),
    "endless session": (
        NAME.encode()
        + b"[game.rules]\ndecay_per_s = 0.0\n[rounds]\ncount = 100\nmax_duration_s = 3600\n",
        ("a session lasts at most 24 h",),
    ),
    "no round limit": (
        NAME.encode() + b"[rounds]\nmax_duration_s = 1e9\n",
        ("rounds.max_duration_s: Input should be less than or equal to 3600",),
    ),
    "huge rate": (
        NAME.encode() + b"[child.overrides]\nact_rate_per_s = 1e300\n",
        ("child.overrides.act_rate_per_s: Input should be less than or equal to 10000",),
    ),
    "name with ':'": (
        NAME.encode()
        + b'[[game.custom_items]]\nname = "eagle:mouse"\nkind = "animal"\nhome = [0.5, 0.3]\n',
        ("game.custom_items.0.name:", "':' separates the items of an action key", "'eagle:mouse'"),
    ),
    "empty name": (
        NAME.encode() + b'[[game.custom_items]]\nname = ""\nkind = "plant"\nhome = [0.5, 0.3]\n',
        ("game.custom_items.0.name:", "(got '')"),
    ),
    "reserved name": (
        NAME.encode()
        + b'[[game.custom_items]]\nname = "gaze"\nkind = "animal"\nhome = [0.5, 0.3]\n',
        ("'gaze' is reserved",),
    ),
    "name in eats": (
        NAME.encode() + b'[game]\neats = { "a:b" = ["mouse"] }\n',
        ("game.eats:", "(got 'a:b')"),
    ),
    "scenario name with a path": (
        b'name = "../../escape"\n',
        ("name: String should match pattern",),
    ),
    "home not a pair": (
        NAME.encode() + b'[game]\nlayout = { eagle = [0.5, "0.3"] }\n',
        ("game.layout.eagle.1: Input should be a valid number",),
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_crafted_scenario_is_one_line_and_writes_nothing(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data, expected = CASES[case]
    path = tmp_path / "crafted.toml"
    path.write_bytes(data)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and "\n" not in message and len(message) < 400
    for text in expected:
        assert text in message
    out = tmp_path / "out"
    assert main(["simulate", "--scenario", str(path), "--out", str(out), "--quiet"]) == 2
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err and captured.err.count("\n") == 1
    assert not out.exists()


def test_the_logged_settings_of_a_valid_scenario_validate_again(tmp_path: Path) -> None:
    """Strict types must not refuse what the session logged (a resume validates it again)."""
    from scenarios.schema import Scenario

    for name in ("default", "tutorial", "noisy-teacher"):
        scenario, _ = load_scenario(name)
        assert Scenario.model_validate(scenario.model_dump(mode="json")) == scenario


toml_values = st.recursive(
    st.one_of(
        st.booleans(),
        st.integers(min_value=-(2**70), max_value=2**70),
        st.floats(),
        st.text(max_size=12),
    ),
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3)
    ),
    max_leaves=12,
)
KEYS = [
    "seed",
    "tick_s",
    "condition",
    "description",
    "name",
    "game",
    "rounds",
    "child",
    "supervisor",
    "learner",
]
SUBKEYS = ["count", "max_duration_s", "items", "eats", "layout", "custom_items", "rules", "profile",
           "overrides", "speed", "window_s", "threshold", "mode", "decay_per_s", "home", "name", "kind"]  # fmt: skip


def _toml(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return {"inf": "inf", "-inf": "-inf", "nan": "nan"}.get(repr(value), repr(value))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    assert isinstance(value, dict)
    return "{" + ", ".join(f"{_toml(str(k))} = {_toml(v)}" for k, v in value.items()) + "}"


@settings(
    max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    top=st.dictionaries(st.sampled_from(KEYS), toml_values, max_size=4),
    sub=st.dictionaries(st.sampled_from(SUBKEYS), toml_values, max_size=3),
    table=st.sampled_from(["game", "rounds", "child", "supervisor", "learner", "game.rules"]),
    raw=st.binary(max_size=40),
)
def test_generated_files_are_refused_in_lines_or_load(
    tmp_path: Path, top: dict[str, object], sub: dict[str, object], table: str, raw: bytes
) -> None:
    path = tmp_path / "gen.toml"
    lines = [f"{k} = {_toml(v)}" for k, v in top.items() if k not in ("game", "rounds", "child")]
    text = (
        "\n".join(lines) + f"\n[{table}]\n" + "\n".join(f"{k} = {_toml(v)}" for k, v in sub.items())
    )
    for data in (text.encode(), raw + text.encode()):
        path.write_bytes(data)
        try:
            scenario, _ = load_scenario(path)
        except ScenarioError as e:
            assert all(line.startswith(f"{path}: ") for line in str(e).splitlines())
            continue
        # what loads is bounded and finite
        assert scenario.tick_s >= 0.01 and scenario.rounds.max_duration_s <= 3600
        tomllib.loads(text)
