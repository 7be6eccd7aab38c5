"""Persistence: the memory files a supervisor saves, loads or resets, and taking an interrupted
session up again from what its log says (:meth:`Persistence.restore`, built by the resume code)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from partial_state import PartialStateLearner
from sandtray.actions import UtterancePool
from sandtray.session.proposals import Proposals
from sandtray.supervision import CONDITIONS


class Persistence(Proposals):
    """Part of :class:`~sandtray.session.Session`: memory files and restoring."""

    # ------------------------------------------------------------------ memory files
    def _save_memory(self, value: Any) -> None:
        try:
            self.learner.save(Path(value))
        except OSError as e:  # a bad path is the command's error, not the session's
            raise ValueError(f"{value}: cannot save the memory: {e.strerror or e}") from None

    def _load_memory(self, value: Any) -> None:
        try:
            loaded = PartialStateLearner.load(Path(value))
        except OSError as e:
            raise ValueError(f"{value}: cannot load the memory: {e.strerror or e}") from None
        if (
            loaded.n_features != self.learner.n_features
            or loaded.n_actions != self.learner.n_actions
        ):
            raise ValueError(
                f"{value}: memory is for {loaded.n_features} features / {loaded.n_actions} actions"
            )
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
    def restore(
        self,
        *,
        round_index: int,
        game: Mapping[str, Any],
        context: Mapping[str, Any] | None = None,
        next_proposal_id: int = 1,
        last_proposal_t: float = -np.inf,
        condition: str | None = None,
        window_s: float | str | None = "keep",
        paused: bool = False,
        withdrawn_proposal: int | None = None,
        interrupted_action: str | None = None,
        round_over: bool = False,
        entropy: int = 0,
        info: Mapping[str, Any] | None = None,
    ) -> None:
        """Continue an interrupted session instead of :meth:`start` (see :mod:`sandtray.resume`).

        The caller rebuilt all of this from the log; the session takes the round up where the log
        ends, logs a ``resumed`` event, and settles what the crash left open: a proposal that was on
        screen is withdrawn and an action in progress is interrupted, so every proposal still has
        exactly one response. ``round_over``: the log ends with that round's ``round_end``, so the
        next round starts now. ``entropy`` (the log position) gives the child, layout and speech
        fresh seeded streams, so a resumed run is reproducible from its log too.
        """
        if self.started:
            raise RuntimeError("restore() replaces start(); this session has already started")
        self.started = True
        streams = np.random.SeedSequence([self.seed, entropy]).spawn(3)
        self._child_rng = np.random.default_rng(streams[0])
        self._layout_rng = np.random.default_rng(streams[1])
        self._speech = UtterancePool(np.random.default_rng(streams[2]))
        if condition is not None:
            if condition not in CONDITIONS:
                allowed = ", ".join(CONDITIONS)
                raise ValueError(f"unknown condition {condition!r}; allowed: {allowed}")
            self.condition = condition
        if window_s != "keep":
            self.window_s = None if window_s is None else float(window_s)
        self.child.begin(self.web, self._child_rng)
        self.child.start_round(round_index)
        self.round = round_index
        self.game.restore(dict(game))
        self.context.reset()
        if context is not None:
            self.context.restore(dict(context))
        self._next_proposal_id = next_proposal_id
        self._last_proposal_t = last_proposal_t
        self.paused = paused
        self._emit(
            "resumed",
            memory_instances=len(self.learner),
            threshold=self.learner.threshold,
            **dict(info or {}),
        )
        if withdrawn_proposal is not None:
            self._emit(
                "response",
                proposal=withdrawn_proposal,
                response="withdrawn",
                reason="resumed",
                latency=None,
            )
        if interrupted_action is not None:
            self._emit("robot_interrupted", action=interrupted_action, reason="resumed")
        if round_over:
            if self.round >= self.config.rounds:
                self._emit("knowledge_test", phase="post", score=self.child.knowledge())
                self._emit(
                    "session_end", game=self.game.snapshot(), memory_instances=len(self.learner)
                )
                self.finished = True
            else:
                self._start_round(self.round + 1)
        elif self.game.over:
            self._end_round(self._end_reason())
