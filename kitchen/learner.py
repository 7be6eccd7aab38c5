"""The Q-learner under both ways of teaching: Algorithm 1 of seed 000, greedy, with visible ties.

Seed 000 (4.2) uses "a variation on Q-learning, without reward propagating": its update takes the
maximum over the actions of the *same* state ``s_t``, not of the next state as Q-learning does
(its footnote 2 gives Q-learning's for contrast), so "any learning by the robot is only due to the
teaching by the human":

    Q(s_t, a_t) <- Q(s_t, a_t) + alpha * (r_{t+1} + gamma * max_a Q(s_t, a) - Q(s_t, a_t))

Seed 000 gives no learning rate, discount or initial value. The settings here are those of seed
003's interactive Q-learning (IV-A: "we set the learning rate alpha = 0.3 and the discount factor
gamma = 0.75. We initialize the Q-values for every new state that the agent discovers to 0.5").
Any initial value leaves an untaught state with every action equally valued, which is what
Interactive RL's gaze shows; it matters for how far one approval lifts an action above the rest
(0.5 against 0, the other value the comparison reports: ``sandtray kitchen compare``).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Sequence
from typing import Generic, TypeVar

import numpy as np

StateT = TypeVar("StateT", bound=Hashable)

ALPHA = 0.3
"""Seed 003, IV-A."""
GAMMA = 0.75
"""Seed 003, IV-A."""
INITIAL_Q = 0.5
"""Seed 003, IV-A: the value of every action of a newly discovered state."""
#: Actions whose values differ by less than this are "equally valued" (ties).
TIE_TOLERANCE = 1e-9


class QLearner(Generic[StateT]):
    """A Q-table over (state, action) with Algorithm 1's update and greedy selection; any world
    whose states are hashable."""

    def __init__(
        self,
        actions: Callable[[StateT], Sequence[str]],
        *,
        alpha: float = ALPHA,
        gamma: float = GAMMA,
        initial: float = INITIAL_Q,
    ) -> None:
        """``actions(state)`` lists the actions available in a state (in a fixed order)."""
        if not 0 < alpha <= 1 or not 0 <= gamma < 1:
            raise ValueError(f"need 0 < alpha <= 1 and 0 <= gamma < 1, got {alpha}, {gamma}")
        self.actions = actions
        self.alpha = alpha
        self.gamma = gamma
        self.initial = initial
        self.q: dict[tuple[StateT, str], float] = {}

    def value(self, state: StateT, action: str) -> float:
        return self.q.get((state, action), self.initial)

    def values(self, state: StateT) -> dict[str, float]:
        return {a: self.value(state, a) for a in self.actions(state)}

    def best(self, state: StateT) -> tuple[str, ...]:
        """The equally valued best actions of ``state`` (catalogue order; empty if none)."""
        vals = self.values(state)
        if not vals:
            return ()
        top = max(vals.values())
        return tuple(a for a, v in vals.items() if top - v <= TIE_TOLERANCE)

    def choose(self, state: StateT, rng: np.random.Generator) -> str | None:
        """Greedy selection; a tie is broken at random (seeded), which is the only exploration."""
        best = self.best(state)
        if not best:
            return None
        return best[int(rng.integers(len(best)))] if len(best) > 1 else best[0]

    def update(self, state: StateT, action: str, reward: float) -> tuple[float, float]:
        """Algorithm 1's update; returns (old, new) value of ``(state, action)``."""
        old = self.value(state, action)
        top = max(self.values(state).values(), default=old)
        new = old + self.alpha * (reward + self.gamma * top - old)
        self.q[(state, action)] = new
        return old, new

    def __len__(self) -> int:
        return len(self.q)
