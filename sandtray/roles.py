"""Action-relative ("role") states: what an action's own subject and target look like right now.

The study's state names items ("the eagle's energy", "the distance eagle-mouse"), so a hint taught
for the eagle and the mouse says nothing about the frog and the fly, and a partial state made of
the few always-on generic dimensions matches everything. Here every candidate action sees the world
from its own point of view: for ``move_close:X:Y`` the state speaks of *the moved animal* (X's
energy, how hungry it is among the living animals, how long since the child or the robot last
touched it), *its target* (is Y X's food, is it the nearest one, was it eaten this round) and the
moment (how long since the robot did this family of action, how much it said in the last 30 s,
how long since the child moved, fresh events). The learner's actions are *families* (every
``move_close`` binding is one action), so what a supervisor taught for one pair is offered for
another pair in the same situation, and a *Not now* for one pair holds the robot back for all of
them.

The robot knows the game's rules (the food web and the board), so bindings that make no sense
are never candidates: a move towards something the animal does not eat, away from something that
does not eat it, a move that would not move the animal, anything involving a dead item. Nobody is
asked about them and the learner is never rewarded for them.

This module knows the game; the learner (:mod:`partial_state`) does not: it sees vectors in [0, 1],
masks, family ids and rewards.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, get_args

import numpy as np

from partial_state import PartialStateLearner
from sandtray.actions import (
    DISTANCE_AWAY,
    GAP_CLOSE,
    ActionCatalogue,
    ActionKey,
    ActionKind,
    RobotAction,
)
from sandtray.ahead import Ahead, RolesAt, leading_silent
from sandtray.contract.events import AnyEvent, Executed, GameChanged, RoundStarted
from sandtray.features import GAZE, TIME_HORIZON_S, FeatureContext, time_since, time_since_one
from sandtray.foodweb import BOARD_HEIGHT, BOARD_WIDTH
from sandtray.game import SandtrayGame
from sandtray.modes import ItemMarks
from sandtray.perspective import Choice, Marked, replaced
from sandtray.reasons import REASON_MARKS, reason_of

#: The learner's actions: one per kind of robot action, whatever it is applied to.
FAMILIES: tuple[str, ...] = get_args(ActionKind)
#: A family's role dimensions: (name, role). Roles: ``subject`` (the animal the action is about),
#: ``target`` (what a move is relative to), ``generic`` (the moment), ``gaze`` (the child's gaze).
ROLE_FEATURES: tuple[tuple[str, str], ...] = (
    ("subject_energy", "subject"),
    ("subject_hunger", "subject"),  # 0 when fed (energy 0.9 or more), 1 when starving (0.3 or less)
    ("subject_hunger_rank", "subject"),  # 0: the hungriest living animal, 1: the most fed
    ("subject_since_child_touch", "subject"),
    ("subject_since_robot_help", "subject"),  # the robot last moved it or drew attention to it
    ("target_is_food", "target"),
    ("target_is_predator", "target"),
    ("target_energy", "target"),
    ("target_nearest_food", "target"),  # the subject's nearest living food
    ("target_eaten_this_round", "target"),  # the subject already ate this species this round
    ("distance", "target"),
    ("beside", "target"),  # subject and target (nearly) touch
    ("since_family", "generic"),  # since the robot last did an action of this family
    ("since_robot_spoke", "generic"),  # since the robot's last action of any kind
    ("robot_utterances_30s", "generic"),  # robot actions in the last 30 s, / 5
    ("since_child_action", "generic"),
    ("event_feeding", "generic"),
    ("event_death", "generic"),
    ("event_failed", "generic"),
    ("feeding_since_family", "generic"),  # an animal ate since the robot last did this family
    ("failure_since_family", "generic"),  # a failed interaction since then
    ("gaze_away", "gaze"),
)
ROLE_NAMES: tuple[str, ...] = tuple(n for n, _ in ROLE_FEATURES)
_HINTS = ("move_to", "move_close")

#: What each family's judgement can rest on: the partial state of its instances unless the
#: supervisor marks something else. Small on purpose: similarity is a mean over the mask, so every
#: dimension that cannot matter dilutes the ones that do.
DEFAULT_MASKS: dict[str, tuple[str, ...]] = {
    # A hint: is the animal hungry, did the robot just help it, how long since the last hint, and
    # is the target the nearest food or a link not shown yet. Rank, the child's touches and the
    # robot's talk made the hunger a fifth of the mean at best; with them, a hint taught for a
    # hungry animal stayed the nearest instance of a fed one.
    "move_to": (
        "subject_hunger",
        "subject_since_robot_help",
        "target_nearest_food",
        "target_eaten_this_round",
        "since_family",
    ),
    "move_away": (
        "subject_energy",
        "subject_since_robot_help",
        "distance",
        "since_family",
        "robot_utterances_30s",
        "event_failed",
    ),
    "draw_attention": (
        "subject_hunger",
        "subject_hunger_rank",
        "subject_since_child_touch",
        "subject_since_robot_help",
        "since_family",
        "robot_utterances_30s",
        "gaze_away",
    ),
    "congratulate": (
        "event_feeding",
        "feeding_since_family",
        "since_family",
        "since_robot_spoke",
        "robot_utterances_30s",
    ),
    "remind_rules": (
        "event_failed",
        "failure_since_family",
        "since_family",
        "since_robot_spoke",
        "robot_utterances_30s",
    ),
    "encourage": (
        "since_child_action",
        "since_family",
        "since_robot_spoke",
        "robot_utterances_30s",
        "gaze_away",
    ),
    "wait": (
        "since_child_action",
        "since_robot_spoke",
        "robot_utterances_30s",
        "event_feeding",
        "event_failed",
    ),
}
DEFAULT_MASKS["move_close"] = DEFAULT_MASKS["move_to"]

#: What each reason a supervisor gives (:mod:`sandtray.reasons`) says in role dimensions, by family
#: (``"*"``: any family). A refusal with a reason rests on these alone, so it holds wherever they
#: are true: "the robot just spoke" is about the moment, whatever the hint's animal was.
REASON_FEATURES: dict[str, dict[str, tuple[str, ...]]] = {
    "robot_just_spoke": {"*": ("since_robot_spoke",)},
    "child_busy": {"*": ("since_child_action",)},
    "child_on_it": {"*": ("subject_since_child_touch",)},
    "not_hungry": {"*": ("subject_hunger",)},
    "just_helped": {"*": ("subject_since_robot_help",)},
    "already_beside": {"*": ("beside",)},
    "nothing_to_answer": {
        "congratulate": ("event_feeding", "feeding_since_family"),
        "remind_rules": ("event_failed", "failure_since_family"),
        "encourage": ("since_child_action",),
    },
    "said_recently": {"*": ("since_family",)},
}
#: The reason that says the moment is wrong for the robot to speak at all: with *Cancel* or *Not now*
#: it also teaches *wait* on what it names (a *Not now* without it teaches wait on wait's own
#: partial state of that moment).
#: "The child is playing" is not one: said of an encouragement or a hint it does not mean that a
#: feed the child just made should go unpraised (taught as a lesson to wait, it silenced the robot
#: after every move of the child, praise included).
QUIET_REASONS = frozenset({"robot_just_spoke"})

#: A move whose animal would end up closer than this to where it is does nothing: not a candidate.
NO_OP_DISTANCE = 0.03
#: Subject and target count as beside each other within this gap between their contact circles.
BESIDE_GAP = GAP_CLOSE + 0.02
_UTTERANCE_SCALE = 5.0
#: The energies between which ``subject_hunger`` ramps from 0 to 1: a steeper view of the energy
#: than the energy itself, so that "fed" and "hungry" are far apart in a mean over the mask.
HUNGER_FED = 0.9
HUNGER_STARVING = 0.3
_DIAGONAL = math.hypot(BOARD_WIDTH, BOARD_HEIGHT)
_CHANGES = itertools.count(1)


@dataclass(frozen=True)
class Candidates:
    """The bindings the robot may propose now, each with the state its family sees."""

    actions: np.ndarray  # int: catalogue ids
    families: np.ndarray  # int: learner action ids
    states: np.ndarray  # (k, n) in [0, 1]


class RoleContext:
    """What role states need beyond the board and :class:`FeatureContext`, kept from the event log
    alone (so a resumed session rebuilds it by reading the round's events again)."""

    def __init__(self, catalogue: ActionCatalogue) -> None:
        self._catalogue = catalogue
        web = catalogue.web
        self._animal = {a: i for i, a in enumerate(web.animals)}
        self._species = {i.name: i.species for i in web.items}
        self.reset()

    version = 0
    """Renewed whenever what it holds changes, unique among all contexts (role states built from
    it can be kept until then)."""

    def reset(self) -> None:
        self.version = next(_CHANGES)
        self.family_t = np.full(len(FAMILIES), np.nan)
        self.help_t = np.full(len(self._animal), np.nan)
        self.robot_times: deque[float] = deque()
        self.last_eat = math.nan
        self.last_fail = math.nan
        self.eaten: set[tuple[str, str]] = set()

    def observe(self, event: AnyEvent) -> None:
        t = float(event.t)
        match event:
            case RoundStarted():
                self.reset()
            case Executed(action=action):
                key = ActionKey.parse(action)
                fam, items = key.kind, key.items
                if fam == "wait":
                    return
                self.version = next(_CHANGES)
                self.family_t[FAMILIES.index(fam)] = t
                self.robot_times.append(t)
                if fam != "move_away" and items and items[0] in self._animal:
                    self.help_t[self._animal[items[0]]] = t
            case GameChanged(kind="eat", items=items):
                self.version = next(_CHANGES)
                self.last_eat = t
                eater, eaten = items[:2]
                self.eaten.add((eater, self._species.get(eaten, eaten)))
            case GameChanged(kind="failed_interaction"):
                self.version = next(_CHANGES)
                self.last_fail = t

    def utterances(self, t: float) -> int:
        while self.robot_times and self.robot_times[0] < t - TIME_HORIZON_S:
            self.robot_times.popleft()
        return len(self.robot_times)


class RoleSpace:
    """The role dimensions, the candidate bindings and the masks of one game (see the module doc)."""

    def __init__(self, catalogue: ActionCatalogue) -> None:
        self.catalogue = catalogue
        web = catalogue.web
        self.web = web
        self.names: tuple[str, ...] = ROLE_NAMES
        self.roles: tuple[str, ...] = tuple(r for _, r in ROLE_FEATURES)
        self._index = {n: i for i, n in enumerate(self.names)}
        self.highlightable: tuple[str, ...] = (*web.names, GAZE)
        n_items = len(web.names)
        item = {name: i for i, name in enumerate(web.names)}
        self.family_of = np.array([FAMILIES.index(a.kind) for a in catalogue.actions])
        self.subject = np.array([item.get(a.subject or "", -1) for a in catalogue.actions])
        self.target = np.array([item.get(a.target or "", -1) for a in catalogue.actions])
        self.is_animal = np.array([i.kind == "animal" for i in web.items])
        self.radius = np.array([i.radius for i in web.items])
        species = [i.species for i in web.items]
        self.eats = np.zeros((n_items, n_items), dtype=bool)  # eats[i, j]: item i eats item j
        for i, a in enumerate(web.names):
            if self.is_animal[i]:
                foods = web.eats.get(a, frozenset())
                self.eats[i] = [s in foods for s in species]
        self._species = species
        self._item = item
        self._species_ids = {sp: k for k, sp in enumerate(dict.fromkeys(species))}
        self._species_of = np.array([self._species_ids[sp] for sp in species])
        # The catalogue ids that can ever be candidates, by the food web alone.
        kinds = [a.kind for a in catalogue.actions]
        s_ok = self.subject >= 0
        t_ok = self.target >= 0
        s_idx, t_idx = np.maximum(self.subject, 0), np.maximum(self.target, 0)
        feeds = s_ok & t_ok & self.eats[s_idx, t_idx]
        threat = s_ok & t_ok & self.eats[t_idx, s_idx]
        subject_animal = s_ok & self.is_animal[s_idx]
        static = np.zeros(len(catalogue), dtype=bool)
        for k, kind in enumerate(kinds):
            if kind in _HINTS:
                static[k] = bool(feeds[k])
            elif kind == "move_away":
                static[k] = bool(threat[k])
            elif kind == "draw_attention":
                static[k] = bool(subject_animal[k])
            else:
                static[k] = True
        self._universe = np.flatnonzero(static)
        self._u_family = self.family_of[self._universe]
        self._u_subject = self.subject[self._universe]
        self._u_target = self.target[self._universe]
        self._u_kind = np.array([kinds[k] for k in self._universe])
        # what a binding's move must change to do anything (see _lay_out)
        us, ut = self._u_subject, self._u_target
        both = (us >= 0) & (ut >= 0)
        reach = np.where(both, self.radius[us] + self.radius[np.maximum(ut, 0)], 0.0)
        self._u_hint = np.isin(self._u_kind, _HINTS)
        self._u_want = np.where(self._u_kind == "move_to", reach + 0.01, reach + GAP_CLOSE)
        self._u_away = self._u_kind == "move_away"
        self._default = {f: self.mask_of_names(DEFAULT_MASKS[f]) for f in FAMILIES}
        # where _fill puts what it computes per item, family and moment
        animal_of_item = np.cumsum(self.is_animal) - 1  # item index -> animal index (animals)
        self._animal_of_item = np.clip(animal_of_item, 0, len(web.animals) - 1)
        self._subject_energy = self._index["subject_energy"]
        self._subject_cols = [
            self._index[n]
            for n in (
                "subject_hunger",
                "subject_hunger_rank",
                "subject_since_child_touch",
                "subject_since_robot_help",
            )
        ]
        self._target_energy = self._index["target_energy"]
        self._family_cols = [
            self._index[n] for n in ("since_family", "feeding_since_family", "failure_since_family")
        ]
        self._moment_cols = [
            self._index[n]
            for n in (
                "since_robot_spoke",
                "robot_utterances_30s",
                "since_child_action",
                "event_feeding",
                "event_death",
                "event_failed",
                "gaze_away",
            )
        ]
        self._layout: tuple[tuple[bytes, bytes, int], _Layout] | None = None

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(
                f"unknown role feature {name!r}; allowed: {', '.join(self.names)}"
            ) from None

    def mask_of_names(self, names: Iterable[str]) -> np.ndarray:
        mask = np.zeros(len(self.names), dtype=bool)
        for n in names:
            mask[self.index(n)] = True
        return mask

    def family(self, action: RobotAction) -> int:
        return FAMILIES.index(action.kind)

    # ------------------------------------------------------------------------------- masks
    def default_mask(self, action: RobotAction) -> np.ndarray:
        return self._default[action.kind].copy()

    def mask_for(self, action: RobotAction, items: Sequence[str]) -> np.ndarray:
        """The partial state of a supervisor's own action with these highlighted items.

        An action names its own subject and target, so with no item (or none of its own) the
        family's default mask is meant. Highlighting only some of its roles keeps the moment's
        dimensions and those roles'; highlighting the gaze adds the child's gaze.
        """
        mask = self.default_mask(action)
        roles = self._roles_named(action, items)
        if roles - {GAZE}:
            keep = np.array([r == "generic" or r in roles for r in self.roles])
            mask &= keep
        if GAZE in roles:
            mask[self.index("gaze_away")] = True
        return mask

    def marked_mask(self, action: RobotAction, marked: Sequence[str]) -> np.ndarray:
        """The partial state a supervisor points at: its items (the action's subject, target, or the
        gaze: that role's default dimensions, else all of them), named role features and reasons
        (:data:`REASON_FEATURES`). Empty when nothing marked speaks of this action (a reason about
        an animal given for a praise): the proposal's own partial state is meant."""
        mask = np.zeros(len(self.names), dtype=bool)
        default = self._default[action.kind]
        for m in marked:
            reason = reason_of(m)
            if reason is not None:
                mask |= self.mask_of_names(self.reason_features(action, reason))
        roles = self._roles_named(
            action, [m for m in marked if m not in self._index and reason_of(m) is None]
        )
        for role in roles:
            of_role = np.array([r == role for r in self.roles])
            mask |= (of_role & default) if (of_role & default).any() else of_role
        for m in marked:
            if m in self._index:
                mask[self._index[m]] = True
        return mask

    def reason_features(self, action: RobotAction, reason: str) -> tuple[str, ...]:
        """The role dimensions ``reason`` names for ``action`` (maybe none: a reason about an
        animal says nothing of a praise, one about a target nothing of drawing attention)."""
        by_family = REASON_FEATURES[reason]
        names = by_family.get(action.kind, by_family.get("*", ()))
        has = {"generic", "gaze"}
        if action.subject is not None:
            has.add("subject")
        if action.target is not None:
            has.add("target")
        return tuple(n for n in names if self.roles[self._index[n]] in has)

    def quiet_mask(self, wait: RobotAction, marked: Sequence[str]) -> np.ndarray | None:
        """What the marked reasons of :data:`QUIET_REASONS` name (None: no such reason)."""
        mask = np.zeros(len(self.names), dtype=bool)
        for m in marked:
            reason = reason_of(m)
            if reason in QUIET_REASONS:
                mask |= self.mask_of_names(self.reason_features(wait, reason))
        return mask if mask.any() else None

    def check_marked(
        self, action: RobotAction, marked: Sequence[str], *, any_item: bool = False
    ) -> None:
        """A ValueError naming the allowed marks for anything else: the action's items (with
        ``any_item``: any item of the board, one that is not the action's pointing at nothing of
        it), the gaze, role feature names and reasons."""
        items = self.web.names if any_item else action.items
        allowed = [*items, GAZE, *self.names, *REASON_MARKS]
        bad = [m for m in marked if m not in allowed]
        if bad:
            raise ValueError(f"cannot mark {bad} for {action.key}; allowed: {', '.join(allowed)}")

    def exact_mask(self, action: RobotAction, marked: Sequence[str]) -> np.ndarray:
        """What the reasons (:data:`REASON_FEATURES`) and role feature names marked name exactly."""
        mask = np.zeros(len(self.names), dtype=bool)
        for m in marked:
            reason = reason_of(m)
            if reason is not None:
                mask |= self.mask_of_names(self.reason_features(action, reason))
            elif m in self._index:
                mask[self._index[m]] = True
        return mask

    def pointed_mask(self, action: RobotAction, marked: Sequence[str]) -> np.ndarray:
        """Every dimension of the roles the marked items play in ``action`` (its subject, its
        target, the gaze): what a supervisor points at by tapping an item."""
        roles = self._roles_named(
            action, [m for m in marked if m not in self._index and not m.startswith("why:")]
        )
        return np.array([r in roles for r in self.roles])

    def _roles_named(self, action: RobotAction, items: Iterable[str]) -> set[str]:
        roles = set()
        for it in items:
            if it == GAZE:
                roles.add(GAZE)
            elif it == action.subject:
                roles.add("subject")
            elif it == action.target:
                roles.add("target")
        return roles

    def items_of(self, action: RobotAction, mask: np.ndarray) -> list[str]:
        """The items a proposal rests on: its subject, its target and the gaze, as far as the mask
        mentions their roles."""
        on = {self.roles[i] for i in np.flatnonzero(mask)}
        out = []
        if "subject" in on and action.subject is not None:
            out.append(action.subject)
        if "target" in on and action.target is not None:
            out.append(action.target)
        if GAZE in on:
            out.append(GAZE)
        return out

    def describe(self, mask: np.ndarray) -> list[str]:
        return [self.names[i] for i in np.flatnonzero(np.asarray(mask, dtype=bool))]

    # ------------------------------------------------------------------------------- states
    def candidates(
        self, game: SandtrayGame, context: FeatureContext, roles: RoleContext
    ) -> Candidates:
        """Every binding that makes sense now (living items, real foods and predators, a move that
        moves), with its role state.

        Which bindings those are, and the part of their states the board alone decides (foods,
        distances, who is beside whom), change only when an item moves, dies or is eaten; they are
        kept until then (:class:`_Layout`), and each call fills in what time and the game's
        energies change (:meth:`_fill`)."""
        layout = self.layout_now(game, roles)
        return Candidates(
            actions=layout.actions,
            families=layout.families,
            states=self._fill(layout, game, context, roles),
        )

    def _lay_out(self, game: SandtrayGame, roles: RoleContext) -> _Layout:
        pos = game.positions
        alive = game.energies > 0
        u = self._universe
        s, tg = self._u_subject, self._u_target
        ok = np.ones(u.shape[0], dtype=bool)
        has_s, has_t = s >= 0, tg >= 0
        ok[has_s] &= alive[s[has_s]]
        ok[has_t] &= alive[tg[has_t]]
        moves = has_s & has_t
        gap = np.zeros(u.shape[0])
        dist_centres = np.zeros(u.shape[0])
        if moves.any():
            d = np.linalg.norm(pos[s[moves]] - pos[tg[moves]], axis=1)
            dist_centres[moves] = d
            gap[moves] = d - self.radius[s[moves]] - self.radius[tg[moves]]
        # a move that leaves its animal (about) where it is does nothing
        to_close, want, away = self._u_hint, self._u_want, self._u_away
        ok[to_close] &= np.abs(dist_centres[to_close] - want[to_close]) > NO_OP_DISTANCE
        ok[away] &= dist_centres[away] < DISTANCE_AWAY - NO_OP_DISTANCE
        keep = np.flatnonzero(ok)
        return self._layout_of(
            game,
            roles,
            u[keep],
            self._u_family[keep],
            self._u_subject[keep],
            self._u_target[keep],
            dist_centres[keep],
            gap[keep],
        )

    def state_of(
        self, action: RobotAction, game: SandtrayGame, context: FeatureContext, roles: RoleContext
    ) -> np.ndarray:
        """The role state of one binding (what a supervisor's own action is taught on)."""
        i = action.id
        s, tg = int(self.subject[i]), int(self.target[i])
        d = gap = 0.0
        if s >= 0 and tg >= 0:
            d = float(np.linalg.norm(game.positions[s] - game.positions[tg]))
            gap = d - float(self.radius[s] + self.radius[tg])
        layout = self._layout_of(
            game,
            roles,
            np.array([i]),
            np.array([self.family_of[i]]),
            np.array([s]),
            np.array([tg]),
            np.array([d]),
            np.array([gap]),
        )
        return self._fill(layout, game, context, roles)[0]

    def all_states(
        self, game: SandtrayGame, context: FeatureContext, roles: RoleContext
    ) -> np.ndarray:
        """The role state of every catalogue action now (row = the action's id)."""
        s, tg = self.subject, self.target
        both = (s >= 0) & (tg >= 0)
        dist = np.zeros(s.shape[0])
        gap = np.zeros(s.shape[0])
        if both.any():
            pos = game.positions
            dist[both] = np.linalg.norm(pos[s[both]] - pos[tg[both]], axis=1)
            gap[both] = dist[both] - self.radius[s[both]] - self.radius[tg[both]]
        ids = np.arange(s.shape[0])
        layout = self._layout_of(game, roles, ids, self.family_of, s, tg, dist, gap)
        return self._fill(layout, game, context, roles)

    def _layout_of(
        self,
        game: SandtrayGame,
        roles: RoleContext,
        actions: np.ndarray,
        family: np.ndarray,
        subject: np.ndarray,
        target: np.ndarray,
        dist: np.ndarray,
        gap: np.ndarray,
    ) -> _Layout:
        """These bindings, and the columns of their states that the board decides: what the target
        is to the subject, whether it is its nearest food or one it ate this round, the distance,
        whether they are beside each other."""
        k = family.shape[0]
        none = len(self.web.names)  # the item tables' row of zeros: no such role
        static = np.zeros((k, len(self.names)))
        col = self._index
        alive = game.energies > 0
        has_s = subject >= 0
        s = np.maximum(subject, 0)
        subj_animal = has_s & self.is_animal[s]
        has_t = has_s & (target >= 0)
        tg = np.maximum(target, 0)
        feeds = has_t & self.eats[s, tg]
        static[:, col["target_is_food"]] = feeds
        static[:, col["target_is_predator"]] = has_t & self.eats[tg, s]
        if has_t.any():
            pos = game.positions
            # per animal, its nearest living food (the first among equals, as argmin does)
            gaps = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
            gaps = np.where(self.eats & alive[None, :], gaps, np.inf)
            nearest_of = np.argmin(gaps, axis=1)
            static[:, col["target_nearest_food"]] = feeds & (nearest_of[s] == tg)
            ate = np.zeros((len(self.web.names), len(self._species_ids)), dtype=bool)
            for eater, species in roles.eaten:
                if eater in self._item and species in self._species_ids:
                    ate[self._item[eater], self._species_ids[species]] = True
            static[:, col["target_eaten_this_round"]] = feeds & ate[s, self._species_of[tg]]
        static[:, col["distance"]] = np.where(has_t, dist / _DIAGONAL, 0.0)
        static[:, col["beside"]] = has_t & (gap < BESIDE_GAP)
        return _Layout(
            actions=actions,
            families=family,
            subject=np.where(has_s, s, none),
            subject_animal=np.where(subj_animal, s, none),
            target=np.where(has_t, tg, none),
            static=static,
        )

    def layout_now(self, game: SandtrayGame, roles: RoleContext) -> _Layout:
        """The bindings that make sense now and their board columns (kept while the board and
        ``roles`` stay as they are)."""
        key = (game.positions.tobytes(), (game.energies > 0).tobytes(), roles.version)
        if self._layout is None or self._layout[0] != key:
            self._layout = (key, self._lay_out(game, roles))
        return self._layout[1]

    def fill_ahead(
        self,
        layout: _Layout,
        context: FeatureContext,
        roles: RoleContext,
        ahead: Ahead,
        span: range,
    ) -> np.ndarray:
        """The role states of ``layout``'s bindings at each coming quiet tick of ``span``
        (:mod:`sandtray.ahead`), shape (ticks, bindings, n): what :meth:`_fill` gives at each of
        those ticks, value for value (the same operations, over all the ticks at once)."""
        ticks = np.asarray(span)
        t = np.asarray(ahead.times)[ticks]
        energy = ahead.energies[ticks]
        k, n_items = energy.shape
        items = np.zeros((k, n_items + 1, 5))
        items[:, :n_items, 0] = energy
        items[:, :n_items, 1] = np.clip(
            (HUNGER_FED - energy) / (HUNGER_FED - HUNGER_STARVING), 0.0, 1.0
        )
        rank = items[:, :n_items, 2]
        rank[:] = 1.0
        for j in range(k):
            e = energy[j]
            living = np.flatnonzero(self.is_animal & (e > 0))
            if living.shape[0] > 1:
                order = living[np.lexsort((living, e[living]))]
                rank[j, order] = np.arange(order.shape[0]) / (order.shape[0] - 1)
            elif living.shape[0] == 1:
                rank[j, living] = 0.0
        animal = self._animal_of_item
        items[:, :n_items, 3] = time_since(t[:, None], context.child_touch)[:, animal]
        items[:, :n_items, 4] = time_since(t[:, None], roles.help_t)[:, animal]
        fam_t = roles.family_t
        families = np.empty((k, len(FAMILIES), 3))
        families[:, :, 0] = time_since(t[:, None], fam_t)
        never = np.isnan(fam_t)
        families[:, :, 1] = math.isfinite(roles.last_eat) & (never | (roles.last_eat > fam_t))
        families[:, :, 2] = math.isfinite(roles.last_fail) & (never | (roles.last_fail > fam_t))
        finite = fam_t[~never]
        last_robot = float(finite.max()) if finite.shape[0] else math.nan
        then = RolesAt(roles)
        away = float(ahead.gaze == "away")
        moment = np.array(
            [
                (
                    time_since_one(tj, last_robot),
                    min(then.utterances(tj) / _UTTERANCE_SCALE, 1.0),
                    time_since_one(tj, context.child_action),
                    *ahead.events[j].tolist(),
                    away,
                )
                for j, tj in zip(ticks.tolist(), t.tolist(), strict=True)
            ]
        )
        out = np.repeat(layout.static[None, :, :], k, axis=0)
        out[:, :, self._subject_energy] = items[:, layout.subject, 0]
        out[:, :, self._subject_cols] = items[:, layout.subject_animal, 1:]
        out[:, :, self._target_energy] = items[:, layout.target, 0]
        out[:, :, self._family_cols] = families[:, layout.families]
        out[:, :, self._moment_cols] = moment[:, None, :]
        return np.clip(out, 0.0, 1.0, out=out)

    def _fill(
        self, layout: _Layout, game: SandtrayGame, context: FeatureContext, roles: RoleContext
    ) -> np.ndarray:
        """The role states of a layout's bindings now: its board columns, and the ones that time
        and energies change, each computed once per item, family or moment and then handed to
        every binding it concerns."""
        t = game.t
        energy = game.energies
        n_items = len(self.web.names)
        # per item, and a last row of zeros for a binding without that role
        items = np.zeros((n_items + 1, 5))
        items[:n_items, 0] = energy
        items[:n_items, 1] = np.clip(
            (HUNGER_FED - energy) / (HUNGER_FED - HUNGER_STARVING), 0.0, 1.0
        )
        # hunger rank among the living animals (ties by item order, deterministic)
        living = np.flatnonzero(self.is_animal & (energy > 0))
        rank = items[:n_items, 2]
        rank[:] = 1.0
        if living.shape[0] > 1:
            order = living[np.lexsort((living, energy[living]))]
            rank[order] = np.arange(order.shape[0]) / (order.shape[0] - 1)
        elif living.shape[0] == 1:
            rank[living] = 0.0
        animal = self._animal_of_item
        items[:n_items, 3] = time_since(t, context.child_touch)[animal]
        items[:n_items, 4] = time_since(t, roles.help_t)[animal]
        # per family
        fam_t = roles.family_t
        families = np.empty((len(FAMILIES), 3))
        families[:, 0] = time_since(t, fam_t)
        never = np.isnan(fam_t)
        families[:, 1] = math.isfinite(roles.last_eat) & (never | (roles.last_eat > fam_t))
        families[:, 2] = math.isfinite(roles.last_fail) & (never | (roles.last_fail > fam_t))
        # the moment
        finite = fam_t[~never]
        last_robot = float(finite.max()) if finite.shape[0] else math.nan
        moment = (
            time_since_one(t, last_robot),
            min(roles.utterances(t) / _UTTERANCE_SCALE, 1.0),
            time_since_one(t, context.child_action),
            *context.events.tolist(),
            float(context.gaze == "away"),
        )

        out = layout.static.copy()
        out[:, self._subject_energy] = items[layout.subject, 0]
        out[:, self._subject_cols] = items[layout.subject_animal, 1:]
        out[:, self._target_energy] = items[layout.target, 0]
        out[:, self._family_cols] = families[layout.families]
        out[:, self._moment_cols] = moment
        return np.clip(out, 0.0, 1.0, out=out)


@dataclass(frozen=True)
class _Layout:
    """Bindings (catalogue ids and families), the rows of the item tables their subject and
    target read (a last row of zeros for none), and the columns of their states that only the
    board decides."""

    actions: np.ndarray
    families: np.ndarray
    subject: np.ndarray
    """For the subject's energy (any subject)."""
    subject_animal: np.ndarray
    """For the other subject columns (an animal subject)."""
    target: np.ndarray
    static: np.ndarray


class RolePerspective:
    """The learner's view in role modes (see :mod:`sandtray.perspective`): one learner action per
    family, each candidate binding judged on its own role state."""

    def __init__(
        self,
        catalogue: ActionCatalogue,
        world: Callable[[], tuple[SandtrayGame, FeatureContext]],
        *,
        item_marks: ItemMarks = "replace",
    ):
        self.catalogue = catalogue
        self.item_marks = item_marks
        self.space = RoleSpace(catalogue)
        self.context = RoleContext(catalogue)
        self._world = world
        self.n_features = len(ROLE_NAMES)
        self.n_actions = len(FAMILIES)
        self.feature_names = ROLE_NAMES

    def learner_action(self, action: RobotAction) -> int:
        return self.space.family(action)

    def choose(
        self, learner: PartialStateLearner, state: np.ndarray, dead: Sequence[str]
    ) -> Choice | None:
        game, context = self._world()
        c = self.space.candidates(game, context, self.context)
        if not c.actions.shape[0]:
            return None
        win = learner.propose_of(c.states, c.families)
        if win is None:
            return None
        action = self.catalogue[int(c.actions[win.index])]  # living items only: never a dead one
        return Choice(action, c.states[win.index].copy(), win.proposal)

    def silent_ticks(
        self,
        learner: PartialStateLearner,
        dead: Sequence[str],
        world: tuple[Any, Any],
        ahead: Ahead,
        span: range,
    ) -> int:
        game, context = world
        layout = self.space.layout_now(game, self.context)  # the board stays as it is
        k = layout.actions.shape[0]
        if not k:
            return len(span)
        states = self.space.fill_ahead(layout, context, self.context, ahead, span)
        bounds = learner.reward_bounds(
            states.reshape(-1, self.n_features), np.tile(layout.families, len(span))
        )
        return leading_silent(bounds.reshape(len(span), k).max(axis=1), learner.threshold)

    def state_of(self, action: RobotAction, state: np.ndarray) -> np.ndarray:
        game, context = self._world()
        return self.space.state_of(action, game, context, self.context)

    def mask_for(self, action: RobotAction, items: Sequence[str]) -> np.ndarray:
        return self.space.mask_for(action, items)

    def marked_mask(self, action: RobotAction, marked: Sequence[str]) -> np.ndarray:
        self.space.check_marked(action, marked)
        return self.space.marked_mask(action, marked)

    def marked_basis(self, action: RobotAction, marked: Sequence[str], own: np.ndarray) -> Marked:
        """With ``item_marks = "replace"``, what is marked replaces the proposal's partial state.
        With ``"point"``, reasons and feature names still say exactly what a refusal rests on;
        items marked (any item of the board) leave it on the proposal's partial state and point at
        their roles' dimensions, for the learner to find which of them sets it apart."""
        if self.item_marks == "replace":
            return replaced(self.marked_mask(action, marked) if marked else None, own)
        self.space.check_marked(action, marked, any_item=True)
        exact = self.space.exact_mask(action, marked)
        if exact.any():
            return Marked(exact, grows=False)
        pointed = self.space.pointed_mask(action, marked)
        return Marked(own, pointed=pointed if pointed.any() else None)

    def moment(self, state: np.ndarray) -> _RoleMoment:
        game, context = self._world()
        return _RoleMoment(self.space.all_states(game, context, self.context))

    def quiet_mask(self, wait: RobotAction, marked: Sequence[str]) -> np.ndarray | None:
        return self.space.quiet_mask(wait, marked)

    def items_of(self, action: RobotAction, mask: np.ndarray) -> list[str]:
        return self.space.items_of(action, mask)

    def observe(self, event: AnyEvent) -> None:
        self.context.observe(event)


class _RoleMoment:
    """The role states of every binding at one moment."""

    def __init__(self, states: np.ndarray) -> None:
        self._states = states

    def state_of(self, action: RobotAction) -> np.ndarray:
        return self._states[action.id].copy()
