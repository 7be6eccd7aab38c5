"""The SPARC session: the game, a child, the learner and its supervisors, one tick at a time.

The session is the one writer: only it touches the game and the learner. Supervisors send
commands (:mod:`sandtray.contract.commands`) and read snapshots and the event log. Time is virtual: each
:meth:`Session.tick` advances it by ``tick_s``; a headless run ticks as fast as it can, the GUI runner
paces ticks to the wall clock.

One decision step:

* the learner proposes (not while the robot acts, the supervisor composes an action, a proposal is
  on screen, or within ``proposal_gap_s`` of the previous one); actions involving a dead animal are
  no candidates (nobody said anything about them, so nothing is learned); what the learner sees is
  the learner mode's perspective (:mod:`sandtray.perspective`);
* *supervised*: the proposal is offered for ``window_s``; whether it runs and what the learner
  stores for each answer (no reaction, *Do it*, *Cancel*, *Not now*, *Remove*, marks and reasons)
  and for a command of the supervisor's own is the SPARC rule, :mod:`sandtray.sparc`;
* *autonomous*: the robot executes its own proposals; nothing is learned;
* *passive*: the robot does nothing.
"""

from __future__ import annotations

import queue
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

from partial_state import PartialStateLearner
from sandtray.actions import ActionCatalogue, UtterancePool
from sandtray.attendance import Attendance
from sandtray.child import ChildModel
from sandtray.contract import Answers, Command, check_condition
from sandtray.contract.events import (
    KnowledgeTested,
    RoundInterrupted,
    SessionStarted,
)
from sandtray.eventlog import EventLog
from sandtray.features import FeatureContext, FeatureSpace
from sandtray.foodweb import FoodWeb
from sandtray.game import GameRules, SandtrayGame
from sandtray.session.config import SessionConfig
from sandtray.session.quiet import QuietStrides
from sandtray.supervision import Supervisor


class Session(QuietStrides):
    """One supervised-autonomy session (pre-test, rounds, post-test) on a virtual clock.

    Its parts live in the modules of :mod:`sandtray.session`; this class sets the session up and
    runs it."""

    def __init__(
        self,
        *,
        web: FoodWeb,
        rules: GameRules,
        child: ChildModel,
        learner: PartialStateLearner,
        supervisors: Sequence[Supervisor] = (),
        config: SessionConfig | None = None,
        seed: int = 0,
        log: EventLog | None = None,
        meta: dict[str, Any] | None = None,
    ) -> None:
        self.config = config or SessionConfig()
        self.web = web
        self.game = SandtrayGame(web, rules=rules)
        self.features = FeatureSpace(web)
        self.catalogue = ActionCatalogue(web)
        self.context = FeatureContext(web)
        self._perspective = None
        need = (self.perspective.n_features, self.perspective.n_actions)
        if (learner.n_features, learner.n_actions) != need:
            raise ValueError(
                f"learner has {learner.n_features} features and {learner.n_actions} actions; this game "
                f"in learner mode {self.config.mode.name} needs {need[0]} and {need[1]}"
            )
        self.learner = learner
        self._fresh_threshold = learner.threshold
        self.child = child
        self.supervisors = list(supervisors)
        self.log = log or EventLog()
        self.meta = meta or {}
        self.seed = seed
        streams = np.random.SeedSequence(seed).spawn(3)
        self._child_rng = np.random.default_rng(streams[0])
        self._layout_rng = np.random.default_rng(streams[1])
        self._speech = UtterancePool(np.random.default_rng(streams[2]))
        self.condition = check_condition(self.config.condition)
        self.window_s = self.config.window_s
        self.commands = queue.SimpleQueue()
        self.round = 0
        self.paused = False
        self.finished = False
        self.started = False
        self._tick_in_round = 0
        self._pending = None
        self._running = None
        self._queued = None
        self._selecting = False
        self._composed = None
        self._last_proposal_t = -np.inf
        self._waited = False
        self._news_t = -np.inf
        self._alone_next_t = -np.inf
        self._alone_repeat = None
        self._next_proposal_id = 1
        self._state = None
        self._deeds = []
        self._outcomes = []
        self._last_child_touch = None
        self._recent = deque(maxlen=50)
        self._board = None
        self._attending = True
        self._attendance = Attendance()
        self._undoable = None
        self.robot_link = None
        self._waiting = None
        self._screen_present = False
        for sup in self.supervisors:
            self.log.subscribe(sup.observe)
        self.log.subscribe(self._recent.append)
        self.log.subscribe(lambda event: self.perspective.observe(event))

    def submit(self, command: Command) -> None:
        """Thread-safe: queue a command for the next tick (GUI callbacks and sockets use this)."""
        self.commands.put(command)

    def interrupt(self) -> None:
        """Record that the session stops in the middle of a round (Ctrl-C): a ``round_interrupted``
        event with the round's real points and time, so its summary is not zero. Call it once the
        session no longer ticks. A resumed session goes on with the round (its ``round_end`` comes
        later); a finished one records nothing."""
        if not self.started or self.finished or self.round <= 0 or self.game.over:
            return
        self._emit(RoundInterrupted(points=self.game.points, game=self.game.snapshot()))

    def answer(self, answers: Answers) -> None:
        """Log a questionnaire: queued while the session runs; once it is over nobody ticks any
        more, so the caller (the tablet, after ``session_end``) is then the log's only writer."""
        if self.finished:
            self._answers(answers)
        else:
            self.submit(answers)

    def start(self) -> None:
        """Log the session's start and the pre-test, and start round 1."""
        if self.started:
            return
        self.started = True
        self.child.begin(self.web, self._child_rng)
        self._emit(
            SessionStarted(
                seed=self.seed,
                condition=self.condition,
                rounds=self.config.rounds,
                tick_s=self.config.tick_s,
                window_s=self.window_s,
                proposal_gap_s=self.config.proposal_gap_s,
                items=list(self.web.names),
                n_features=self.perspective.n_features,  # what the learner sees, in its mode
                n_actions=self.perspective.n_actions,
                memory_instances=len(self.learner),
                meta=self.meta,
            )
        )
        if self.plays_on_screen:
            self._waiting = "pre_test"  # round 1 starts once the child answered the test
            return
        self._emit(KnowledgeTested(phase="pre", score=self.child.knowledge()))
        self._start_round(1)

    def run(self, *, on_tick: Any = None, every_tick: bool = False) -> None:
        """Run the whole session headless, as fast as possible: after each tick, the quiet ticks
        that follow are passed in one stride (:mod:`sandtray.session.quiet`; the same log as
        ``every_tick=True``, which plays them one by one). ``on_tick`` is called after each tick
        and its stride."""
        self.start()
        while self.tick():
            if not every_tick:
                self.stride()
            if on_tick is not None:
                on_tick(self)

    def tick(self) -> bool:
        """Advance one step. Returns False once the session is over."""
        if not self.started:
            self.start()
        if self.finished:
            return False
        self._watch_screen()
        if self.paused or self.waiting is not None:  # the game holds; commands are still heard
            self._apply_commands()
            return not self.finished
        self._state = None
        self._tick_in_round += 1
        dt = self.config.tick_s
        self.context.decay(dt)
        self._game_events(self.game.step(dt))
        if self.game.over:
            self._end_round(self._end_reason())
            return not self.finished
        self._finish_robot_action()
        self._child_turn()
        if self.game.over:
            self._end_round(self._end_reason())
            return not self.finished
        self._apply_commands()
        if self.finished or self.paused:
            return not self.finished
        self._check_attending()
        self._check_deadline()
        self._start_queued()
        self._maybe_propose()
        return not self.finished
