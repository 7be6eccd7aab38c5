"""Test doubles shared by the test packages."""

from __future__ import annotations

import numpy as np

from sandtray.actions import ActionCatalogue
from sandtray.child import ChildMove, ChildPerception
from sandtray.features import FeatureContext, FeatureSpace
from sandtray.foodweb import FoodWeb, study_food_web
from sandtray.game import SandtrayGame

WEB = study_food_web()
FEATURES = FeatureSpace(WEB)
CATALOGUE = ActionCatalogue(WEB)


def initial_state(seed: int = 0, jitter: float = 0.02) -> np.ndarray:
    """The state a session with this seed sees at the start of its first round (its layout comes from
    the second of the seed's three streams, as in :class:`sandtray.session.Session`)."""
    game = SandtrayGame(WEB)
    streams = np.random.SeedSequence(seed).spawn(3)
    game.reset(seed=np.random.default_rng(streams[1]), jitter=jitter)
    return FEATURES.vector(game, FeatureContext(WEB))


class StillChild:
    """A child that never moves: whatever happens is the session's, the supervisors' and the
    clients' doing."""

    profile = "still"
    gaze = "screen"
    speed = 1.0

    def begin(self, web: FoodWeb, rng: np.random.Generator) -> None:
        pass

    def start_round(self, index: int) -> None:
        pass

    def act(self, perception: ChildPerception) -> ChildMove | None:
        return None

    def knowledge(self) -> float:
        return 0.5
