"""The expert bot's rules (:mod:`supervisor_ui.bot`), one by one on crafted views: what it wants the
robot to do now, how it judges a proposal, how it answers one and when it acts itself."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sandtray.contract import Respond, Select, Selecting
from supervisor_ui.bot import BotProfile, SupervisorBot, Wish
from tests.doubles import HOME, WEB, event, proposal_view, session_view

#: Far from every food of its own (the board's home places), the frog's foods all alive.
HUNGRY_FROG = {"frog": 0.4}


def expert(**numbers: float) -> SupervisorBot:
    bot = SupervisorBot(WEB, BotProfile("test", **numbers), np.random.default_rng(0))
    bot.observe(event("round_start", 0.0))
    return bot


def playing(bot: SupervisorBot, t: float) -> None:
    """The child moves the wolf at ``t``: it is not idle (and the wolf is not hungry)."""
    bot.observe(event("game", t, kind="touch", items=["wolf"], by="child"))


# ----------------------------------------------------------------------------- what it wants now
def test_a_fresh_mistake_comes_first_then_a_fresh_feed() -> None:
    bot = expert()
    bot.observe(event("game", 30.0, kind="eat", items=["frog", "fly"]))
    bot.observe(event("game", 31.0, kind="failed_interaction", items=["frog", "wolf"]))
    view = session_view(32.0, energy=HUNGRY_FROG)
    assert bot.wish(view) == Wish("remind_rules", ())
    bot.observe(event("execute", 32.0, action="remind_rules"))  # answered: the feed is next
    assert bot.wish(session_view(33.0, energy=HUNGRY_FROG)) == Wish("congratulate", ())
    bot.observe(event("execute", 33.0, action="congratulate"))
    # both answered: the hungry frog, which nobody helped, is next
    assert bot.wish(session_view(34.0, energy=HUNGRY_FROG)).action.startswith("move_close:frog:")


def test_an_event_is_fresh_only_within_the_react_window_and_words_wait_their_cooldown() -> None:
    bot = expert()
    playing(bot, 10.0)
    bot.observe(event("game", 10.0, kind="eat", items=["frog", "fly"]))
    assert bot.wish(session_view(14.0)) == Wish("congratulate", ())  # 4 s: still fresh
    assert bot.wish(session_view(14.5)) is None  # too late to praise
    bot.observe(event("execute", 14.0, action="congratulate"))
    playing(bot, 20.0)
    bot.observe(event("game", 20.0, kind="eat", items=["mouse", "wheat-1"]))
    assert bot.wish(session_view(21.0)) is None  # praised 7 s ago: at most once in 15 s
    playing(bot, 30.0)
    bot.observe(event("game", 30.0, kind="eat", items=["mouse", "wheat-2"]))
    assert bot.wish(session_view(31.0)) == Wish("congratulate", ())


def test_a_hungry_neglected_animal_is_shown_a_food_it_has_not_eaten_this_round() -> None:
    bot = expert()
    wish = bot.wish(session_view(30.0, energy=HUNGRY_FROG))
    assert wish == Wish("move_close:frog:dragonfly", ("frog", "dragonfly"))  # the nearest food
    bot.observe(event("game", 5.0, kind="eat", items=["frog", "dragonfly"]))
    wish = bot.wish(session_view(30.0, energy=HUNGRY_FROG))
    assert wish == Wish("move_close:frog:grasshopper", ("frog", "grasshopper"))  # a new link


def test_an_animal_the_child_handles_or_the_robot_just_helped_is_left_alone() -> None:
    bot = expert()
    bot.observe(event("game", 25.0, kind="touch", items=["frog"], by="child"))
    assert bot.wish(session_view(30.0, energy=HUNGRY_FROG)) is None  # touched 5 s ago
    assert bot.wish(session_view(35.0, energy=HUNGRY_FROG)) is not None  # neglected for 10 s
    bot.observe(event("execute", 35.0, action="move_close:frog:fly"))
    playing(bot, 44.0)
    assert bot.wish(session_view(45.0, energy=HUNGRY_FROG)) is None  # helped 10 s ago
    assert bot.wish(session_view(50.0, energy=HUNGRY_FROG)) is not None  # 15 s: again


def test_the_hungriest_animal_goes_first_and_a_dead_one_not_at_all() -> None:
    bot = expert()
    both = {"frog": 0.4, "mouse": 0.2}
    assert bot.wish(session_view(30.0, energy=both)).action.startswith("move_close:mouse:")
    wish = bot.wish(session_view(30.0, energy=both, dead=("mouse",)))
    assert wish.action.startswith("move_close:frog:")


def test_an_idle_child_is_encouraged_then_nothing_is_wanted() -> None:
    bot = expert()
    bot.observe(event("game", 5.0, kind="touch", items=["mouse"], by="child"))
    assert bot.wish(session_view(16.0)) is None  # 11 s idle
    assert bot.wish(session_view(17.0)) == Wish("encourage", ())  # 12 s
    bot.observe(event("execute", 17.0, action="encourage"))
    assert bot.wish(session_view(30.0)) is None  # encouraged 13 s ago: at most once in 20 s
    assert bot.wish(session_view(37.0)) == Wish("encourage", ())


# ----------------------------------------------------------------------------- judging a proposal
@pytest.mark.parametrize(
    ("action", "energy", "dead", "verdict"),
    [
        ("move_close:frog:fly", HUNGRY_FROG, (), True),  # any hint towards one of its foods
        ("move_to:frog:grasshopper", HUNGRY_FROG, (), True),
        ("draw_attention:frog", HUNGRY_FROG, (), True),
        ("move_close:frog:fly", {"frog": 0.65}, (), True),  # a little above the line still counts
        ("move_close:frog:fly", {"frog": 0.9}, (), None),  # sensible, not now
        ("move_close:frog:mouse", HUNGRY_FROG, (), False),  # not its food
        ("move_close:frog:fly", HUNGRY_FROG, ("fly",), False),  # its food is dead
        ("draw_attention:frog", HUNGRY_FROG, ("frog",), False),  # dead
        ("draw_attention:apple-1", {}, (), False),  # not an animal
        ("move_away:fly:frog", {}, (), None),  # a threatened animal: maybe, not now
        ("move_away:frog:fly", {}, (), False),  # the fly is no threat to the frog
        ("congratulate", {}, (), False),  # nothing to praise
        ("remind_rules", {}, (), False),
        ("wait", {}, (), False),
    ],
)
def test_a_proposal_is_right_sensible_or_wrong(
    action: str, energy: dict[str, float], dead: tuple[str, ...], verdict: bool | None
) -> None:
    assert expert().is_right(session_view(30.0, energy=energy, dead=dead), action) is verdict


def test_a_hint_right_after_the_robot_helped_is_not_now() -> None:
    bot = expert()
    bot.observe(event("execute", 25.0, action="move_close:frog:fly"))
    assert bot.is_right(session_view(30.0, energy=HUNGRY_FROG), "draw_attention:frog") is None
    assert bot.is_right(session_view(33.0, energy=HUNGRY_FROG), "draw_attention:frog") is True


def test_encouragement_is_right_a_little_before_the_bot_would_give_it() -> None:
    bot = expert()
    bot.observe(event("game", 20.0, kind="touch", items=["mouse"], by="child"))
    assert bot.is_right(session_view(28.0), "encourage") is None  # 8 s idle
    assert bot.is_right(session_view(29.0), "encourage") is True  # 9 s: 0.75 of the 12 s


# ----------------------------------------------------------------------------- answering
def _answer(bot: SupervisorBot, action: str, **view: Any) -> list[object]:
    """Offer ``action`` at t=30 and poll through its 2 s window; every command the bot sent."""
    p = proposal_view(1, action, 30.0)
    sent: list[object] = []
    t = 30.0
    while t < 32.0 - 1e-9:
        sent += bot.poll(session_view(t, p=p, **view))
        t = round(t + 0.05, 9)
    return sent


def test_a_wrong_proposal_is_cancelled_and_a_premature_one_skipped_within_the_window() -> None:
    cancel = _answer(expert(), "move_close:frog:mouse", energy=HUNGRY_FROG)
    assert cancel == [Respond(1, "cancel")]
    skip = _answer(expert(), "move_close:frog:fly", energy={"frog": 0.9})
    assert skip == [Respond(1, "skip", ("why:not_hungry",))]
    # its verdict is kept with the reason, whatever it pressed
    bot = expert()
    _answer(bot, "move_close:frog:mouse", energy=HUNGRY_FROG)
    assert (bot.verdicts[1].wanted, bot.verdicts[1].reason) == (False, "wrong")


def test_a_no_it_means_says_why_and_a_slip_or_a_wrong_action_says_nothing() -> None:
    """The reason is the bot's own (:meth:`SupervisorBot.why`); a wrong food has none, and a
    "no" that is a slip of its judgement (inconsistency) gives none either."""
    helped = expert()
    helped.observe(event("execute", 29.0, action="move_close:frog:fly"))
    assert _answer(helped, "move_close:frog:fly", energy=HUNGRY_FROG) == [
        Respond(1, "skip", ("why:just_helped",))
    ]
    assert _answer(expert(), "congratulate", energy=HUNGRY_FROG) == [
        Respond(1, "cancel", ("why:nothing_to_answer",))
    ]
    assert _answer(expert(idle_s=100.0), "encourage", energy=HUNGRY_FROG) == [
        Respond(1, "skip", ("why:child_busy",))
    ]
    slipped = _answer(expert(consistency=0.0), "move_close:frog:fly", energy=HUNGRY_FROG)
    assert slipped == [Respond(1, "cancel")]
    silent = _answer(expert(explains=0.0), "move_close:frog:fly", energy={"frog": 0.9})
    assert silent == [Respond(1, "skip")]


def test_a_right_proposal_runs_or_is_confirmed() -> None:
    assert _answer(expert(p_do_it=0.0), "move_close:frog:fly", energy=HUNGRY_FROG) == []
    done = _answer(expert(p_do_it=1.0), "move_close:frog:fly", energy=HUNGRY_FROG)
    assert done == [Respond(1, "do_it")]


def test_a_missed_proposal_gets_no_answer_and_an_inconsistent_bot_flips_its_verdict() -> None:
    assert _answer(expert(attention=0.0), "move_close:frog:mouse", energy=HUNGRY_FROG) == []
    flipped = _answer(
        expert(consistency=0.0, p_do_it=1.0), "move_close:frog:mouse", energy=HUNGRY_FROG
    )
    assert flipped == [Respond(1, "do_it")]


# ----------------------------------------------------------------------------- acting itself
def test_with_nothing_proposed_it_commands_what_it_wants_after_its_patience() -> None:
    bot = expert()
    sent: list[object] = []
    t = 0.0
    while t < 10.0 and not any(isinstance(c, Select) for c in sent):
        t = round(t + 0.1, 9)
        got = bot.poll(session_view(t, energy=HUNGRY_FROG, at={"frog": HOME["frog"]}))
        if got and not sent:
            assert t >= 2.5  # the robot had its chance to propose first
        sent += got
    assert sent[0] == Selecting(True)
    assert sent[-1] == Select("move_close:frog:dragonfly", ("frog", "dragonfly"))


def test_it_commands_an_action_once_not_again_from_the_view_its_command_has_not_reached() -> None:
    """The poll that sends its command still sees the robot idle and the need unmet: it must not
    begin the same command again from that view."""
    bot = expert()
    sent: list[object] = []
    t = 0.0
    while not any(isinstance(c, Select) for c in sent):
        t = round(t + 0.1, 9)
        sent += bot.poll(session_view(t, energy=HUNGRY_FROG, at={"frog": HOME["frog"]}))
    action = sent[-1].action  # type: ignore[attr-defined]
    bot.observe(event("execute", t, action=action))
    again: list[object] = []
    for k in range(1, 40):  # the robot says it for 3 s, then is idle again
        now = round(t + k / 10, 9)
        if k == 30:
            bot.observe(event("robot_done", now, action=action))
        acting = action if k < 30 else None
        view = session_view(now, energy=HUNGRY_FROG, at={"frog": HOME["frog"]}, robot_action=acting)
        again += bot.poll(view)
    assert again == []


def test_it_does_not_act_while_the_robot_acts_nor_on_a_need_it_let_pass() -> None:
    bot = expert()
    busy = [
        bot.poll(session_view(t / 10, energy=HUNGRY_FROG, robot_action="encourage"))
        for t in range(1, 100)
    ]
    assert not any(busy)
    lazy = expert(initiative=0.0)  # sees the need, decides once not to act on it
    assert not any(lazy.poll(session_view(t / 10, energy=HUNGRY_FROG)) for t in range(1, 100))


def test_composing_its_own_hint_it_lets_the_robots_hint_of_that_kind_run() -> None:
    """The bot began composing a hint in the moment the robot offered one it wants: it lets the
    robot's run rather than command a second one on top of it."""
    for offered, mine in (("move_close:frog:fly", []), ("encourage", [Selecting, Select])):
        bot = expert(p_do_it=0.0)
        t = 0.0
        while bot._composing is None:
            t = round(t + 0.1, 9)
            bot.poll(session_view(t, energy=HUNGRY_FROG, at={"frog": HOME["frog"]}))
        p = proposal_view(1, offered, t)
        sent: list[object] = []
        for _ in range(50):
            t = round(t + 0.1, 9)
            live = p if t < p.offered_at + 2.0 else None
            if t == round(p.offered_at + 2.0, 9):  # nobody stopped it: it runs
                bot.observe(event("execute", t, action=offered))
            sent += bot.poll(session_view(t, p=live, energy=HUNGRY_FROG, at={"frog": HOME["frog"]}))
        got = [type(c) for c in sent if isinstance(c, (Select, Selecting))]
        assert got[: len(mine)] == mine and (mine or not got), offered
