"""Writing a child model: a child who feeds the hungriest animal with what it believes it eats, learns
from what works, and follows the robot's hints. It plays the default scenario with the expert bot.

Any class with the methods of ``sandtray.ChildModel`` can play. All its randomness must come from the
generator ``begin`` gives it, so the same seed gives the same log.

    python examples/02_child_model.py [--rounds N]
"""

from __future__ import annotations

import argparse

import numpy as np

import sandtray


class HungriestFirst:
    """Feeds the hungriest animal; believes a link with probability ``prior`` at the start."""

    profile = "hungriest-first"
    gaze = "screen"

    def __init__(self, prior: float = 0.4, moves_per_s: float = 0.3) -> None:
        self.prior, self.moves_per_s = prior, moves_per_s

    def begin(self, web: sandtray.FoodWeb, rng: np.random.Generator) -> None:
        self.web, self.rng = web, rng
        self.links = [(a, f) for a, foods in sorted(web.eats.items()) for f in sorted(foods)]
        self.known = {link for link in self.links if rng.random() < self.prior}
        self.hint: tuple[str, str] | None = None

    def start_round(self, index: int) -> None:
        self.hint = None

    def act(self, p: sandtray.ChildPerception) -> sandtray.ChildMove | None:
        for kind, items in p.outcomes:  # a feed that worked is remembered
            if kind == "eat":
                eater, eaten = items
                self.known.add((eater, self.web.spec(eaten).species))
        for deed in p.robot:  # the robot pointed at a pair: try it next
            if deed.subject and deed.target:
                self.hint = (deed.subject, deed.target)
        if self.rng.random() >= self.moves_per_s * p.dt:
            return None
        if self.hint is not None and set(self.hint) <= p.board.alive:
            animal, target = self.hint
            self.hint = None
        else:
            animals = [a for a in self.web.animals if a in p.board.alive and a != p.robot_holding]
            if not animals:
                return None
            animal = min(animals, key=lambda a: p.board.energies[a])
            foods = [
                i.name
                for i in self.web.items
                if i.name in p.board.alive
                and (animal, i.species) in self.known
                and i.name != animal
            ]
            others = [n for n in p.board.alive if n != animal]
            pool = foods or others
            target = pool[int(self.rng.integers(len(pool)))]
        x, y = p.board.positions[target]
        return sandtray.ChildMove(animal, x, y, target)

    def knowledge(self) -> float:
        return len(self.known & set(self.links)) / len(self.links)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    scenario, path = sandtray.load_scenario("default")
    scenario = sandtray.with_overrides(scenario, rounds=args.rounds)

    session = sandtray.build_session(scenario, scenario_file=path, child=HungriestFirst())
    session.run()
    summary = sandtray.summarise(session.log.events)
    for r in summary["rounds"]:
        print(
            f"round {r['round']}: {r['unique_eatings']} unique eatings, "
            f"{r['failed_interactions']} failed, {r['duration_s']:.0f} s"
        )
    print(f"knowledge: pre {summary['knowledge_pre']:.2f}, post {summary['knowledge_post']:.2f}")


if __name__ == "__main__":
    main()
