"""Sophie's Kitchen as an MDP: every step reachable, every failure state, the rewards, the restart."""

from __future__ import annotations

import pytest

from kitchen.world import (
    ACTIONS,
    FAILURE_REWARD,
    INITIAL_STATE,
    STEP_REWARD,
    SUCCESS_REWARD,
    TARGETS,
    Kitchen,
    action_for,
    available,
    guidance_for,
    optimal_actions,
    plan,
    reachable_states,
    steps_to_success,
    target_of,
    transition,
    undo_of,
)


def run(actions: list[str]) -> tuple[Kitchen, list[float]]:
    env = Kitchen()
    env.reset(seed=0)
    rewards = []
    for a in actions:
        _, r, _, _, _ = env.step(a)
        rewards.append(r)
    return env, rewards


#: One way through the recipe by hand (not the planner's), with the step each prefix reaches.
RECIPE = [
    ("pick_up:bowl", 0), ("move_right", 0), ("drop", 1),
    ("move_left", 1), ("pick_up:eggs", 1), ("move_right", 1), ("use:bowl", 2), ("drop", 2),
    ("move_left", 2), ("pick_up:flour", 2), ("move_right", 2), ("use:bowl", 3), ("drop", 3),
    ("move_left", 3), ("pick_up:spoon", 3), ("move_right", 3), ("use:bowl", 4), ("drop", 4),
    ("move_left", 4), ("pick_up:tray", 4), ("move_right", 4), ("drop", 4),
    ("pick_up:bowl", 4), ("use:tray", 5), ("drop", 5),
    ("pick_up:tray", 5), ("move_right", 5), ("drop", 6),
]  # fmt: skip


def test_every_step_is_reached_in_order_and_success_pays_one() -> None:
    env, rewards = run([a for a, _ in RECIPE])
    s = INITIAL_STATE
    reached = []
    for a, step in RECIPE:
        s = transition(s, a)
        reached.append(s.progress)
        assert s.progress == step, (a, s.key())
    assert max(reached) == 6 and env.state.outcome == "success"
    assert rewards[:-1] == [STEP_REWARD] * (len(RECIPE) - 1)
    assert rewards[-1] == SUCCESS_REWARD


def test_the_shortest_way_is_28_actions_as_seed_001_says() -> None:
    assert steps_to_success()[INITIAL_STATE] == 28
    assert len(list(plan())) == 28
    assert len(RECIPE) == 28


@pytest.mark.parametrize(
    ("prefix", "failure"),
    [
        (["pick_up:spoon", "move_right", "move_right", "drop"], "the spoon in the oven"),
        (["pick_up:flour", "move_right", "move_right", "drop"], "the flour in the oven"),
        (["pick_up:eggs", "move_right", "move_right", "drop"], "the eggs in the oven"),
        (["pick_up:bowl", "move_right", "move_right", "drop"], "the bowl in the oven"),
        (["pick_up:tray", "move_right", "move_right", "drop"], "the empty tray in the oven"),
        (
            ["pick_up:tray", "move_right", "drop", "move_left", "pick_up:bowl", "move_right", "drop",
             "move_left", "pick_up:eggs", "move_right", "use:bowl", "drop", "pick_up:bowl", "use:tray"],
            "unmixed eggs poured into the tray",
        ),
        (
            ["pick_up:tray", "move_right", "drop", "move_left", "pick_up:bowl", "move_right", "drop",
             "move_left", "pick_up:flour", "move_right", "use:bowl", "drop", "pick_up:bowl", "use:tray"],
            "unmixed flour poured into the tray",
        ),
        (
            [a for a, _ in RECIPE[:13]] + ["move_left", "pick_up:tray", "move_right", "drop",
                                           "pick_up:bowl", "use:tray"],
            "unmixed flour+eggs poured into the tray",
        ),
    ],
)  # fmt: skip
def test_every_failure_state_pays_minus_one_and_ends_the_episode(
    prefix: list[str], failure: str
) -> None:
    env, rewards = run(prefix)
    assert env.state.outcome == "failure" and env.state.failure == failure
    assert rewards[-1] == FAILURE_REWARD
    assert available(env.state) == ()


def test_the_listed_failures_are_all_the_failures() -> None:
    failures = {s.failure for s in reachable_states() if s.outcome == "failure"}
    assert len(failures) == 8
    successes = [s for s in reachable_states() if s.outcome == "success"]
    assert successes and all(s.progress == 6 for s in successes)


def test_restart_after_an_absorbing_state() -> None:
    env, _ = run(["pick_up:spoon", "move_right", "move_right", "drop"])
    with pytest.raises(ValueError, match="call reset"):
        env.step("move_left")
    s, info = env.reset()
    assert s == INITIAL_STATE and info["progress"] == 0
    assert env.step("move_right")[0].robot == "table"


def test_unavailable_actions_are_refused_with_the_allowed_ones() -> None:
    env = Kitchen()
    env.reset()
    with pytest.raises(ValueError, match="available: move_right, pick_up:flour"):
        env.step("move_left")
    assert set(env.available()) <= set(ACTIONS)
    assert env.state == INITIAL_STATE  # refused: nothing changed


def test_every_available_action_is_asked_for_by_tapping_its_target() -> None:
    """SPARC's commands cover the whole action space: in every reachable state, each available
    action has a target, and a tap on that target asks for exactly that action."""
    for s in reachable_states():
        for a in available(s):
            t = target_of(s, a)
            assert t in TARGETS
            assert action_for(s, t) == a, (s.key(), a, t)


def test_guidance_covers_only_objects_at_the_robot() -> None:
    s = transition(INITIAL_STATE, "move_right")  # at the table, everything on the shelf
    assert all(guidance_for(s, o) is None for o in ("flour", "bowl", "table", "shelf"))
    assert action_for(s, "shelf") == "move_left"  # a SPARC command may move, guidance may not
    assert guidance_for(INITIAL_STATE, "bowl") == "pick_up:bowl"
    with pytest.raises(ValueError, match="unknown target 'sugar'"):
        guidance_for(INITIAL_STATE, "sugar")


def test_undo_cancels_moves_and_pick_ups_but_not_uses() -> None:
    s1 = transition(INITIAL_STATE, "pick_up:bowl")
    assert undo_of(INITIAL_STATE, "pick_up:bowl", s1) == "drop"
    s2 = transition(s1, "move_right")
    assert undo_of(s1, "move_right", s2) == "move_left"
    s3 = transition(s2, "drop")
    assert undo_of(s2, "drop", s3) == "pick_up:bowl"
    s = INITIAL_STATE
    for a, _ in RECIPE[:6]:
        s = transition(s, a)
    assert undo_of(s, "use:bowl", transition(s, "use:bowl")) is None


def test_optimal_actions_lead_to_success_from_every_state_that_can_succeed() -> None:
    dist = steps_to_success()
    for s in reachable_states():
        if s in dist and not s.terminal:
            assert optimal_actions(s)
            assert all(dist[transition(s, a)] == dist[s] - 1 for a in optimal_actions(s))


def test_the_world_against_what_the_papers_say_of_it() -> None:
    """Checks of the world that no rule was chosen to meet (docs/kitchen.md, "Checks"): seed 000's
    "different action policies can lead to success" (its participants used 47 strategies in 79
    successes: the world has at least that many shortest ways alone) and "many actions end in a
    failure state"; and the state space seed 001 counts ("more than 10,000 states"), read as the
    one the state's variables span."""
    from functools import cache

    from kitchen.world import LOCATIONS, OBJECTS, KitchenState

    @cache
    def ways(s: KitchenState) -> int:
        return (
            1 if s.outcome == "success" else sum(ways(transition(s, a)) for a in optimal_actions(s))
        )

    assert ways(INITIAL_STATE) >= 47
    live = [s for s in reachable_states() if not s.terminal]
    pairs = [(s, a) for s in live for a in available(s)]
    failing = [p for p in pairs if transition(*p).outcome == "failure"]
    assert len(failing) > 500 and sum(
        any(transition(s, a).outcome == "failure" for a in available(s)) for s in live
    ) > 0.2 * len(live)
    # the variables: Sophie's place, each object's (a location or her hand, one at most in it),
    # the bowl's five contents, the tray's two
    places = len(LOCATIONS) ** len(OBJECTS) + len(OBJECTS) * len(LOCATIONS) ** (len(OBJECTS) - 1)
    assert len(LOCATIONS) * places * 5 * 2 == 19_440 > 10_000
    assert len(reachable_states()) == 4_184  # under the rules, from the initial state
