"""Small, fully controlled sessions: a child that never moves, a learner taught one instance, and a
supervisor that does exactly what the test says."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import pytest

from partial_state import PartialStateLearner
from sandtray.actions import ActionCatalogue
from sandtray.features import FeatureContext, FeatureSpace
from sandtray.foodweb import study_food_web
from sandtray.game import GameRules, SandtrayGame
from sandtray.session import Session, SessionConfig
from sandtray.supervision import Command, SessionView
from tests.doubles import StillChild


class ScriptedSupervisor:
    """Answers each proposal with ``plan(view, proposal) -> (delay_s, command) | None``; also sends the
    commands of ``at`` (round time -> commands) once."""

    def __init__(
        self,
        plan: Callable[[SessionView, Any], tuple[float, Command] | None] | None = None,
        at: dict[float, list[Command]] | None = None,
    ) -> None:
        self.plan = plan
        self.at = dict(at or {})
        self.attending = True
        self.events: list[Mapping[str, Any]] = []
        self._seen = 0
        self._due: list[tuple[float, Command]] = []

    def observe(self, event: Mapping[str, Any]) -> None:
        self.events.append(event)

    def poll(self, view: SessionView) -> Sequence[Command]:
        out: list[Command] = []
        for t in sorted(self.at):
            if view.t >= t - 1e-9:
                out += self.at.pop(t)
        p = view.proposal
        if p is not None and p.id > self._seen and self.plan is not None:
            self._seen = p.id
            step = self.plan(view, p)
            if step is not None:
                self._due.append((view.t + step[0], step[1]))
        ready = [c for when, c in self._due if when <= view.t + 1e-9]
        self._due = [(w, c) for w, c in self._due if w > view.t + 1e-9]
        return out + ready


WEB = study_food_web()
FEATURES = FeatureSpace(WEB)
CATALOGUE = ActionCatalogue(WEB)


def initial_state(seed: int = 0) -> np.ndarray:
    """The state a fresh round starts in (what a session with this seed sees at t=0)."""
    game = SandtrayGame(WEB)
    streams = np.random.SeedSequence(seed).spawn(3)
    game.reset(seed=np.random.default_rng(streams[1]), jitter=0.02)
    return FEATURES.vector(game, FeatureContext(WEB))


@pytest.fixture
def make_session() -> Callable[..., Session]:
    def make(
        *,
        supervisor: Any = None,
        teach: Sequence[tuple[str, Sequence[str], float]] = (
            ("move_close:eagle:snake", ("eagle", "snake"), 1.0),
        ),
        condition: str = "supervised",
        window_s: float | None = 2.0,
        rules: GameRules | None = None,
        rounds: int = 1,
        threshold: float = 0.5,
        adapt_threshold: bool = True,
    ) -> Session:
        learner = PartialStateLearner(
            len(FEATURES), len(CATALOGUE), threshold=threshold, adapt_threshold=adapt_threshold
        )
        s0 = initial_state()
        for key, items, reward in teach:
            action = CATALOGUE.get(key)
            learner.add(action.id, s0, FEATURES.mask_for(items, action.action_type), reward)
        session = Session(
            web=WEB,
            rules=rules or GameRules(max_duration_s=60.0),
            child=StillChild(),
            learner=learner,
            supervisors=[supervisor] if supervisor is not None else [],
            config=SessionConfig(rounds=rounds, condition=condition, window_s=window_s),
            seed=0,
        )
        session.start()
        return session

    return make


def events(session: Session, type_: str) -> list[dict[str, Any]]:
    return [e for e in session.log.events if e["type"] == type_]


def run_for(session: Session, seconds: float) -> None:
    end = session.t + seconds
    while session.t < end - 1e-9 and session.tick():
        pass
