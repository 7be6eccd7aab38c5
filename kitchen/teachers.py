"""Simulated teachers for Sophie's Kitchen: an expert and non-experts, one model for both methods.

A teacher knows the recipe: it judges an action *right* when it is on a shortest way to success
(:func:`~kitchen.world.optimal_actions`), which is what seed 000's expert did ("a strictly optimal
strategy"). Two parameters, named as in Griffith et al. (2013), which seed 004 cites with the values
they used (consistency 0.55, 0.8, 1.0; likelihood 0.5, 1.0), make it fallible:

* **likelihood** L: the chance it acts in a window where it means to (rewards an action, guides,
  corrects a proposal);
* **consistency** C: the chance a judgement is right (an action's worth, the object it taps).

and a **reaction time** per input, log-normal. The expert's is the only one measured in the seeds:
the Sandtray study's teacher answered a proposal a median 1.11 s after it (10th-90th percentile
0.80-1.54 s), so median 1.11 s, sigma 0.255. Nothing in the seeds measures non-experts; their
defaults are stated assumptions, not fitted to any result: C 0.8 and L 0.5 (Griffith's middle
values), reactions a median 1.5 s, sigma 0.35 (about one in seven over SPARC's 2 s window).

The same teacher behaves the same way under both methods:

* **SPARC**: a proposal it judges wrong is corrected (with likelihood L) by tapping the target of an
  action it judges right; one it judges right is left to run.
* **Interactive RL**: after each action it rewards it (likelihood L) +1 if judged right, -1 if not;
  and it guides (likelihood L) when a right action can be guided (an object where Sophie is), one
  reaction time after its reward. Moves cannot be guided: the robot finds them by itself.

It stops teaching when it thinks Sophie is ready: after the first teaching episode that reached the
cake (seed 000's expert: its SPARC teaching time, 0.60 min, is about one episode), or at the
25-minute limit. A *careful* teacher first wants to see Sophie bake it without being commanded or
guided in the whole episode; seed 000 (6.3.3) reports that 37.5% of its participants did so with
SPARC, so that is the non-experts' ``careful_share`` (under both methods: one model of a person).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from kitchen.session import Input, KitchenView, Ready, Reward, Tap
from kitchen.world import (
    OBJECTS,
    TARGETS,
    action_for,
    available,
    guidance_for,
    optimal_actions,
    target_of,
)


@dataclass(frozen=True)
class TeacherProfile:
    name: str
    likelihood: float
    """L: chance of acting in a window where the teacher means to."""
    consistency: float
    """C: chance that a judgement (right/wrong action, which object) is correct."""
    reaction_median_s: float
    reaction_sigma: float
    """Log-normal spread of the reaction time (sigma of its logarithm)."""
    careful_share: float = 0.0
    """Chance that this teacher waits for a success without commands or guidance before stopping."""
    description: str = ""

    def __post_init__(self) -> None:
        for name in ("likelihood", "consistency", "careful_share"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v}")
        if self.reaction_median_s <= 0 or self.reaction_sigma < 0:
            raise ValueError("reaction_median_s must be positive and reaction_sigma >= 0")


PROFILES: dict[str, TeacherProfile] = {
    "expert": TeacherProfile(
        "expert", likelihood=1.0, consistency=1.0, reaction_median_s=1.11, reaction_sigma=0.255,
        description="knows the shortest recipe, always acts, reacts like the Sandtray study's teacher",
    ),
    "non-expert": TeacherProfile(
        "non-expert", likelihood=0.5, consistency=0.8, reaction_median_s=1.5, reaction_sigma=0.35,
        careful_share=0.375,
        description="right 80% of the time, acts half the times it means to, sometimes too slow",
    ),
}  # fmt: skip


class SimulatedTeacher:
    """A :class:`~kitchen.session.Teacher` that decides, when a window opens, what it will do in it
    and when; its inputs arrive one reaction time later, and late ones are refused by the session."""

    def __init__(self, profile: TeacherProfile, rng: np.random.Generator) -> None:
        self.profile = profile
        self.rng = rng
        self._window: int | None = None
        self._planned: list[tuple[float, Input]] = []
        self.careful = bool(rng.random() < profile.careful_share)
        self._aided = False
        self.ready = False
        """Whether it now thinks Sophie is ready."""
        self._ready_sent = False

    @property
    def attending(self) -> bool:
        return True

    def observe(self, event: Mapping[str, Any]) -> None:
        kind = event["type"]
        if kind == "episode_start":
            self._aided = False
        elif kind == "input" and event["result"] == "accepted":
            self._aided = self._aided or event["kind"] in ("command", "guidance")
        elif kind == "episode_end" and event["outcome"] == "success":
            self.ready = self.ready or not (self.careful and self._aided)

    def poll(self, view: KitchenView) -> Sequence[Input]:
        if view.phase != "teaching":
            return ()
        w = view.window
        if self.ready and not self._ready_sent:
            self._ready_sent = True
            self._planned.clear()
            return (Ready(),)
        if w is not None and w.id != self._window:
            self._window = w.id
            self._planned = self._plan(view)
        due = [inp for at, inp in self._planned if at <= view.t + 1e-9]
        self._planned = [(at, inp) for at, inp in self._planned if at > view.t + 1e-9]
        return due

    # ------------------------------------------------------------------------ decisions
    def _chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def _reaction(self) -> float:
        p = self.profile
        return float(p.reaction_median_s * np.exp(p.reaction_sigma * self.rng.standard_normal()))

    def _judge_right(self, s: Any, action: str) -> bool:
        right = action in optimal_actions(s)
        return right if self._chance(self.profile.consistency) else not right

    def _pick_target(self, view: KitchenView, *, guidance: bool) -> str | None:
        """The target of an action judged right, or (1 - C) a wrong one the input can ask for."""
        s = view.state
        ask = guidance_for if guidance else action_for
        right = [
            target_of(s, a)
            for a in optimal_actions(s)
            if ask(s, target_of(s, a)) == a  # guidance cannot ask for every action
        ]
        pool = [t for t in (OBJECTS if guidance else TARGETS) if ask(s, t) is not None]
        wrong = [t for t in pool if ask(s, t) not in optimal_actions(s)]
        choices = right if self._chance(self.profile.consistency) else wrong
        if not choices:
            return None
        return str(choices[int(self.rng.integers(len(choices)))])

    def _plan(self, view: KitchenView) -> list[tuple[float, Input]]:
        w = view.window
        assert w is not None
        s = view.state
        L = self.profile.likelihood
        plan: list[tuple[float, Input]] = []
        at = w.opened_at
        if view.method == "sparc":
            if w.proposal is not None and not self._judge_right(s, w.proposal) and self._chance(L):
                target = self._pick_target(view, guidance=False)
                if target is not None:
                    plan.append((at + self._reaction(), Tap(target, w.id)))
            return plan
        # Interactive RL: reward the last action, then guide the next
        if w.rewardable is not None and view.last is not None and self._chance(L):
            before, action, after = view.last
            right = (action in optimal_actions(before)) if after.outcome != "failure" else False
            if not self._chance(self.profile.consistency):
                right = not right
            at += self._reaction()
            plan.append((at, Reward(1.0 if right else -1.0, w.id)))
        if available(s) and self._chance(L):
            target = self._pick_target(view, guidance=True)
            if target is not None:
                plan.append((at + self._reaction(), Tap(target, w.id)))
        return plan


def teacher(name: str | TeacherProfile, seed: int) -> SimulatedTeacher:
    """A simulated teacher (a profile or a name of :data:`PROFILES`) for session ``seed``, with a
    generator of its own, apart from the robot's."""
    if isinstance(name, str) and name not in PROFILES:
        raise ValueError(f"unknown teacher {name!r}; allowed: {', '.join(PROFILES)}")
    profile = PROFILES[name] if isinstance(name, str) else name
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(2)[1])
    return SimulatedTeacher(profile, rng)
