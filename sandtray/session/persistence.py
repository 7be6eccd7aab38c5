"""Persistence: the memory files a supervisor saves, loads or resets, and taking an interrupted
session up again from what its log says (:meth:`Persistence.restore`, built by the resume code)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from partial_state import PartialStateLearner, SizeMismatch
from sandtray.actions import UtterancePool
from sandtray.contract import check_condition
from sandtray.contract.events import (
    Responded,
    Resumed,
    RobotInterrupted,
)
from sandtray.session.proposals import Proposals


@dataclass(frozen=True)
class Resumption:
    """What a resumed session takes up again, as the resume code rebuilt it from the log
    (:meth:`Persistence.restore`)."""

    round_index: int
    game: Mapping[str, Any]
    """The round's game at the last logged moment (a ``SandtrayGame.snapshot``)."""
    context: Mapping[str, Any] | None
    """The feature context at that moment (None: a fresh one)."""
    next_proposal_id: int
    last_proposal_t: float
    condition: str
    window_s: float | None
    paused: bool
    withdrawn_proposal: int | None
    """The proposal the crash left on screen: withdrawn, so it still has exactly one response."""
    interrupted_action: str | None
    """The action the crash left in progress: logged as interrupted."""
    round_over: bool
    """The log ends with this round's ``round_end``: the next round starts now."""
    entropy: int
    """The log position: fresh seeded streams for the child, layout and speech, so a resumed run
    is reproducible from its log too."""
    info: Mapping[str, Any] = field(default_factory=dict)
    """Logged with the ``resumed`` event (where the log was taken up, the memory rebuilt)."""
    awaits_child: bool = False
    """The round has not had the child's tap to play yet (:class:`~sandtray.child.ScreenChild`
    only: a round played on the child's screen starts with that tap)."""


class Persistence(Proposals):
    """Part of :class:`~sandtray.session.Session`: memory files and restoring."""

    # ------------------------------------------------------------------ memory files
    def _save_memory(self, value: Any) -> None:
        try:
            self.learner.save(Path(value))
        except OSError as e:  # a bad path is the command's error, not the session's
            raise ValueError(f"{value}: cannot save the memory: {e.strerror or e}") from None

    def _load_memory(self, value: Any) -> None:
        sizes = (self.learner.n_features, self.learner.n_actions)
        try:
            loaded = PartialStateLearner.load(Path(value), sizes=sizes)
        except OSError as e:
            raise ValueError(f"{value}: cannot load the memory: {e.strerror or e}") from None
        except SizeMismatch as e:
            raise ValueError(
                f"{value}: memory is for {e.n_features} features / {e.n_actions} actions"
            ) from None
        self._withdraw("memory changed")
        self._undoable = None  # its rating belongs to the memory that was replaced
        self.learner = loaded

    def _reset_memory(self) -> None:
        self._withdraw("memory changed")
        self._undoable = None
        self.learner = PartialStateLearner(
            self.learner.n_features,
            self.learner.n_actions,
            threshold=self._fresh_threshold,
            adapt_threshold=self.learner.adapt_threshold,
            replace_identical=self.learner.replace_identical,
            threshold_bounds=self.learner.threshold_bounds,
        )

    # ------------------------------------------------------------------ resume
    def restore(self, resumption: Resumption) -> None:
        """Continue an interrupted session instead of :meth:`start` (see :mod:`sandtray.resume`).

        The resume code rebuilt ``resumption`` from the log; the session takes the round up where
        the log ends, logs a ``resumed`` event, and settles what the crash left open: a proposal
        that was on screen is withdrawn and an action in progress is interrupted, so every proposal
        still has exactly one response.
        """
        r = resumption
        if self.started:
            raise RuntimeError("restore() replaces start(); this session has already started")
        self.started = True
        streams = np.random.SeedSequence([self.seed, r.entropy]).spawn(3)
        self._child_rng = np.random.default_rng(streams[0])
        self._layout_rng = np.random.default_rng(streams[1])
        self._speech = UtterancePool(np.random.default_rng(streams[2]))
        self.condition = check_condition(r.condition)
        self.window_s = None if r.window_s is None else float(r.window_s)
        self.child.begin(self.web, self._child_rng)
        self.child.start_round(r.round_index)
        self.round = r.round_index
        self.game.restore(dict(r.game))
        self.context.reset()
        if r.context is not None:
            self.context.restore(dict(r.context))
        self._next_proposal_id = r.next_proposal_id
        self._last_proposal_t = r.last_proposal_t
        self.paused = r.paused
        if self.plays_on_screen and r.awaits_child and not r.round_over:
            self._waiting = "child_ready"
        self._emit(
            Resumed(
                memory_instances=len(self.learner), threshold=self.learner.threshold, info=r.info
            )
        )
        if r.withdrawn_proposal is not None:
            self._emit(
                Responded(
                    proposal=r.withdrawn_proposal,
                    response="withdrawn",
                    reason="resumed",
                    latency=None,
                )
            )
        if r.interrupted_action is not None:
            self._emit(RobotInterrupted(action=r.interrupted_action, reason="resumed"))
        if r.round_over:
            self._after_round()
        elif self.game.over:
            self._end_round(self._end_reason())
