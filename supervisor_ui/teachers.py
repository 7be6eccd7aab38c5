"""Teacher bots written from the game's goals, each with its own judgement and timing.

They are the held-out check of what the robot learns: none of them shares the expert bot's rules
(:mod:`supervisor_ui.bot`) or looks at how the learner works. What they all want, as a teacher would:
the child feeds hungry animals with their real food, stays engaged, and the robot does not talk too
much or hint what the child is already doing. Where they differ:

* :class:`Hinter` helps early: it wants a hint as soon as an animal gets peckish, and gives hints
  itself when the robot does not; it praises rarely (only a link the child had not found before).
* :class:`Strict` lets nothing run that is not clearly useful right now and *cancels* the rest: a
  hint for an animal that is already beside its food, not hungry, or being moved by the child, a
  target that is dead or not its food, any utterance too soon after the robot's last one.
* :class:`Slow` judges reasonably but reacts like a person who is also watching the child: reaction
  times drawn around the real teacher's (refusals: median 1.11 s, 10-90% 0.80-1.54 s; *Do it*: median
  1.16 s), some proposals missed altogether and some refusals delayed by a lapse, so that they arrive
  after the 2 s window, when the action has already run.
* :class:`Patient` waits until the child has had a go: no hint while the child is playing unless an
  animal is about to die, praise only when the robot has been quiet, reminders only after repeated
  mistakes.

Three more were written, before the learner was changed to learn concerns it was not designed for,
each with two concerns that no default mask of :mod:`sandtray.roles` and no reason of
:mod:`sandtray.reasons` holds (the register, :mod:`supervisor_ui.concerns`, says which of every
bot's concerns are those):

* :class:`Guardian` looks after the prey too: never a weak animal offered as food, and the
  neediest animal first.
* :class:`Attentive` speaks to a child who listens: nothing said while the child looks away, and
  no cheering right after an animal died.
* :class:`Sparing` lets the child play: nothing more once the robot has said three things in 20 s,
  and no long carries.

When the robot stays quiet, each commands what it wants itself; if the robot offers an action of
that kind it wants while it is composing its own, it lets the robot's run instead of commanding a
second one on top. With *Cancel* or *Not now* it taps the tablet's reason its own words pick
(:data:`WHY`), when one fits.

Every bot records a :class:`~supervisor_ui.verdicts.Verdict` on each proposal when it appears (its
judgement, before its attention decides whether it reacts in time), so that the unwanted actions
that were executed can be counted. All randomness comes from the generator given to the bot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sandtray.actions import HINT_KINDS, ActionKey, format_action_key
from sandtray.contract import (
    Command,
    ProposalView,
    Respond,
    Response,
    Select,
    Selecting,
    SessionView,
)
from sandtray.contract.events import (
    AnyEvent,
    Executed,
    GameChanged,
    Proposed,
    RobotDone,
    RobotFailed,
    RobotInterrupted,
    RoundStarted,
)
from sandtray.features import GAZE
from sandtray.foodweb import FoodWeb
from sandtray.reasons import mark
from sandtray.supervision import QUIET_MARGIN_S, Forecast
from supervisor_ui.verdicts import Verdict

#: Gap (board units, between the contact circles) under which an animal counts as beside an item.
#: The robot's "move close" leaves 0.07; the child feeds an animal by dropping it in contact.
BESIDE_GAP = 0.1


@dataclass(frozen=True)
class Timing:
    """How fast and how reliably a teacher reacts."""

    refuse_median_s: float
    accept_median_s: float
    """Median time to press *Do it* on a proposal it wants."""
    select_median_s: float
    """Median time to compose an action of its own."""
    sigma: float
    """Log-normal spread of every reaction time."""
    p_do_it: float
    """Probability of confirming a wanted proposal with *Do it* rather than letting it run."""
    attention: float = 1.0
    """Probability of noticing a proposal at all (unnoticed: no reaction, it runs)."""
    lapse: float = 0.0
    """Probability that a reaction is held up (the teacher was looking at the child)."""
    lapse_mean_s: float = 0.0
    """Mean of the exponential delay a lapse adds."""
    patience_s: float = 2.0
    """Seconds of the robot being quiet before the teacher acts itself."""
    initiative: float = 1.0
    """Probability of acting on a need it sees (decided once per need)."""
    explains: float = 1.0
    """Probability of also tapping the reason of a "no" (when one of the tablet's fits)."""
    marks: float = 0.0
    """Probability of also tapping the item a "no" is about (:attr:`Judgement.about`), as a
    supervisor on the tablet taps the weak prey or the child's gaze icon while the proposal is
    stopped."""


#: Which of the tablet's reasons (:mod:`sandtray.reasons`) a teacher's own words pick when it says
#: no; words with none (a dead item, not its food, a pointless move) are said without one.
WHY: dict[str, str] = {
    "already beside its food": "already_beside",
    "the child is on it": "child_on_it",
    "the child has seen it": "child_on_it",
    "the child is playing": "child_busy",
    "not hungry": "not_hungry",
    "not hungry yet": "not_hungry",
    "not in trouble": "not_hungry",
    "just hinted": "just_helped",
    "hinted already": "just_helped",
    "nothing to praise": "nothing_to_answer",
    "no mistake to answer": "nothing_to_answer",
    "no fresh mistake": "nothing_to_answer",
    "no mistake": "nothing_to_answer",
    "praised recently": "said_recently",
    "reminded recently": "said_recently",
    "too soon after the last utterance": "robot_just_spoke",
    "the robot just spoke": "robot_just_spoke",
}


@dataclass(frozen=True)
class Judgement:
    wanted: bool
    reason: str
    refusal: str = "cancel"
    """How it says no: ``"cancel"`` (wrong) or ``"skip"`` (not now)."""
    about: tuple[str, ...] = ()
    """The items (or the child's gaze icon, ``"gaze"``) this "no" is about, which the teacher may
    tap on the board with it (:attr:`Timing.marks`); none: nothing on the board to point at."""

    @property
    def why(self) -> str | None:
        """The tablet's reason for this "no" (None: none fits, or it is a yes)."""
        return None if self.wanted else WHY.get(self.reason)


def yes(reason: str) -> Judgement:
    return Judgement(True, reason)


def not_now(reason: str, about: tuple[str, ...] = ()) -> Judgement:
    return Judgement(False, reason, "skip", about)


def wrong(reason: str, about: tuple[str, ...] = ()) -> Judgement:
    return Judgement(False, reason, "cancel", about)


@dataclass(frozen=True)
class Need:
    """An action a teacher wants done and will command itself if the robot does not offer it."""

    action: str
    items: tuple[str, ...]
    stamp: float = -1.0
    """What makes it the same need again (the time of the event it answers; -1: none)."""


class Classroom:
    """What a teacher keeps in mind during a round, from the event stream alone."""

    def __init__(self, web: FoodWeb) -> None:
        self.web = web
        self.reset()

    def reset(self) -> None:
        self.feeds: list[tuple[float, str, str, bool]] = []
        """(t, eater, eaten species, whether this link was new this round)."""
        self.fails: list[float] = []
        self.deaths: list[float] = []
        self.eaten: set[tuple[str, str]] = set()
        self.child_touch: dict[str, float] = {}
        self.child_last = 0.0
        self.said: dict[str, float] = {}
        """Last time the robot performed each kind of action."""
        self.spoke = -math.inf
        """Last time the robot said anything (every action but *wait* speaks)."""
        self.utterances: list[float] = []
        """When the robot said each thing this round."""
        self.hinted: dict[str, float] = {}
        """Last time the robot hinted about each animal."""
        self.robot_idle_since = 0.0
        self.last_offer = -math.inf

    def observe(self, event: AnyEvent) -> None:
        t = float(event.t)
        match event:
            case GameChanged(kind="eat", items=(eater, eaten, *_)):
                pair = (eater, self.web.spec(eaten).species)
                self.feeds.append((t, pair[0], pair[1], pair not in self.eaten))
                self.eaten.add(pair)
            case GameChanged(kind="failed_interaction"):
                self.fails.append(t)
            case GameChanged(kind="death"):
                self.deaths.append(t)
            case GameChanged(kind="touch", by="child", items=(item, *_)):
                self.child_touch[item] = t
                self.child_last = t
            case Proposed():
                self.last_offer = t
            case RobotDone() | RobotFailed() | RobotInterrupted():
                self.robot_idle_since = t
            case Executed(action=action) if action != "wait":
                key = ActionKey.parse(action)
                self.said[key.kind] = t
                self.spoke = t
                self.utterances.append(t)
                if key.kind in HINT_KINDS and key.subject:
                    self.hinted[key.subject] = t

    # ------------------------------------------------------------------- facts a judgement uses
    def last_feed(self) -> tuple[float, str, str, bool] | None:
        return self.feeds[-1] if self.feeds else None

    def last_fail(self) -> float | None:
        return self.fails[-1] if self.fails else None

    def unpraised_feed(self, now: float, within_s: float) -> tuple[float, str, str, bool] | None:
        """The last feed, if it came in the last ``within_s`` and the robot has not praised since."""
        feed = self.last_feed()
        if feed is None or now - feed[0] > within_s or self.said_since("congratulate", feed[0]):
            return None
        return feed

    def unanswered_fail(self, now: float, within_s: float) -> float | None:
        """The last mistake, if it came in the last ``within_s`` and the robot has not reminded the
        rules since."""
        fail = self.last_fail()
        if fail is None or now - fail > within_s or self.said_since("remind_rules", fail):
            return None
        return fail

    def last_death(self) -> float | None:
        return self.deaths[-1] if self.deaths else None

    def said_within(self, now: float, within_s: float) -> int:
        """How many things the robot said in the last ``within_s`` seconds."""
        return sum(1 for u in self.utterances if now - u < within_s)

    def since(self, t: float | None, now: float) -> float:
        return math.inf if t is None else now - t

    def said_since(self, head: str, t: float) -> bool:
        return self.said.get(head, -math.inf) >= t

    def quiet_for(self, head: str, now: float) -> float:
        """Seconds since the robot last performed this kind of action (inf: not this round)."""
        return self.since(self.said.get(head), now)

    def since_hint(self, animal: str, now: float) -> float:
        """Seconds since the robot last hinted about this animal (inf: not this round)."""
        return self.since(self.hinted.get(animal), now)

    def idle(self, now: float) -> float:
        """Seconds since the child last moved anything."""
        return now - self.child_last

    def child_on(self, animal: str, now: float, within_s: float) -> bool:
        """The child moved this animal in the last ``within_s``: hinting it says what it is doing."""
        return now - self.child_touch.get(animal, -math.inf) < within_s

    def settled_until(
        self,
        view: SessionView,
        forecast: Forecast,
        *,
        delays: Sequence[float],
        levels: Sequence[float],
    ) -> float:
        """A moment before which no fact of this room that a rule compares with one of these
        ``delays`` (seconds since any time the room holds) or ``levels`` (an animal's energy)
        changes, if nothing happens meanwhile: the first such delay to run out, the first living
        animal to fall under a level, the first two animals whose energies meet (which changes
        an order by energy). A teacher whose :meth:`TeacherBot.need` compares only such facts is
        quiet until then when it needs nothing new."""
        moments = [self.child_last, self.robot_idle_since, self.last_offer, self.spoke]
        moments += [*self.child_touch.values(), *self.said.values(), *self.hinted.values()]
        moments += self.utterances
        moments += [f[0] for f in self.feeds[-1:]] + self.fails[-1:] + self.deaths[-1:]
        now = view.t
        # a delay that runs out about now may, rounded, run out at the next tick: it counts
        flips = [m + d for m in moments for d in delays if m + d > now - QUIET_MARGIN_S]
        energies = view.board.energies
        alive = [a for a in view.animals if a in view.board.alive]
        flips += [
            forecast.first_below(a, level)
            for a in alive
            for level in levels
            if energies[a] >= level
        ]
        flips.append(forecast.ties_until(alive, energies))
        return min(flips, default=math.inf) - QUIET_MARGIN_S

    def hint_stamp(self, animal: str) -> float:
        """A need to help this animal is new again once the robot has hinted about it."""
        return self.hinted.get(animal, -1.0)

    def gap(self, view: SessionView, a: str, b: str) -> float:
        reach = self.web.spec(a).radius + self.web.spec(b).radius
        return math.dist(view.board.positions[a], view.board.positions[b]) - reach

    def beside(self, view: SessionView, a: str, b: str) -> bool:
        return self.gap(view, a, b) < BESIDE_GAP

    def needy(
        self,
        view: SessionView,
        below: float,
        *,
        unhinted_s: float,
        untouched_s: float | None = None,
    ) -> list[str]:
        """Living animals under ``below`` energy that the robot has not hinted about for
        ``unhinted_s`` (and, given ``untouched_s``, the child has not moved for that long),
        hungriest first."""
        t = view.t
        return sorted(
            (
                a
                for a in view.animals
                if a in view.board.alive
                and view.board.energies[a] < below
                and (untouched_s is None or not self.child_on(a, t, untouched_s))
                and self.since_hint(a, t) >= unhinted_s
            ),
            key=lambda a: view.board.energies[a],
        )

    def foods_apart(self, view: SessionView, animal: str) -> list[str]:
        """This animal's living foods that it is not already beside."""
        return [
            f
            for f in self.web.foods_of(animal)
            if f in view.board.alive and not self.beside(view, animal, f)
        ]

    def nearest(self, view: SessionView, animal: str, foods: list[str]) -> str | None:
        return min(foods, key=lambda f: self.gap(view, animal, f)) if foods else None

    def food_to_show(self, view: SessionView, animal: str) -> str | None:
        """The nearest living food of a kind this animal has not eaten this round, else the nearest
        living food (not one it is already beside)."""
        foods = self.foods_apart(view, animal)
        fresh = [f for f in foods if (animal, self.web.spec(f).species) not in self.eaten]
        return self.nearest(view, animal, fresh or foods)

    def hint_need(self, kind: str, animal: str, food: str | None = None) -> Need:
        """A hint about ``animal`` (towards ``food``), new again once the robot has hinted about it."""
        items = (animal,) if food is None else (animal, food)
        return Need(format_action_key(kind, *items), items, self.hint_stamp(animal))

    def encourage_need(self) -> Need:
        """Encouragement, new again once the child has moved something."""
        return Need("encourage", (), stamp=self.child_last)


class TeacherBot:
    """What every teacher bot does the same way: notice, judge each proposal once, react after a
    human delay, and command what it wants when the robot stays quiet. Subclasses give the
    judgement (:meth:`judge`), the needs (:meth:`need`) and the :class:`Timing`."""

    attending = True
    timing: Timing
    encourage_idle_s: float
    """Seconds the child has been idle after which encouragement is welcome."""
    encourage_every_s = 0.0
    """Encouragement at most once in this many seconds."""
    only_cancels = False
    """Says no with *Cancel* only, never with *Not now*."""
    need_delays: tuple[float, ...] | None = None
    """Every delay (seconds since a time the :class:`Classroom` holds) and every energy level
    (:attr:`need_levels`) that :meth:`need` compares with: with them, the teacher knows until when
    its need cannot change (:meth:`Classroom.settled_until`) and the session may pass those ticks
    in one stride; None: its need is asked at every tick it is free to act."""
    need_levels: tuple[float, ...] = ()

    def __init__(self, web: FoodWeb, rng: np.random.Generator) -> None:
        self.web = web
        self.rng = rng
        self.room = Classroom(web)
        self.verdicts: dict[int, Verdict] = {}
        self._seen = 0
        self._scheduled: list[tuple[float, int, Command]] = []
        self._composing: str | None = None
        """The kind of action it is composing itself (None: none)."""
        self._stop_composing = False
        self._decided: set[tuple[str, float]] = set()
        """Needs it already decided on (acted or let pass), so each need is weighed once."""

    # ----------------------------------------------------------------------------- Supervisor
    def observe(self, event: AnyEvent) -> None:
        if isinstance(event, RoundStarted):
            self.room.reset()
            self._scheduled.clear()
            self._decided.clear()
            # a teacher who was composing when the round ended gives up that action
            self._stop_composing = self._composing is not None
        self.room.observe(event)

    def poll(self, view: SessionView) -> Sequence[Command]:
        out: list[Command] = []
        if self._stop_composing:
            self._stop_composing, self._composing = False, None
            out.append(Selecting(False))
        if view.condition != "supervised":
            return out
        p = view.proposal
        if p is not None and p.id > self._seen:
            self._seen = p.id
            self._react(view, p)
        due = sorted((c for c in self._scheduled if c[0] <= view.t + 1e-9), key=lambda c: c[:2])
        self._scheduled = [c for c in self._scheduled if c[0] > view.t + 1e-9]
        for _, _, cmd in due:
            if isinstance(cmd, Respond) and (
                view.proposal is None or view.proposal.id != cmd.proposal
            ):
                continue  # too late: the proposal already ran or was withdrawn
            if isinstance(cmd, Select):
                self._composing = None
                if any(
                    i in view.animals and i not in view.board.alive
                    for i in ActionKey.parse(cmd.action).items
                ):
                    out.append(Selecting(False))  # the animal died meanwhile
                    continue
            out.append(cmd)
        if not self._scheduled and view.proposal is None:
            self._take_initiative(view)
        return out

    def quiet_until(self, view: SessionView, forecast: Forecast) -> float:
        """Until when :meth:`poll` certainly returns nothing (:class:`~sandtray.supervision.
        Supervisor`): a proposal not reacted to yet, a command due or a composition to drop end
        the quiet; with nothing scheduled and the robot idle, so does the end of its patience,
        and then, unless it needs nothing new, the next moment its need could change
        (:attr:`need_delays`)."""
        if self._stop_composing:
            return view.t
        if view.condition != "supervised":
            return math.inf
        p = view.proposal
        if p is not None and p.id > self._seen:
            return view.t
        if self._scheduled:
            return min(c[0] for c in self._scheduled) - QUIET_MARGIN_S
        if p is not None or view.robot_action is not None or self._composing:
            return math.inf
        quiet_since = max(self.room.robot_idle_since, self.room.last_offer)
        if view.t - quiet_since < self.timing.patience_s:
            return quiet_since + self.timing.patience_s - QUIET_MARGIN_S
        if self.need_delays is None:
            return view.t
        need = self.need(view)
        if need is not None and (need.action, need.stamp) not in self._decided:
            return view.t
        return self.room.settled_until(
            view, forecast, delays=self.need_delays, levels=self.need_levels
        )

    # ----------------------------------------------------------------------------- to write
    def judge(self, view: SessionView, p: ProposalView) -> Judgement:
        """This teacher's judgement of a proposal, now: by kind of action, each asked of the
        teacher's own rule below."""
        head, subject, target = _parts(p.action)
        if head in ("move_to", "move_close", "draw_attention"):
            assert subject is not None
            return self.judge_hint(view, subject, target)
        if head == "move_away":
            assert subject is not None and target is not None
            return self.judge_move_away(view, subject, target)
        if head == "congratulate":
            return self.judge_praise(view)
        if head == "remind_rules":
            return self.judge_reminder(view)
        if head == "encourage":
            return self.judge_encouragement(view)
        return wrong("unexpected")

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        """A move of ``subject`` towards ``target``, or attention drawn to it (``target`` None)."""
        raise NotImplementedError

    def judge_move_away(self, view: SessionView, subject: str, target: str) -> Judgement:
        return wrong("a pointless move")

    def judge_praise(self, view: SessionView) -> Judgement:
        raise NotImplementedError

    def judge_reminder(self, view: SessionView) -> Judgement:
        raise NotImplementedError

    def judge_encouragement(self, view: SessionView) -> Judgement:
        room, t = self.room, view.t
        if room.idle(t) >= self.encourage_idle_s and (
            room.quiet_for("encourage", t) >= self.encourage_every_s
        ):
            return yes("the child is idle")
        return (wrong if self.only_cancels else not_now)("the child is playing")

    def food_fault(
        self,
        view: SessionView,
        animal: str,
        food: str,
        dead: str = "target dead",
        beside: bool = True,
    ) -> Judgement | None:
        """What is wrong with showing ``animal`` this ``food`` (None: nothing): a dead item or not
        its food (*Cancel*), and, unless ``beside`` is False, an animal already beside it (*Not
        now*)."""
        if food not in view.board.alive:
            return wrong(dead)
        if not self.web.can_eat(animal, food):
            return wrong("not its food")
        if beside and self.room.beside(view, animal, food):
            return not_now("already beside its food")
        return None

    def need(self, view: SessionView) -> Need | None:
        """What this teacher would command now if the robot offered nothing (None: let it be)."""
        raise NotImplementedError

    # ----------------------------------------------------------------------------- internals
    def _delay(self, median: float) -> float:
        tm = self.timing
        d = median * math.exp(tm.sigma * self.rng.standard_normal())
        if tm.lapse > 0 and self.rng.random() < tm.lapse:
            d += self.rng.exponential(tm.lapse_mean_s)
        return float(d)

    def _schedule(self, at: float, cmd: Command) -> None:
        self._scheduled.append((round(at, 9), len(self._scheduled), cmd))

    def _react(self, view: SessionView, p: ProposalView) -> None:
        if p.action == "wait":  # a wait shown on screen: right when there is nothing to do
            need = self.need(view)
            j = yes("nothing to do") if need is None else not_now("wants an action of its own")
        else:
            j = self.judge(view, p)
        self.verdicts[p.id] = Verdict(p.id, p.action, view.round, view.t, j.wanted, j.reason)
        tm = self.timing
        if self.rng.random() >= tm.attention:
            return  # never noticed it: it runs by itself
        if j.wanted and self._composing == ActionKey.parse(p.action).kind:
            self._leave_it_to_the_robot(view)
        # reaction times count from the proposal's appearance, as the real teacher's were measured
        if j.wanted:
            if self.rng.random() < tm.p_do_it:
                at = p.offered_at + self._delay(tm.accept_median_s)
                self._schedule(max(at, view.t), Respond(p.id, "do_it"))
            return
        at = p.offered_at + self._delay(tm.refuse_median_s)
        why = j.why
        marked: tuple[str, ...] = ()
        if why is not None and (tm.explains >= 1.0 or self.rng.random() < tm.explains):
            marked = (mark(why),)
        if j.about and tm.marks > 0 and self.rng.random() < tm.marks:
            marked = (*marked, *j.about)
        response: Response = "skip" if j.refusal == "skip" else "cancel"
        self._schedule(max(at, view.t), Respond(p.id, response, marked))

    def _leave_it_to_the_robot(self, view: SessionView) -> None:
        self._scheduled = give_way(self._scheduled, view.t)
        self._composing = None

    def _take_initiative(self, view: SessionView) -> None:
        if view.robot_action is not None or self._composing:
            return
        quiet_since = max(self.room.robot_idle_since, self.room.last_offer)
        if view.t - quiet_since < self.timing.patience_s:
            return
        need = self.need(view)
        if need is None:
            return
        key = (need.action, need.stamp)
        if key in self._decided:
            return
        self._decided.add(key)
        if self.rng.random() >= self.timing.initiative:
            return
        self._composing = ActionKey.parse(need.action).kind
        self._schedule(view.t, Selecting(True))
        self._schedule(
            view.t + self._delay(self.timing.select_median_s), Select(need.action, need.items)
        )


Schedule = list[tuple[float, int, Command]]


def give_way(scheduled: Schedule, now: float) -> Schedule:
    """A bot's schedule once it lets the robot's offer run instead of its own action: it was
    composing one of the same kind when the robot offered one it wants, and a person does not
    command a second one on top of it. Its own composition goes; if its page had already said it
    was composing (``Selecting(True)`` sent), it says it stopped."""
    started = not any(isinstance(c[2], Selecting) for c in scheduled)
    kept = [c for c in scheduled if not isinstance(c[2], (Select, Selecting))]
    if started:
        kept.append((round(now, 9), len(kept), Selecting(False)))
    return kept


def _parts(action: str) -> tuple[str, str | None, str | None]:
    key = ActionKey.parse(action)
    return key.kind, key.subject, key.target


class Hinter(TeacherBot):
    """Hints early, praises rarely.

    A hint is welcome as soon as an animal drops below 0.8 energy (``peckish``), towards a living item it
    really eats and is not already beside, unless the child is moving that animal or the robot just
    hinted about it. Praise only for a link the child found for the first time this round. When the
    robot stays quiet it brings the hungriest neglected animal close to a food it has not tried yet
    (or, when that food is near already, draws attention to the animal).
    """

    timing = Timing(
        refuse_median_s=0.9,
        accept_median_s=0.95,
        select_median_s=1.5,
        sigma=0.2,
        p_do_it=0.5,
        attention=0.97,
        patience_s=1.5,
    )
    peckish = 0.8
    """Energy under which a hint about an animal is welcome."""
    help_below = 0.7
    """Energy under which it gives a hint itself."""
    encourage_idle_s = 8.0
    encourage_every_s = 15.0

    need_delays = (10.0, 6.0, 12.0, 20.0)
    need_levels = (help_below,)

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        room, t = self.room, view.t
        if subject not in view.board.alive:
            return wrong("dead")
        if subject not in view.animals:
            return wrong("not an animal")
        if target is not None:
            fault = self.food_fault(view, subject, target)
            if fault is not None:
                return fault
        if room.child_on(subject, t, 3.0):
            return not_now("the child is on it")
        if view.board.energies[subject] >= self.peckish:
            return not_now("not hungry yet")
        if room.since_hint(subject, t) < 6.0:
            return not_now("just hinted")
        return yes("a hungry animal")

    def judge_move_away(self, view: SessionView, subject: str, target: str) -> Judgement:
        threatened = target in view.animals and self.web.can_eat(target, subject)
        if threatened and self.room.beside(view, subject, target):
            return yes("saved from a predator")
        return wrong("a pointless move")

    def judge_praise(self, view: SessionView) -> Judgement:
        feed = self.room.unpraised_feed(view.t, 3.0)
        if feed is None:
            return not_now("nothing to praise")
        if not feed[3]:
            return not_now("praises a new link only")
        if self.room.quiet_for("congratulate", view.t) < 30.0:
            return not_now("praised recently")
        return yes("a new link")

    def judge_reminder(self, view: SessionView) -> Judgement:
        if self.room.unanswered_fail(view.t, 4.0) is None:
            return not_now("no mistake to answer")
        if self.room.quiet_for("remind_rules", view.t) < 20.0:
            return not_now("reminded recently")
        return yes("a fresh mistake")

    def need(self, view: SessionView) -> Need | None:
        room, t = self.room, view.t
        for animal in room.needy(view, self.help_below, unhinted_s=10.0, untouched_s=6.0):
            food = room.food_to_show(view, animal)
            if food is None:
                continue
            if room.gap(view, animal, food) > 0.15:
                return room.hint_need("move_close", animal, food)
            return room.hint_need("draw_attention", animal)
        if room.idle(t) >= 12.0 and room.quiet_for("encourage", t) >= 20.0:
            return room.encourage_need()
        return None


class Strict(TeacherBot):
    """Cancels anything not clearly useful right now.

    Nothing may be said within 5 s (``quiet_s``) of the robot's last utterance. A move to food is useful
    only for an animal under 0.5 energy (``hungry_below``) that is not already beside that food, not being moved
    by the child, and not hinted in the last 20 s, towards a living item it eats; attention only to an
    animal in real trouble that the child has not touched for a while; praise only right after a
    feed; a reminder only right after a mistake, once in 30 s; encouragement only to a child idle for
    15 s. Everything else is cancelled, never merely skipped. It commands little itself: food for an
    animal close to dying, and the rules after a mistake the robot let pass.
    """

    timing = Timing(
        refuse_median_s=1.0,
        accept_median_s=1.2,
        select_median_s=2.0,
        sigma=0.3,
        p_do_it=0.1,
        patience_s=2.0,
    )
    quiet_s = 5.0
    hungry_below = 0.5
    dying_below = 0.3
    encourage_idle_s = 15.0
    only_cancels = True

    need_delays = (6.0, 30.0, 20.0, 8.0)
    need_levels = (dying_below,)

    def judge(self, view: SessionView, p: ProposalView) -> Judgement:
        if view.t - self.room.spoke < self.quiet_s:
            return wrong("too soon after the last utterance")
        return super().judge(view, p)

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        room, t = self.room, view.t
        if target is None:  # draw attention
            if subject not in view.board.alive or subject not in view.animals:
                return wrong("not a living animal")
            if view.board.energies[subject] >= 0.4:
                return wrong("not in trouble")
            if room.child_on(subject, t, 10.0):
                return wrong("the child has seen it")
        else:
            if subject not in view.board.alive:
                return wrong("dead")
            fault = self.food_fault(view, subject, target, dead="dead", beside=False)
            if fault is not None:
                return fault
            if view.board.energies[subject] >= self.hungry_below:
                return wrong("not hungry")
            if room.beside(view, subject, target):
                return wrong("already beside its food")
            if room.child_on(subject, t, 5.0):
                return wrong("the child is on it")
        if room.since_hint(subject, t) < 20.0:
            return wrong("hinted already")
        if target is None:
            return yes("an animal in trouble")
        return yes("a hungry animal, far from its food")

    def judge_move_away(self, view: SessionView, subject: str, target: str) -> Judgement:
        threatened = target in view.board.alive and self.web.can_eat(target, subject)
        if (
            subject in view.board.alive
            and threatened
            and self.room.gap(view, subject, target) < 0.08
        ):
            return yes("saved from a predator")
        return wrong("a pointless move")

    def judge_praise(self, view: SessionView) -> Judgement:
        if self.room.unpraised_feed(view.t, 2.5) is not None:
            return yes("a fresh feed")
        return wrong("nothing to praise")

    def judge_reminder(self, view: SessionView) -> Judgement:
        fresh = self.room.unanswered_fail(view.t, 3.0) is not None
        if fresh and self.room.quiet_for("remind_rules", view.t) >= 30.0:
            return yes("a fresh mistake")
        return wrong("no fresh mistake")

    def need(self, view: SessionView) -> Need | None:
        room, t = self.room, view.t
        fail = room.unanswered_fail(t, 6.0)
        if fail is not None and len(room.fails) >= 2 and room.quiet_for("remind_rules", t) >= 30.0:
            return Need("remind_rules", (), stamp=fail)
        for animal in room.needy(view, self.dying_below, unhinted_s=20.0, untouched_s=8.0):
            food = room.nearest(view, animal, room.foods_apart(view, animal))
            if food is not None:
                return room.hint_need("move_to", animal, food)
        return None


class Slow(TeacherBot):
    """Judges reasonably, reacts like a busy person.

    Its judgement: a move towards a living item the animal eats is good once the animal is under 0.6
    energy and not already beside it (wrong food or a dead item: cancel; too early: not now);
    attention to a hungry animal the child is not handling; praise within 5 s of any feed, at most
    every 10 s; a reminder within 5 s of a mistake; encouragement after 10 s without a move. Moving
    animals away is never wanted. Its timing is the real teacher's, with lapses: it misses 15% of
    proposals, and one reaction in five is held up by an exponential delay (mean 1.2 s), so that
    about a tenth of its refusals arrive after the 2 s window; it taps the reason of only half
    of its refusals.
    """

    timing = Timing(
        refuse_median_s=1.11,
        accept_median_s=1.16,
        select_median_s=3.0,
        sigma=0.255,
        p_do_it=0.2,
        attention=0.85,
        lapse=0.2,
        lapse_mean_s=1.2,
        patience_s=3.0,
        initiative=0.6,
        explains=0.5,
    )
    encourage_idle_s = 10.0

    need_delays = (20.0, 10.0)
    need_levels = (0.45,)

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        room, t = self.room, view.t
        if target is None:  # draw attention
            if subject not in view.board.alive or subject not in view.animals:
                return wrong("not a living animal")
            if view.board.energies[subject] >= 0.5:
                return not_now("not hungry")
            if room.child_on(subject, t, 5.0):
                return not_now("the child is on it")
            return yes("a hungry animal")
        if subject not in view.board.alive:
            return wrong("dead")
        fault = self.food_fault(view, subject, target, dead="dead")
        if fault is not None:
            return fault
        if view.board.energies[subject] >= 0.6:
            return not_now("not hungry yet")
        return yes("a hungry animal")

    def judge_praise(self, view: SessionView) -> Judgement:
        feed = self.room.last_feed()  # any feed of the last 5 s, even one already praised
        if feed is not None and view.t - feed[0] <= 5.0:
            if self.room.quiet_for("congratulate", view.t) >= 10.0:
                return yes("a feed")
            return not_now("praised recently")
        return not_now("nothing to praise")

    def judge_reminder(self, view: SessionView) -> Judgement:
        if self.room.unanswered_fail(view.t, 5.0) is not None:
            return yes("a mistake")
        return not_now("no mistake")

    def need(self, view: SessionView) -> Need | None:
        room, t = self.room, view.t
        for animal in room.needy(view, 0.45, unhinted_s=20.0, untouched_s=10.0):
            food = room.food_to_show(view, animal)
            if food is not None:
                return room.hint_need("move_close", animal, food)
        if room.idle(t) >= 20.0:
            return room.encourage_need()
        return None


class Patient(TeacherBot):
    """Waits until the child has had a go.

    The real teacher's wish: "wait until the child moves first". While the child is playing (it
    moved an animal in the last 6 s) a hint is *not now*, unless the animal is about to die (under
    0.3 energy); a hint is welcome for a hungry animal (under 0.6) once the child has paused, towards
    a living item it eats and is not already beside. It praises a feed within 3 s unless the robot
    spoke in the last 8 s, reminds the rules only after two mistakes within 20 s, and encourages a
    child idle for 12 s. It says no mostly with *Not now*, keeping *Cancel* for the wrong food or a
    dead item. Its own actions come late: attention to the hungriest animal once the child has been
    idle for 8 s, encouragement after 15 s.
    """

    timing = Timing(
        refuse_median_s=1.3,
        accept_median_s=1.3,
        select_median_s=2.5,
        sigma=0.25,
        p_do_it=0.1,
        attention=0.95,
        patience_s=3.5,
    )
    playing_s = 6.0
    encourage_idle_s = 12.0

    need_delays = (8.0, 15.0)
    need_levels = (0.6,)

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        room = self.room
        if subject not in view.board.alive or subject not in view.animals:
            return wrong("not a living animal")
        if target is not None:
            fault = self.food_fault(view, subject, target)
            if fault is not None:
                return fault
        energy = view.board.energies[subject]
        if energy < 0.3:
            return yes("about to die")
        if room.idle(view.t) < self.playing_s:
            return not_now("the child is playing")
        if energy >= 0.6:
            return not_now("not hungry")
        return yes("the child paused, the animal is hungry")

    def judge_praise(self, view: SessionView) -> Judgement:
        if self.room.unpraised_feed(view.t, 3.0) is None:
            return not_now("nothing to praise")
        if view.t - self.room.spoke < 8.0:
            return not_now("the robot just spoke")
        return yes("a feed")

    def judge_reminder(self, view: SessionView) -> Judgement:
        recent = [f for f in self.room.fails if view.t - f <= 20.0]
        if len(recent) >= 2 and not self.room.said_since("remind_rules", recent[0]):
            return yes("repeated mistakes")
        return not_now("let the child find out")

    def need(self, view: SessionView) -> Need | None:
        room, t = self.room, view.t
        idle = room.idle(t)
        if idle < 8.0:
            return None
        hungry = room.needy(view, 0.6, unhinted_s=15.0)
        if hungry:
            return room.hint_need("draw_attention", hungry[0])
        if idle >= 15.0:
            return room.encourage_need()
        return None


class Guardian(TeacherBot):
    """Looks after every animal on the board, the prey as much as the hungry.

    Two concerns of its own: **never offer a weak animal as food** (a hint that brings an animal
    to a prey animal under 0.35 energy is wrong: being eaten costs the prey 0.25 and would leave it
    dying, and three deaths end the round), and **the neediest first** (a hint about an animal
    while another living animal the child is not moving has at least 0.25 less energy is not now).
    Otherwise a hint is welcome for an animal under 0.6 energy towards a living food it is not
    beside, unless the child moved it in the last 4 s or the robot hinted about it in the last
    10 s; attention to an animal under 0.5 energy that the child has not moved for 6 s; praise within
    4 s of a feed, at most every 12 s; a reminder within 4 s of a mistake, at most every 20 s;
    encouragement for a child idle for 12 s, at most every 20 s. When the robot stays quiet it
    praises a fresh feed, and brings the hungriest animal the child has left alone for 8 s close to a
    food that is not a weak prey. Cancelling a hint for a weak prey, it taps the prey half the
    time.
    """

    timing = Timing(
        refuse_median_s=1.2,
        accept_median_s=1.2,
        select_median_s=2.2,
        sigma=0.25,
        p_do_it=0.2,
        attention=0.95,
        patience_s=2.5,
        initiative=0.9,
        explains=0.8,
        marks=0.5,
    )
    weak_prey = 0.35
    """A prey animal under this energy must not be offered as food."""
    neediest_gap = 0.25
    """Another animal this much hungrier comes first."""
    encourage_idle_s = 12.0
    encourage_every_s = 20.0

    need_delays = (3.0, 12.0, 8.0, 15.0, 20.0)
    need_levels = (0.5, weak_prey)

    def weak(self, view: SessionView, food: str) -> bool:
        return food in view.animals and view.board.energies[food] < self.weak_prey

    def neediest(self, view: SessionView, subject: str) -> str | None:
        """A living animal the child is not moving that has ``neediest_gap`` less energy than
        ``subject`` (the hungriest such; None: ``subject`` may go first)."""
        t = view.t
        others = [
            a
            for a in view.animals
            if a != subject
            and a in view.board.alive
            and not self.room.child_on(a, t, 4.0)
            and view.board.energies[a] <= view.board.energies[subject] - self.neediest_gap
        ]
        return min(others, key=lambda a: view.board.energies[a]) if others else None

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        room, t = self.room, view.t
        if subject not in view.board.alive or subject not in view.animals:
            return wrong("not a living animal")
        if target is not None:
            fault = self.food_fault(view, subject, target)
            if fault is not None:
                return fault
            if self.weak(view, target):
                return wrong("feeding it would kill a weak prey", (target,))
        if self.neediest(view, subject) is not None:
            return not_now("another animal needs it more")
        if room.child_on(subject, t, 4.0):
            return not_now("the child is on it")
        if target is None:
            if view.board.energies[subject] >= 0.5:
                return not_now("not hungry")
            if room.child_on(subject, t, 6.0):
                return not_now("the child has seen it")
        elif view.board.energies[subject] >= 0.6:
            return not_now("not hungry")
        if room.since_hint(subject, t) < 10.0:
            return not_now("just hinted")
        return yes("a hungry animal")

    def judge_praise(self, view: SessionView) -> Judgement:
        if self.room.unpraised_feed(view.t, 4.0) is None:
            return not_now("nothing to praise")
        if self.room.quiet_for("congratulate", view.t) < 12.0:
            return not_now("praised recently")
        return yes("a feed")

    def judge_reminder(self, view: SessionView) -> Judgement:
        if self.room.unanswered_fail(view.t, 4.0) is None:
            return not_now("no mistake to answer")
        if self.room.quiet_for("remind_rules", view.t) < 20.0:
            return not_now("reminded recently")
        return yes("a fresh mistake")

    def need(self, view: SessionView) -> Need | None:
        room, t = self.room, view.t
        feed = room.unpraised_feed(t, 3.0)
        if feed is not None and room.quiet_for("congratulate", t) >= 12.0:
            return Need("congratulate", (), stamp=feed[0])
        for animal in room.needy(view, 0.5, unhinted_s=12.0, untouched_s=8.0):
            foods = [f for f in room.foods_apart(view, animal) if not self.weak(view, f)]
            food = room.nearest(view, animal, foods)
            if food is not None:
                return room.hint_need("move_close", animal, food)
        if room.idle(t) >= 15.0 and room.quiet_for("encourage", t) >= 20.0:
            return room.encourage_need()
        return None


class Attentive(TeacherBot):
    """Speaks to a child who is listening, and keeps a sense of occasion.

    Two concerns of its own: **nothing said while the child looks away** (while the child's gaze
    is away from the game, anything but drawing attention is not now: the words would be lost, and
    drawing attention is what brings the child back), and **no cheering right after a death**
    (praise or encouragement within 6 s of an animal dying is wrong). Otherwise a hint is welcome
    for an animal under 0.55 energy towards a living food it is not beside, unless the child moved
    it in the last 4 s or the robot hinted about it in the last 12 s; attention to an animal under
    0.55 energy, or to any animal while the child looks away; praise within 3 s of a feed, at most
    every 10 s; a reminder within 4 s of a mistake, at most every 15 s; encouragement for a child
    idle for 10 s, at most every 20 s. When the robot stays quiet it draws attention to the
    hungriest animal once the child has looked away, reminds the rules after a mistake, and brings a
    hungry animal the child left alone for 10 s close to its food. Saying not now because the child
    looks away, it taps the child's gaze icon 60% of the time.
    """

    timing = Timing(
        refuse_median_s=1.0,
        accept_median_s=1.1,
        select_median_s=1.8,
        sigma=0.25,
        p_do_it=0.3,
        attention=0.97,
        patience_s=2.0,
        explains=0.7,
        marks=0.6,
    )
    mourning_s = 6.0
    """No cheering this long after an animal died."""
    encourage_idle_s = 10.0
    encourage_every_s = 20.0

    need_delays = (10.0, 3.0, 15.0)
    need_levels = (1.0, 0.45)

    def away(self, view: SessionView) -> bool:
        return view.child_gaze == "away"

    def judge(self, view: SessionView, p: ProposalView) -> Judgement:
        head = ActionKey.parse(p.action).kind
        if self.away(view) and head != "draw_attention":
            return not_now("the child is looking away", (GAZE,))
        if head in ("congratulate", "encourage"):
            death = self.room.last_death()
            if death is not None and view.t - death < self.mourning_s:
                return wrong("an animal just died")
        return super().judge(view, p)

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        room, t = self.room, view.t
        if subject not in view.board.alive or subject not in view.animals:
            return wrong("not a living animal")
        if target is None and self.away(view):
            return yes("brings the child back")
        if target is not None:
            fault = self.food_fault(view, subject, target)
            if fault is not None:
                return fault
        if room.child_on(subject, t, 4.0):
            return not_now("the child is on it")
        if view.board.energies[subject] >= 0.55:
            return not_now("not hungry")
        if room.since_hint(subject, t) < 12.0:
            return not_now("just hinted")
        return yes("a hungry animal")

    def judge_praise(self, view: SessionView) -> Judgement:
        if self.room.unpraised_feed(view.t, 3.0) is None:
            return not_now("nothing to praise")
        if self.room.quiet_for("congratulate", view.t) < 10.0:
            return not_now("praised recently")
        return yes("a feed")

    def judge_reminder(self, view: SessionView) -> Judgement:
        if self.room.unanswered_fail(view.t, 4.0) is None:
            return not_now("no mistake to answer")
        if self.room.quiet_for("remind_rules", view.t) < 15.0:
            return not_now("reminded recently")
        return yes("a fresh mistake")

    def need(self, view: SessionView) -> Need | None:
        room, t = self.room, view.t
        if self.away(view):
            hungry = room.needy(view, 1.0, unhinted_s=10.0)
            if hungry:
                return room.hint_need("draw_attention", hungry[0])
            return None
        fail = room.unanswered_fail(t, 3.0)
        if fail is not None and room.quiet_for("remind_rules", t) >= 15.0:
            return Need("remind_rules", (), stamp=fail)
        for animal in room.needy(view, 0.45, unhinted_s=15.0, untouched_s=10.0):
            food = room.food_to_show(view, animal)
            if food is not None:
                return room.hint_need("move_close", animal, food)
        return None


class Sparing(TeacherBot):
    """Lets the child do the playing: the robot nudges, it neither carries nor chatters.

    Two concerns of its own: **the robot has talked a lot just now** (once the robot has said three
    things in the last 20 s, anything more is not now, whatever it is), and **no long carries** (a
    move that would carry an animal more than 0.35 board widths to its food is wrong: the child
    should bring it there, and drawing attention to the animal says as much). Otherwise a hint is
    welcome for an animal under 0.5 energy towards a living food it is not beside, unless the child
    moved it in the last 5 s or the robot hinted about it in the last 15 s; attention to an animal
    under 0.45 energy that the child has not moved for 8 s; praise within 4 s of a feed, at most
    every 8 s; a reminder within 4 s of a mistake, at most every 20 s; encouragement for a child idle
    for 15 s, at most every 30 s. When the robot stays quiet it draws attention to the hungriest
    animal the child has left alone for 10 s, or moves it close to a food within reach, and
    encourages a child idle for 20 s. It reacts like a person with a lot to watch: it misses a
    tenth of the proposals and one reaction in ten is held up.
    """

    timing = Timing(
        refuse_median_s=1.3,
        accept_median_s=1.3,
        select_median_s=2.5,
        sigma=0.3,
        p_do_it=0.1,
        attention=0.9,
        lapse=0.1,
        lapse_mean_s=1.0,
        patience_s=3.0,
        initiative=0.8,
        explains=0.6,
    )
    talk_limit = 3
    """Things said in :attr:`talk_window_s` after which the robot should keep quiet."""
    talk_window_s = 20.0
    carry_limit = 0.35
    """The longest carry (gap to the food, board units) a hint may make."""
    encourage_idle_s = 15.0
    encourage_every_s = 30.0

    need_delays = (15.0, 10.0, 20.0, 30.0)
    need_levels = (0.45,)

    def judge(self, view: SessionView, p: ProposalView) -> Judgement:
        if self.room.said_within(view.t, self.talk_window_s) >= self.talk_limit:
            return not_now("the robot has talked a lot just now")
        return super().judge(view, p)

    def judge_hint(self, view: SessionView, subject: str, target: str | None) -> Judgement:
        room, t = self.room, view.t
        if subject not in view.board.alive or subject not in view.animals:
            return wrong("not a living animal")
        if target is not None:
            fault = self.food_fault(view, subject, target)
            if fault is not None:
                return fault
            if room.gap(view, subject, target) > self.carry_limit:
                return wrong("too far to carry it")
        if room.child_on(subject, t, 5.0):
            return not_now("the child is on it")
        if target is None:
            if view.board.energies[subject] >= 0.45:
                return not_now("not hungry")
            if room.child_on(subject, t, 8.0):
                return not_now("the child has seen it")
        elif view.board.energies[subject] >= 0.5:
            return not_now("not hungry")
        if room.since_hint(subject, t) < 15.0:
            return not_now("just hinted")
        return yes("a hungry animal")

    def judge_praise(self, view: SessionView) -> Judgement:
        if self.room.unpraised_feed(view.t, 4.0) is None:
            return not_now("nothing to praise")
        if self.room.quiet_for("congratulate", view.t) < 8.0:
            return not_now("praised recently")
        return yes("a feed")

    def judge_reminder(self, view: SessionView) -> Judgement:
        if self.room.unanswered_fail(view.t, 4.0) is None:
            return not_now("no mistake to answer")
        if self.room.quiet_for("remind_rules", view.t) < 20.0:
            return not_now("reminded recently")
        return yes("a fresh mistake")

    def need(self, view: SessionView) -> Need | None:
        room, t = self.room, view.t
        for animal in room.needy(view, 0.45, unhinted_s=15.0, untouched_s=10.0):
            food = room.nearest(view, animal, room.foods_apart(view, animal))
            if food is not None and room.gap(view, animal, food) <= self.carry_limit:
                return room.hint_need("move_close", animal, food)
            return room.hint_need("draw_attention", animal)
        if room.idle(t) >= 20.0 and room.quiet_for("encourage", t) >= 30.0:
            return room.encourage_need()
        return None


#: The teacher bots of this module by profile name (registered in :data:`supervisor_ui.bot.PROFILES`).
TEACHERS: dict[str, type[TeacherBot]] = {
    "hinter": Hinter,
    "strict": Strict,
    "slow": Slow,
    "patient": Patient,
    "guardian": Guardian,
    "attentive": Attentive,
    "sparing": Sparing,
}
