"""Sophie's Kitchen: the deterministic MDP in which Sophie, a virtual robot, learns to bake a cake.

The world of Thomaz and Breazeal (2008) as seed 000 (section 4.1) and seed 001 describe it. Where
they leave a rule open, the choice made here is listed in ``docs/kitchen.md``; the rules below are the
whole world, and everything else (learners, teachers, the web page) only calls :class:`Kitchen`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, replace
from functools import cache
from typing import Any, Literal

LOCATIONS: tuple[str, ...] = ("shelf", "table", "oven")
"""Left to right: ``move_left`` goes towards the shelf, ``move_right`` towards the oven."""
OBJECTS: tuple[str, ...] = ("flour", "eggs", "spoon", "bowl", "tray")
INGREDIENTS: tuple[str, ...] = ("flour", "eggs")
CONTAINERS: tuple[str, ...] = ("bowl", "tray")
TARGETS: tuple[str, ...] = OBJECTS + LOCATIONS
"""Everything a teacher can point at or a robot can look at."""
WORK_SURFACE = "table"
"""Ingredients, mixing and pouring happen on the table (see ``docs/kitchen.md``)."""

ACTIONS: tuple[str, ...] = (
    "move_left",
    "move_right",
    *(f"pick_up:{o}" for o in OBJECTS),
    "drop",
    *(f"use:{c}" for c in CONTAINERS),
)
"""The action catalogue: move, pick up an object, drop what is held, use what is held on a container."""

STEPS: tuple[str, ...] = (
    "put the bowl on the table",
    "add one ingredient to the bowl",
    "add the other ingredient",
    "mix with the spoon to make batter",
    "pour the batter into the tray",
    "put the tray in the oven",
)
"""The six steps of the recipe; the performance of a test run is how many of them it reached."""

STEP_REWARD = -0.04
SUCCESS_REWARD = 1.0
FAILURE_REWARD = -1.0

Outcome = Literal["success", "failure"]
Bowl = Literal["empty", "flour", "eggs", "flour+eggs", "batter"]
Tray = Literal["empty", "batter"]


@dataclass(frozen=True)
class KitchenState:
    """Everything that can change: hashable, so it is a key of a Q-table as it is."""

    robot: str
    """The robot's location."""
    held: str | None
    """The object in the robot's hand."""
    places: tuple[str, ...]
    """Per object of :data:`OBJECTS`: a location, or ``"held"``."""
    bowl: Bowl
    tray: Tray
    outcome: Outcome | None = None
    """Set in the absorbing states only."""
    failure: str | None = None
    """Why a failure state failed (e.g. ``"spoon in the oven"``)."""

    def where(self, obj: str) -> str:
        return self.places[OBJECTS.index(obj)]

    def at_robot(self, obj: str) -> bool:
        """Whether ``obj`` is where the robot is (in its hand counts)."""
        where = self.where(obj)
        return where == "held" or where == self.robot

    @property
    def terminal(self) -> bool:
        return self.outcome is not None

    @property
    def progress(self) -> int:
        """How many of the six :data:`STEPS` this state shows done (0-6)."""
        if self.outcome == "success":
            return 6
        if self.tray == "batter":
            return 5
        if self.bowl == "batter":
            return 4
        if self.bowl == "flour+eggs":
            return 3
        if self.bowl in INGREDIENTS:
            return 2
        return 1 if self.where("bowl") == WORK_SURFACE else 0

    def key(self) -> str:
        """A short stable text for logs, e.g. ``shelf|-|SSSSS|empty|empty``."""
        places = "".join("H" if p == "held" else p[0].upper() for p in self.places)
        end = f"|{self.outcome}:{self.failure}" if self.outcome == "failure" else ""
        end = "|success" if self.outcome == "success" else end
        return f"{self.robot}|{self.held or '-'}|{places}|{self.bowl}|{self.tray}{end}"


INITIAL_STATE = KitchenState(
    robot="shelf", held=None, places=("shelf",) * len(OBJECTS), bowl="empty", tray="empty"
)
"""Sophie at the shelf with every object on it, bowl and tray empty."""


def _with_place(s: KitchenState, obj: str, where: str, **changes: Any) -> KitchenState:
    places = list(s.places)
    places[OBJECTS.index(obj)] = where
    return replace(s, places=tuple(places), **changes)


def available(s: KitchenState) -> tuple[str, ...]:
    """The actions that do something in ``s``, in catalogue order (none in an absorbing state)."""
    if s.terminal:
        return ()
    out: list[str] = []
    i = LOCATIONS.index(s.robot)
    if i > 0:
        out.append("move_left")
    if i < len(LOCATIONS) - 1:
        out.append("move_right")
    if s.held is None:
        out += [f"pick_up:{o}" for o in OBJECTS if s.where(o) == s.robot]
    else:
        out.append("drop")
        if s.robot == WORK_SURFACE:
            if s.held in INGREDIENTS and s.where("bowl") == s.robot:
                if s.bowl == "empty" or (s.bowl in INGREDIENTS and s.bowl != s.held):
                    out.append("use:bowl")
            elif s.held == "spoon" and s.where("bowl") == s.robot and s.bowl == "flour+eggs":
                out.append("use:bowl")
            elif (
                s.held == "bowl"
                and s.where("tray") == s.robot
                and s.bowl != "empty"
                and s.tray == "empty"
            ):
                out.append("use:tray")
    return tuple(out)


def transition(s: KitchenState, action: str) -> KitchenState:
    """The next state (deterministic). ``action`` must be :func:`available` in ``s``."""
    if action not in available(s):
        raise ValueError(
            f"action {action!r} is not available in {s.key()}; available: {', '.join(available(s)) or 'none'}"
        )
    i = LOCATIONS.index(s.robot)
    if action == "move_left":
        return replace(s, robot=LOCATIONS[i - 1])
    if action == "move_right":
        return replace(s, robot=LOCATIONS[i + 1])
    if action.startswith("pick_up:"):
        obj = action.split(":", 1)[1]
        return _with_place(s, obj, "held", held=obj)
    held = s.held
    assert held is not None
    if action == "drop":
        dropped = _with_place(s, held, s.robot, held=None)
        if s.robot == "oven":
            if held == "tray" and s.tray == "batter":
                return replace(dropped, outcome="success")
            what = "the empty tray" if held == "tray" else f"the {held}"
            return replace(dropped, outcome="failure", failure=f"{what} in the oven")
        return dropped
    if action == "use:bowl":
        if held == "spoon":
            return replace(s, bowl="batter")
        return replace(s, bowl=held if s.bowl == "empty" else "flour+eggs")  # type: ignore[arg-type]
    # use:tray: pour the bowl into the tray
    if s.bowl != "batter":
        return replace(
            s, bowl="empty", outcome="failure", failure=f"unmixed {s.bowl} poured into the tray"
        )
    return replace(s, bowl="empty", tray="batter")


def reward_of(s_next: KitchenState) -> float:
    """The environment's reward for arriving in ``s_next``."""
    if s_next.outcome == "success":
        return SUCCESS_REWARD
    if s_next.outcome == "failure":
        return FAILURE_REWARD
    return STEP_REWARD


# ------------------------------------------------------------------------ what actions point at
def target_of(s: KitchenState, action: str) -> str:
    """The object or location an action concerns: where the robot looks to show it, and what a
    teacher taps to ask for it (moves: the next location; drop: the robot's location)."""
    i = LOCATIONS.index(s.robot)
    if action == "move_left":
        return LOCATIONS[i - 1]
    if action == "move_right":
        return LOCATIONS[i + 1]
    if action == "drop":
        return s.robot
    return action.split(":", 1)[1]


def action_for(s: KitchenState, target: str) -> str | None:
    """The one action a tap on ``target`` asks for in ``s``, or None if it asks for nothing.

    A location asks to move towards it (or, for the robot's own location, to drop what it holds); an
    object asks to drop it if held, to pick it up if the hand is free, or to use the held object on
    it. Every available action is asked for by tapping its :func:`target_of` (a test checks it)."""
    if target not in TARGETS:
        raise ValueError(f"unknown target {target!r}; allowed: {', '.join(TARGETS)}")
    acts = available(s)
    if target in LOCATIONS:
        j, i = LOCATIONS.index(target), LOCATIONS.index(s.robot)
        a = "move_left" if j < i else "move_right" if j > i else "drop"
    elif target == s.held:
        a = "drop"
    elif s.held is None:
        a = f"pick_up:{target}"
    else:
        a = f"use:{target}"
    return a if a in acts else None


def guidance_for(s: KitchenState, target: str) -> str | None:
    """Interactive RL's guidance: only objects where the robot is count (seed 000, 4.2.1: a click on
    objects in other locations has no effect, and locations are not covered)."""
    if target not in TARGETS:
        raise ValueError(f"unknown target {target!r}; allowed: {', '.join(TARGETS)}")
    if target in LOCATIONS or not s.at_robot(target):
        return None
    return action_for(s, target)


def sentence(s: KitchenState, action: str) -> str:
    """What an action does, in words, in state ``s`` (for the page and the log)."""
    if action in ("move_left", "move_right"):
        return f"go to the {target_of(s, action)}"
    if action.startswith("pick_up:"):
        return f"pick up the {action.split(':', 1)[1]}"
    if action == "drop":
        where = "into the oven" if s.robot == "oven" else f"on the {s.robot}"
        return f"put the {s.held} {where}"
    if action == "use:tray":
        return "pour the bowl into the tray"
    if s.held == "spoon":
        return "mix the bowl with the spoon"
    return f"pour the {s.held} into the bowl"


UNDO: dict[str, str] = {"move_left": "move_right", "move_right": "move_left"}


def undo_of(s_before: KitchenState, action: str, s_after: KitchenState) -> str | None:
    """The action that cancels ``action`` (Interactive RL's undo after a negative reward), if any:
    moves undo each other, a drop is undone by picking the object up again and a pick-up by dropping
    it where it was; using an object cannot be undone."""
    if s_after.terminal:
        return None
    if action in UNDO:
        undo = UNDO[action]
    elif action.startswith("pick_up:"):
        undo = "drop"
    elif action == "drop" and s_before.held is not None:
        undo = f"pick_up:{s_before.held}"
    else:
        return None
    return undo if undo in available(s_after) else None


# ------------------------------------------------------------------------ the whole graph
@cache
def reachable_states() -> tuple[KitchenState, ...]:
    """Every state reachable from the initial state (breadth first, absorbing states included)."""
    seen = {INITIAL_STATE: None}
    queue = deque([INITIAL_STATE])
    while queue:
        s = queue.popleft()
        for a in available(s):
            n = transition(s, a)
            if n not in seen:
                seen[n] = None
                queue.append(n)
    return tuple(seen)


@cache
def steps_to_success() -> dict[KitchenState, int]:
    """Per reachable non-failure state, the fewest actions that lead to success from it (states from
    which success cannot be reached are absent). What an expert teacher knows."""
    states = reachable_states()
    parents: dict[KitchenState, list[KitchenState]] = {s: [] for s in states}
    for s in states:
        for a in available(s):
            parents[transition(s, a)].append(s)
    dist = {s: 0 for s in states if s.outcome == "success"}
    queue = deque(dist)
    while queue:
        s = queue.popleft()
        for p in parents[s]:
            if p not in dist:
                dist[p] = dist[s] + 1
                queue.append(p)
    return dist


def optimal_actions(s: KitchenState) -> tuple[str, ...]:
    """The actions on a shortest path to success from ``s`` (empty if there is none)."""
    dist = steps_to_success()
    here = dist.get(s)
    if here is None or here == 0:
        return ()
    return tuple(a for a in available(s) if dist.get(transition(s, a)) == here - 1)


class Kitchen:
    """Sophie's Kitchen, a deterministic MDP in which a robot learns to bake a cake.

    ## Description
    Sophie stands in a kitchen with three locations in a row, the shelf, the table and the oven, and
    five objects, all on the shelf at first: flour, eggs, a spoon, a bowl and a tray. The cake needs
    six steps (:data:`STEPS`): the bowl on the table, one ingredient in it, the other, mixing them
    with the spoon into batter, pouring the batter into the tray, and the tray in the oven. Ingredients
    are added, mixed and poured on the table. The shortest way takes 28 actions, as seed 001 reports.

    ## Action Space
    Ten actions (:data:`ACTIONS`), of which only those :func:`available` in the state do something:
    ``move_left``/``move_right`` (to the next location, carrying what is held), ``pick_up:<object>``
    (an object at the robot's location, with a free hand), ``drop`` (the held object, at the robot's
    location; at the oven it goes into the oven), ``use:bowl`` (pour the held flour or eggs into the
    bowl, or mix the two with the held spoon) and ``use:tray`` (pour the held bowl into the tray).
    An action that is not available raises ``ValueError``.

    ## Observation Space
    A :class:`KitchenState`: the robot's location, the held object, each object's place, the bowl's
    contents (empty, flour, eggs, flour+eggs, batter) and the tray's (empty, batter). 4,184 states are
    reachable (:func:`reachable_states`), 824 of them absorbing (8 ways to fail, in many settings).

    ## Rewards
    -0.04 per step, +1 on success, -1 on failure.

    ## Episode End
    The episode ends (``terminated``) in an absorbing state: success, the tray with batter in the
    oven; or failure, anything else put in the oven (flour, eggs, spoon, bowl, the empty tray) or an
    unmixed bowl poured into the tray. Call :meth:`reset` to start again from the initial state; the
    world never truncates (the teaching session bounds time).

    ## Performance
    The performance of a test run is the number of steps (0-6) it reached: the highest
    :attr:`KitchenState.progress` of its states.

    ## Arguments
    None: the world is deterministic. ``reset(seed=...)`` is accepted for the Gymnasium convention
    and changes nothing.
    """

    actions = ACTIONS

    def __init__(self) -> None:
        self.state = INITIAL_STATE

    def reset(self, *, seed: int | None = None) -> tuple[KitchenState, dict[str, Any]]:
        self.state = INITIAL_STATE
        return self.state, {"progress": 0}

    def step(self, action: str) -> tuple[KitchenState, float, bool, bool, dict[str, Any]]:
        """Gymnasium's ``(state, reward, terminated, truncated, info)``; ``info`` holds ``progress``,
        ``outcome`` and ``failure``."""
        if self.state.terminal:
            raise ValueError("the episode is over (an absorbing state): call reset() first")
        s = transition(self.state, action)
        self.state = s
        info = {"progress": s.progress, "outcome": s.outcome, "failure": s.failure}
        return s, reward_of(s), s.terminal, False, info

    def available(self) -> tuple[str, ...]:
        return available(self.state)


def plan(s: KitchenState = INITIAL_STATE) -> Iterator[str]:
    """One shortest way to success from ``s`` (the first optimal action at each step)."""
    while not s.terminal:
        best = optimal_actions(s)
        if not best:
            return
        yield best[0]
        s = transition(s, best[0])
