"""Test doubles shared by the test packages."""

from __future__ import annotations

import numpy as np

from sandtray.child import ChildMove, ChildPerception
from sandtray.foodweb import FoodWeb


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
