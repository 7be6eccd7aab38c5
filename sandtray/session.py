"""The SPARC session: the game, a child, the learner and its supervisors, one tick at a time.

The session is the one writer: only it touches the game and the learner. Supervisors send
commands (:mod:`sandtray.supervision`) and read snapshots and the event log. Time is virtual: each
:meth:`Session.tick` advances it by ``tick_s``; a headless run ticks as fast as it can, the GUI runner
paces ticks to the wall clock.

One decision step:

* the learner proposes (not while the robot acts, the supervisor composes an action, a proposal is
  on screen, or within ``proposal_gap_s`` of the previous one); actions involving a dead animal are
  no candidates (nobody said anything about them, so nothing is learned); what the learner sees is
  the learner mode's perspective (:mod:`sandtray.perspective`);
* *supervised*: the proposal is offered for ``window_s``. No reaction: executed, +1 on its partial
  state. Cancel: not executed, -1. Skip ("not now"): not executed, +1 for *wait* on that partial
  state (or -1 for the action, as the mode says). Do it: executed at once, +1. Remove: not
  executed, the closest instance deleted. A response may mark the items or features that made it
  wrong: the reward then rests on those.
  A selected action is executed with +1 on the mask of the items the supervisor highlighted (a
  proposal on screen is withdrawn);
* *autonomous*: the robot executes its own proposals; nothing is learned;
* *passive*: the robot does nothing.
"""

from __future__ import annotations

import queue
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from partial_state import PartialStateLearner
from sandtray.actions import ActionCatalogue, RobotAction, UtterancePool
from sandtray.attendance import EVIDENCE_S, Attendance
from sandtray.child import ChildModel, ChildPerception, RobotDeed
from sandtray.eventlog import EventLog
from sandtray.events import EventType
from sandtray.features import FeatureContext, FeatureSpace
from sandtray.foodweb import FoodWeb
from sandtray.game import GameEvent, GameRules, SandtrayGame
from sandtray.modes import SPARC_2019, LearnerMode
from sandtray.perspective import Perspective, make_perspective
from sandtray.supervision import (
    CONDITIONS,
    UNDO_WINDOW_S,
    Answers,
    ChildTouch,
    Command,
    Control,
    ProposalView,
    Respond,
    RobotLink,
    RobotReport,
    Seen,
    Select,
    Selecting,
    SessionView,
    Supervisor,
    Undo,
)


@dataclass(frozen=True)
class SessionConfig:
    rounds: int = 4
    tick_s: float = 0.1
    condition: str = "supervised"
    window_s: float | None = 2.0
    """Seconds a proposal waits before executing by itself; None: never."""
    proposal_gap_s: float = 2.0
    jitter: float = 0.02
    require_supervisor: bool = True
    """Safety interlock: the robot's own actions run only while some supervisor is attending."""
    robot_timeout_s: float = 5.0
    """With a robot link: seconds beyond an action's duration before an unreported action fails."""
    mode: LearnerMode = SPARC_2019
    """The learner mode: here, how the mask of a supervisor's command is built."""


@dataclass(frozen=True)
class Board:
    """The board as plain Python values at one version of the game."""

    version: int
    positions: dict[str, tuple[float, float]]
    energies: dict[str, float]
    alive: frozenset[str]


@dataclass
class _Pending:
    id: int
    action: RobotAction
    state: np.ndarray
    mask: np.ndarray
    similarity: float
    expected_reward: float
    offered_at: float
    deadline: float | None
    destination: tuple[float, float] | None
    highlights: tuple[str, ...]
    awaits_sight: bool = False
    """The countdown starts when the supervisor's page shows the proposal (:class:`Seen`)."""
    shown_at: float | None = None
    """Game time of the :class:`Seen` that started the countdown: it runs by itself only on a sign
    of life after that (the page was alive once it showed the proposal, not only before)."""


@dataclass
class _Running:
    action: RobotAction
    source: str
    ends_at: float
    destination: tuple[float, float] | None
    execution: int | None = None
    """``seq`` of the execute event when a linked robot performs it (its report ends the action)."""


class Session:
    """One supervised-autonomy session (pre-test, rounds, post-test) on a virtual clock."""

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
        if self.config.condition not in CONDITIONS:
            raise ValueError(
                f"unknown condition {self.config.condition!r}; allowed: {', '.join(CONDITIONS)}"
            )
        self.web = web
        self.game = SandtrayGame(web, rules=rules)
        self.features = FeatureSpace(web)
        self.catalogue = ActionCatalogue(web)
        self.context = FeatureContext(web)
        self._perspective: tuple[LearnerMode, Perspective] | None = None
        need = (self.perspective.n_features, self.perspective.n_actions)
        if (learner.n_features, learner.n_actions) != need:
            raise ValueError(
                f"learner has {learner.n_features} features and {learner.n_actions} actions; this game "
                f"in learner mode {self.config.mode.name} needs {need[0]} and {need[1]}"
            )
        self.learner = learner
        # what "reset memory" starts again from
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
        self.condition = self.config.condition
        self.window_s = self.config.window_s
        self.commands: queue.SimpleQueue[Command] = queue.SimpleQueue()
        self.round = 0
        self.paused = False
        self.finished = False
        self.started = False
        self._tick_in_round = 0
        self._pending: _Pending | None = None
        self._running: _Running | None = None
        self._queued: tuple[RobotAction, tuple[str, ...]] | None = None
        self._selecting = False
        self._last_proposal_t = -np.inf
        self._alone_next_t = -np.inf
        self._next_proposal_id = 1
        self._state: np.ndarray | None = None
        self._deeds: list[RobotDeed] = []
        self._outcomes: list[tuple[str, tuple[str, ...]]] = []
        self._last_child_touch: tuple[str, float] | None = None
        self._recent: deque[dict[str, Any]] = deque(maxlen=50)
        self._board: Board | None = None
        self._watched = True
        self._attendance = Attendance()
        self._undoable: tuple[int, float, RobotAction, int] | None = None
        """(round, time, action, instance) of the supervisor's last command, while it can be undone."""
        self.robot_link: RobotLink | None = None
        """A robot outside the process that performs the actions (None: the nominal durations)."""
        for sup in self.supervisors:
            self.log.subscribe(sup.observe)
        self.log.subscribe(self._recent.append)
        self.log.subscribe(lambda event: self.perspective.observe(event))

    # ================================================================================ running
    @property
    def t(self) -> float:
        return self.game.t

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
        self._emit("round_interrupted", points=self.game.points, game=self.game.snapshot())

    def answer(self, answers: Answers) -> None:
        """Log a questionnaire: queued while the session runs; once it is over nobody ticks any
        more, so the caller (the tablet, after ``session_end``) is then the log's only writer."""
        if self.finished:
            self._answers(answers)
        else:
            self.submit(answers)

    def _answers(self, cmd: Answers) -> None:
        self._emit(
            "questionnaire", name=cmd.name, phase=cmd.phase, answers=dict(cmd.answers),
            score=cmd.score,
        )  # fmt: skip

    def start(self) -> None:
        """Log the session's start and the pre-test, and start round 1."""
        if self.started:
            return
        self.started = True
        self.child.begin(self.web, self._child_rng)
        self._emit(
            "session_start",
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
            **self.meta,
        )
        self._emit("knowledge_test", phase="pre", score=self.child.knowledge())
        self._start_round(1)

    def run(self, *, on_tick: Any = None) -> None:
        """Run the whole session headless, as fast as possible."""
        self.start()
        while self.tick():
            if on_tick is not None:
                on_tick(self)

    def tick(self) -> bool:
        """Advance one step. Returns False once the session is over."""
        if not self.started:
            self.start()
        if self.finished:
            return False
        if self.paused:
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
        self._check_watch()
        self._check_deadline()
        self._start_queued()
        self._maybe_propose()
        return not self.finished

    # ================================================================================ views
    @property
    def perspective(self) -> Perspective:
        """What the learner sees, as the learner mode says (:mod:`sandtray.perspective`)."""
        mode = self.config.mode
        if self._perspective is None or self._perspective[0] != mode:
            view = make_perspective(
                mode, self.features, self.catalogue, world=lambda: (self.game, self.context)
            )
            self._perspective = (mode, view)
        return self._perspective[1]

    def state(self) -> np.ndarray:
        """The learner's view of this tick (computed once per tick)."""
        if self._state is None:
            self.context.gaze = self.child.gaze
            self._state = self.features.vector(self.game, self.context)
        return self._state

    def board(self) -> Board:
        """Positions, energies and the living items as plain Python, rebuilt only when the board
        changed (the child and every supervisor read it each tick)."""
        g = self.game
        if self._board is None or self._board.version != g.version:
            pos = g.positions.tolist()
            energies = g.energies.tolist()
            self._board = Board(
                version=g.version,
                positions={n: (p[0], p[1]) for n, p in zip(g.names, pos, strict=True)},
                energies=dict(zip(g.names, energies, strict=True)),
                alive=frozenset(n for n, e in zip(g.names, energies, strict=True) if e > 0),
            )
        return self._board

    def view(self) -> SessionView:
        g = self.game
        board = self.board()
        p = self._pending
        proposal = None
        if p is not None:
            proposal = ProposalView(
                id=p.id,
                action=p.action.key,
                sentence=p.action.sentence,
                subject=p.action.subject,
                target=p.action.target,
                destination=p.destination,
                highlights=p.highlights,
                similarity=p.similarity,
                expected_reward=p.expected_reward,
                offered_at=p.offered_at,
                deadline=p.deadline,
                features=self._feature_names(p.mask),
                awaits_sight=p.awaits_sight,
            )
        return SessionView(
            t=g.t,
            round=self.round,
            rounds=self.config.rounds,
            condition=self.condition,
            window_s=self.window_s,
            paused=self.paused,
            over=self.finished,
            points=g.points,
            positions=board.positions,
            energies=board.energies,
            alive=board.alive,
            animals=self.web.animals,
            proposal=proposal,
            robot_action=None if self._running is None else self._running.action.key,
            robot_busy_until=-1.0 if self._running is None else self._running.ends_at,
            child_gaze=self.child.gaze,
            last_child_touch=self._last_child_touch,
            recent=tuple(self._recent),
        )

    # ================================================================================ rounds
    def _start_round(self, index: int) -> None:
        self.round = index
        self._tick_in_round = 0
        self.game.reset(seed=self._layout_rng, jitter=self.config.jitter)
        self.context.reset()
        self.child.start_round(index)
        self._last_proposal_t = -np.inf
        self._alone_next_t = -np.inf
        self._last_child_touch = None
        self._emit("round_start", game=self.game.snapshot())
        if self._selecting:
            # whatever the supervisor was composing belonged to the round that ended
            self._selecting = False
            self._emit("selecting", active=False, reason="round_start")

    def _end_reason(self) -> str:
        if len(self.game.dead) >= self.game.rules.deaths_to_end:
            return "deaths"
        return "time_limit"

    def _end_round(self, reason: str) -> None:
        if self._pending is not None:
            self._emit(
                "response",
                proposal=self._pending.id,
                response="withdrawn",
                reason="round_end",
                latency=self.t - self._pending.offered_at,
            )
            self._pending = None
        if self._running is not None:
            self._emit("robot_interrupted", action=self._running.action.key, reason="round_end")
            self._running = None
        self._queued = None
        self._emit("round_end", reason=reason, points=self.game.points, game=self.game.snapshot())
        if self.round >= self.config.rounds:
            self._emit("knowledge_test", phase="post", score=self.child.knowledge())
            self._emit("session_end", game=self.game.snapshot(), memory_instances=len(self.learner))
            self.finished = True
        else:
            self._start_round(self.round + 1)

    # ================================================================================ world
    def _emit(self, type_: EventType, **fields: Any) -> dict[str, Any]:
        return self.log.append(type_, round=self.round, t=self.game.t, **fields)

    def _game_events(self, events: list[GameEvent]) -> None:
        for ev in events:
            self.context.observe(ev)
            if ev.kind == "round_end":
                continue
            if ev.kind in ("eat", "failed_interaction", "death"):
                self._outcomes.append((ev.kind, ev.items))
            if ev.kind == "touch" and ev.data.get("by") == "child":
                self._last_child_touch = (ev.items[0], ev.t)
            self._emit("game", kind=ev.kind, items=list(ev.items), **ev.data)

    def _child_turn(self) -> None:
        g = self.game
        board = self.board()
        perception = ChildPerception(
            t=g.t,
            dt=self.config.tick_s,
            positions=board.positions,
            energies=board.energies,
            alive=board.alive,
            robot=tuple(self._deeds),
            outcomes=tuple(self._outcomes),
            robot_holding=self._running.action.subject
            if self._running is not None and self._running.action.is_move
            else None,
        )
        self._deeds.clear()
        self._outcomes.clear()
        move = self.child.act(perception)
        if move is None:
            return
        if not g.is_alive(move.animal) or not g.is_animal[g.item(move.animal)]:
            self._emit(
                "error",
                source="child",
                message=f"child tried to move {move.animal!r}, which cannot move",
            )
            return
        self._state = None
        self._emit("child_move", animal=move.animal, x=move.x, y=move.y, target=move.target)
        self._game_events(g.child_move(move.animal, move.x, move.y))

    # ================================================================================ commands
    def _apply_commands(self) -> None:
        commands: list[Command] = []
        while True:
            try:
                commands.append(self.commands.get_nowait())
            except queue.Empty:
                break
        if self.supervisors:
            view = self.view()
            for sup in self.supervisors:
                commands.extend(sup.poll(view))
        for cmd in commands:
            try:
                self._apply(cmd)
            except (KeyError, ValueError, TypeError) as e:
                self._emit(
                    "error",
                    source="supervisor",
                    command=_describe(cmd),
                    message=str(e).strip("'\""),
                )

    def _apply(self, cmd: Command) -> None:
        if isinstance(cmd, Control):
            self._control(cmd)
        elif isinstance(cmd, Answers):
            self._answers(cmd)
        elif isinstance(cmd, RobotReport):
            self._robot_report(cmd)
        elif self.paused:
            raise ValueError("the session is paused; resume it first")
        elif isinstance(cmd, Respond):
            self._respond(cmd)
        elif isinstance(cmd, Select):
            self._select(cmd)
        elif isinstance(cmd, ChildTouch):
            self._child_touch(cmd)
        elif isinstance(cmd, Seen):
            self._seen(cmd)
        elif isinstance(cmd, Undo):
            self._undo(cmd)
        elif isinstance(cmd, Selecting):
            if cmd.active != self._selecting:
                self._selecting = cmd.active
                self._emit("selecting", active=cmd.active)
            p = self._pending
            if (
                cmd.active
                and cmd.hold_proposal
                and p is not None
                and (p.deadline is not None or p.awaits_sight)
            ):
                # The supervisor is correcting the proposal on screen: it must not run under their
                # fingers. It now waits for an explicit response or their own action.
                p.deadline = None
                p.awaits_sight = False
                self._emit("countdown_stopped", proposal=p.id, reason="supervisor composing")
        else:
            raise TypeError(f"not a command: {cmd!r}")

    def _control(self, cmd: Control) -> None:
        name, value = cmd.name, cmd.value
        if name == "pause":
            self.paused = True
        elif name == "resume":
            self.paused = False
        elif name == "next_round":
            self._emit("control", name=name, value=value)
            self._end_round("next_round")
            return
        elif name == "condition":
            if value not in CONDITIONS:
                raise ValueError(f"unknown condition {value!r}; allowed: {', '.join(CONDITIONS)}")
            self.condition = value
            if value != "supervised" and self._pending is not None:
                self._withdraw("condition")
        elif name == "window":
            if value is not None and (not isinstance(value, int | float) or value <= 0):
                raise ValueError(
                    f"window must be a positive number of seconds or None (never), got {value!r}"
                )
            self.window_s = None if value is None else float(value)
        elif name == "child_speed":
            if not isinstance(value, int | float) or value <= 0:
                raise ValueError(f"child speed must be a positive number, got {value!r}")
            if hasattr(self.child, "speed"):
                self.child.speed = float(value)
        elif name == "save_memory":
            try:
                self.learner.save(Path(value))
            except OSError as e:  # a bad path is the command's error, not the session's
                raise ValueError(f"{value}: cannot save the memory: {e.strerror or e}") from None
        elif name == "load_memory":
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
        elif name == "reset_memory":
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
        else:
            raise ValueError(f"unknown control {name!r}")
        self._emit("control", name=name, value=value if not isinstance(value, Path) else str(value))

    def _respond(self, cmd: Respond) -> None:
        p = self._pending
        if p is None or p.id != cmd.proposal:
            current = "none" if p is None else str(p.id)
            raise ValueError(f"proposal {cmd.proposal} is not on screen (current: {current})")
        if cmd.response not in ("cancel", "skip", "do_it", "remove"):
            raise ValueError(
                f"unknown response {cmd.response!r}; allowed: cancel, skip, do_it, remove"
            )
        mask = p.mask
        if cmd.marked:
            if cmd.response == "remove":
                raise ValueError("remove deletes an instance: it takes no marked items or features")
            mask = self.perspective.marked_mask(p.action, cmd.marked)
        self._pending = None
        self._emit(
            "response",
            proposal=p.id,
            response=cmd.response,
            latency=round(self.t - p.offered_at, 9),
        )
        marked = list(cmd.marked) if cmd.marked else None
        if cmd.response == "cancel":
            self._reward(
                p.action, p.state, mask, -1.0, source="cancel", proposal=p.id, marked=marked
            )
        elif cmd.response == "skip":
            not_now = self.config.mode.not_now
            if not_now in ("refuse", "refuse_wait"):
                self._reward(
                    p.action, p.state, mask, -1.0, source="skip", proposal=p.id, marked=marked
                )
            if not_now in ("wait", "refuse_wait"):
                wait = self.catalogue.wait
                if not_now == "refuse_wait":  # the moment as the proposal saw it, on wait's mask
                    mask = self.perspective.mask_for(wait, ())
                self._reward(wait, p.state, mask, 1.0, source="skip", proposal=p.id, marked=marked)
        elif cmd.response == "do_it":
            self._reward(p.action, p.state, mask, 1.0, source="do_it", proposal=p.id, marked=marked)
            self._execute(p.action, source="proposal", proposal=p.id)
        else:
            removed = self.learner.remove_closest(
                self.perspective.learner_action(p.action), p.state
            )
            self._emit("memory_remove", proposal=p.id, action=p.action.key, instance=removed)

    def _undo(self, cmd: Undo) -> None:
        """Take back the last command: stop the robot doing it, forget what it taught, log it."""
        u = self._undoable
        if u is None or u[0] != self.round or u[2].key != cmd.action:
            raise ValueError(f"{cmd.action} is not the last command; only that one can be undone")
        _, at, action, instance = u
        if self.t - at > UNDO_WINDOW_S + 1e-9:
            raise ValueError(f"{cmd.action} was sent more than {UNDO_WINDOW_S:g} s ago")
        self._undoable = None
        stopped = False
        r = self._running
        if r is not None and r.source == "teacher" and r.action.key == action.key:
            self._running = None
            self._emit("robot_interrupted", action=action.key, reason="undo")
            stopped = True
        if self._queued is not None and self._queued[0].key == action.key:
            self._queued = None
            stopped = True
        try:
            self.learner.remove(instance)
        except (KeyError, ValueError):
            instance = -1  # already gone (a memory reset or removal in between)
        self._emit("undo", action=action.key, instance=None if instance < 0 else instance,
                   stopped=stopped)  # fmt: skip

    def _seen(self, cmd: Seen) -> None:
        """The supervisor's page shows the proposal: a full window from now (never a shorter one)."""
        p = self._pending
        if p is None or p.id != cmd.proposal or self.window_s is None:
            return  # gone already (its answer says so), or no countdown at all
        if not p.awaits_sight and p.deadline is None:
            return  # the supervisor stopped its countdown: it waits for them
        deadline = round(self.t + self.window_s, 9)
        if p.deadline is not None and deadline <= p.deadline + 1e-9:
            return
        p.deadline = deadline
        p.awaits_sight = False
        p.shown_at = self.t
        self._emit("countdown_started", proposal=p.id, deadline=deadline)

    def _select(self, cmd: Select) -> None:
        self._selecting = False
        action = self.catalogue.get(cmd.action)
        items = tuple(self.features.check_items(cmd.items))
        dead = [i for i in action.items if i in self.web.animals and not self.game.is_alive(i)]
        if dead:
            raise ValueError(f"{action.key} involves {', '.join(dead)}, which is dead")
        if self.condition == "passive":
            raise ValueError(
                "the robot is passive in this condition; switch to supervised to command it"
            )
        state = self.perspective.state_of(action, self.state())
        mask = self.perspective.mask_for(action, items)
        if self._pending is not None:
            p = self._pending
            how = "corrected" if p.action.id == action.id else "superseded"
            self._pending = None
            self._emit(
                "response", proposal=p.id, response=how, latency=round(self.t - p.offered_at, 9)
            )
        instance = self._reward(action, state, mask, 1.0, source="teacher", highlights=list(items))
        self._undoable = (self.round, self.t, action, instance)
        if self._running is not None:
            self._queued = (action, items)
            self._emit("queued", action=action.key, until=self._running.ends_at)
        else:
            self._execute(action, source="teacher")

    def _withdraw(self, reason: str, *, response: str = "withdrawn") -> None:
        p = self._pending
        if p is not None:
            self._pending = None
            self._emit(
                "response",
                proposal=p.id,
                response=response,
                reason=reason,
                latency=round(self.t - p.offered_at, 9),
            )

    # ================================================================================ learning
    def _reward(
        self,
        action: RobotAction,
        state: np.ndarray,
        mask: np.ndarray,
        reward: float,
        *,
        source: str,
        proposal: int | None = None,
        highlights: list[str] | None = None,
        marked: list[str] | None = None,
    ) -> int:
        instance = self.learner.add(self.perspective.learner_action(action), state, mask, reward)
        fields: dict[str, Any] = {
            "action": action.key,
            "reward": reward,
            "source": source,
            "mask": np.flatnonzero(mask).tolist(),
            "instance": instance,
            "threshold": self.learner.threshold,
        }
        if proposal is not None:
            fields["proposal"] = proposal
        else:
            fields["state"] = state.tolist()
        if highlights is not None:
            fields["highlights"] = highlights
        if marked is not None:
            fields["marked"] = marked
        self._emit("reward", **fields)
        return instance

    def _feature_names(self, mask: np.ndarray) -> tuple[str, ...]:
        names = self.perspective.feature_names
        return tuple(names[i] for i in np.flatnonzero(mask))

    def _dead_animals(self) -> list[str]:
        return [a for a in self.web.animals if not self.game.is_alive(a)]

    def attended(self) -> bool:
        """Whether a supervisor is watching (always, with the interlock off)."""
        if not self.config.require_supervisor:
            return True
        return any(getattr(sup, "attending", True) for sup in self.supervisors)

    def _check_watch(self) -> None:
        """Someone watches: a supervisor attends and a sign of life is recent in game time (see
        :mod:`sandtray.attendance`), so a fast clock cannot outrun a silent supervisor."""
        attending = self._attendance.observe(self.supervisors, self.t)
        fresh = attending and self._attendance.fresh(self.t)
        watched = fresh or not self.config.require_supervisor
        if watched == self._watched:
            return
        self._watched = watched
        if watched:
            self._emit("supervision_resumed")
        elif attending:
            self._emit(
                "supervision_lost",
                reason=f"no sign of life from a supervisor for {EVIDENCE_S:g} s of game time: "
                "the robot holds",
            )
        else:
            self._emit("supervision_lost", reason="no supervisor attending: the robot holds")

    def _maybe_propose(self) -> None:
        if self.condition == "passive" or self._running is not None or self._selecting:
            return
        if not self._watched:
            return
        if self._pending is not None or self._queued is not None:
            return
        if self.t - self._last_proposal_t < self.config.proposal_gap_s - 1e-9:
            return
        if self.condition == "autonomous" and self.t < self._alone_next_t - 1e-9:
            return
        # Actions involving a dead animal are not candidates: nobody is asked about them, and the
        # learner is never rewarded for them.
        choice = self.perspective.choose(self.learner, self.state(), self._dead_animals())
        if choice is None:
            return
        action, state, proposal = choice.action, choice.state, choice.proposal
        self._last_proposal_t = self.t
        if action.kind == "wait":
            self._emit("robot_waits", similarity=proposal.similarity)
            return
        destination = self._destination(action)
        highlights = tuple(self.perspective.items_of(action, proposal.mask))
        pid = self._next_proposal_id
        self._next_proposal_id += 1
        supervised = self.condition == "supervised"
        deadline = None
        # a supervisor whose page may lag starts the countdown when it shows the proposal (Seen)
        awaits_sight = (
            supervised
            and self.window_s is not None
            and any(getattr(sup, "confirms_sight", False) for sup in self.supervisors)
        )
        if supervised and self.window_s is not None and not awaits_sight:
            deadline = round(self.t + self.window_s, 9)
        sight = {"awaits_sight": True} if awaits_sight else {}
        self._emit(
            "proposal",
            id=pid,
            action=action.key,
            sentence=action.sentence,
            similarity=proposal.similarity,
            expected_reward=proposal.expected_reward,
            reward=proposal.reward,
            threshold=proposal.threshold,
            highlights=list(highlights),
            mask=np.flatnonzero(proposal.mask).tolist(),
            features=list(self._feature_names(proposal.mask)),
            state=state.tolist(),
            deadline=deadline,
            destination=None if destination is None else list(destination),
            supervised=supervised,
            **sight,
        )
        if not supervised:
            self._execute(action, source="autonomous", proposal=pid)
            return
        self._pending = _Pending(
            pid,
            action,
            state.copy(),
            proposal.mask.copy(),
            proposal.similarity,
            proposal.expected_reward,
            self.t,
            deadline,
            destination,
            highlights,
            awaits_sight,
        )

    def _check_deadline(self) -> None:
        p = self._pending
        if p is None or p.deadline is None or self.t < p.deadline - 1e-9:
            return
        if not self._watched:
            self._withdraw("no supervisor attending: the robot holds", response="withheld")
            return
        shown = p.offered_at if p.shown_at is None else p.shown_at
        if self.config.require_supervisor and not self._attendance.covers(shown, self.t):
            self._withdraw(
                "no supervisor gave a sign of life since the proposal was shown: the robot holds",
                response="withheld",
            )
            return
        self._pending = None
        self._emit(
            "response", proposal=p.id, response="none", latency=round(self.t - p.offered_at, 9)
        )
        self._reward(p.action, p.state, p.mask, 1.0, source="no_reaction", proposal=p.id)
        self._execute(p.action, source="proposal", proposal=p.id)

    # ================================================================================ robot
    def _destination(self, action: RobotAction) -> tuple[float, float] | None:
        if not action.is_move:
            return None
        g = self.game
        positions = {
            n: (float(x), float(y)) for n, (x, y) in zip(g.names, g.positions, strict=True)
        }
        return self.catalogue.destination(action, positions)

    def _execute(self, action: RobotAction, *, source: str, proposal: int | None = None) -> None:
        dead = set(self._dead_animals()).intersection(action.items)
        if dead:
            self._emit("rejected", action=action.key, reason="dead animal", source=source)
            return
        destination = self._destination(action)
        utterance = self._speech.say(action) if action.kind != "wait" else ""
        event = self._emit(
            "execute",
            action=action.key,
            source=source,
            proposal=proposal,
            utterance=utterance,
            duration=action.duration_s,
            destination=None if destination is None else list(destination),
        )
        self.context.robot_acted(action.action_type, self.t)
        if source == "autonomous" and self.config.mode.alone_rhythm == "supervised":
            # alone, keep the rhythm of supervision: an answer window after each action
            self._alone_next_t = round(self.t + action.duration_s + (self.window_s or 0.0), 9)
        self._state = None
        self._deeds.append(RobotDeed(action.kind, action.subject, action.target, self.t))
        self._running = _Running(action, source, round(self.t + action.duration_s, 9), destination)
        link = self.robot_link
        if link is not None and link.connected and action.duration_s > 0:
            self._running.execution = int(event["seq"])
            limit = action.duration_s + self.config.robot_timeout_s
            self._running.ends_at = round(self.t + limit, 9)
        if action.duration_s <= 0:
            self._finish_robot_action()

    def _finish_robot_action(self) -> None:
        r = self._running
        if r is None:
            return
        if r.execution is not None:
            link = self.robot_link
            if link is None or not link.connected:
                self._running = None
                self._emit(
                    "robot_failed",
                    action=r.action.key,
                    execution=r.execution,
                    reason="robot disconnected",
                )
            elif self.t >= r.ends_at - 1e-9:
                self._running = None
                timeout = self.config.robot_timeout_s
                self._emit(
                    "robot_failed",
                    action=r.action.key,
                    execution=r.execution,
                    reason=f"timeout: the robot did not report within {timeout:g} s",
                )
            return
        if self.t < r.ends_at - 1e-9:
            return
        self._running = None
        self._complete_robot_action(r)

    def _complete_robot_action(self, r: _Running) -> None:
        if r.action.is_move and r.destination is not None and r.action.subject is not None:
            if self.game.is_alive(r.action.subject):
                self._state = None
                self._game_events(self.game.robot_move(r.action.subject, *r.destination))
            else:
                self._emit("robot_failed", action=r.action.key, reason=f"{r.action.subject} died")
                return
        self._emit("robot_done", action=r.action.key)

    def _start_queued(self) -> None:
        if self._queued is None or self._running is not None:
            return
        action, _ = self._queued
        self._queued = None
        self._execute(action, source="teacher")

    # ================================================================================ outside world
    def _robot_report(self, cmd: RobotReport) -> None:
        r = self._running
        if r is None or r.execution is None or r.execution != cmd.execution:
            current = "none" if r is None or r.execution is None else str(r.execution)
            raise ValueError(f"execution {cmd.execution} is not in progress (current: {current})")
        self._running = None
        if cmd.ok:
            self._complete_robot_action(r)
        else:
            self._emit(
                "robot_failed",
                action=r.action.key,
                execution=r.execution,
                reason=f"robot: {cmd.reason or 'failed'}",
            )

    def _child_touch(self, cmd: ChildTouch) -> None:
        g = self.game
        if g.over:
            raise ValueError("the round is over")
        if cmd.animal not in self.web.animals:
            animals = ", ".join(self.web.animals)
            raise ValueError(f"{cmd.animal!r} is not an animal; animals: {animals}")
        if not g.is_alive(cmd.animal):
            raise ValueError(f"{cmd.animal} is dead and cannot move")
        r = self._running
        if r is not None and r.action.is_move and r.action.subject == cmd.animal:
            raise ValueError(f"the robot is moving the {cmd.animal}")
        self._state = None
        self._emit(
            "child_move", animal=cmd.animal, x=cmd.x, y=cmd.y, target=None, source="touchscreen"
        )
        self._game_events(g.child_move(cmd.animal, cmd.x, cmd.y))
        if g.over:
            self._end_round(self._end_reason())

    # ================================================================================ resume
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


def _describe(cmd: object) -> str:
    return type(cmd).__name__ + repr(getattr(cmd, "__dict__", {}))
