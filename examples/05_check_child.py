"""Checking a child model before a study: ``sandtray.check_child`` plays it in short real sessions
and says in one line what it does wrong, as Gymnasium's ``check_env`` does for an environment.

A small child that feeds a random living animal to a random item, and the same child with one
mistake of the kind the check catches: it draws from Python's global ``random``, not from the
generator ``begin`` gives it, so two sessions of one seed differ.

    python examples/05_check_child.py
"""

from __future__ import annotations

import random

import numpy as np

import sandtray


class Wanderer:
    """Every few seconds drags a random living animal onto a random living item."""

    profile = "wanderer"
    gaze = "screen"

    def begin(self, web: sandtray.FoodWeb, rng: np.random.Generator) -> None:
        self.web, self.rng = web, rng

    def start_round(self, index: int) -> None:
        pass

    def act(self, p: sandtray.ChildPerception) -> sandtray.ChildMove | None:
        if self.rng.random() >= 0.2 * p.dt:
            return None
        animals = sorted(a for a in self.web.animals if a in p.board.alive)
        animal = animals[int(self.rng.integers(len(animals)))]
        others = sorted(n for n in p.board.alive if n != animal)
        target = others[int(self.rng.integers(len(others)))]
        x, y = p.board.positions[target]
        return sandtray.ChildMove(animal, x, y, target)

    def knowledge(self) -> float:
        return 0.5


class CarelessWanderer(Wanderer):
    """The mistake: a random draw of its own, outside the session's seed."""

    def act(self, p: sandtray.ChildPerception) -> sandtray.ChildMove | None:
        return super().act(p) if random.random() < 0.5 else None


def main() -> None:
    print(sandtray.check_child(Wanderer()))
    try:
        sandtray.check_child(CarelessWanderer())
    except sandtray.ConformanceError as e:
        print(f"caught: {e}")


if __name__ == "__main__":
    main()
