"""A teaching session in Sophie's Kitchen: SPARC or Interactive RL around one Q-learner, then a test.

Seed 000 (4.2, Algorithm 1) describes both methods; the timing they share here is one *window* per
robot step, ``window_s`` (2 s) long, in which the teacher may act, followed by the action itself
(``action_s``):

* **SPARC**: the window opens with the robot's proposal (its greedy action), shown by its gaze at the
  action's object or location. A tap on any object or location during the window commands the action
  it asks for (:func:`~kitchen.world.action_for`), which runs at once and earns +0.5; with no command
  the proposal runs when the window closes and earns +0.25.
* **Interactive RL**: the window follows each action; the teacher may reward that action (a slider
  value in [-1, 1]) and guide the next by tapping an object at the robot's location
  (:func:`~kitchen.world.guidance_for`), which the robot then does at once. The robot shows its
  uncertainty by looking at the objects of its equally valued best actions. When the window closes
  the last action is updated with the environment's reward plus the teacher's, and the robot does
  its greedy action, or, after a negative reward, the action that undoes the last one.

In both the learner's reward is the teacher's part plus the environment's (-0.04 a step, +1 success,
-1 failure). *Sophie is ready* (or the 25-minute limit) ends teaching; the robot then acts alone,
greedily and without learning, from the initial state until an absorbing state, the teacher stops
it, or ``test_max_steps``.

The session is the one writer: teachers (a person's browser, or a simulated teacher) only return
inputs from :meth:`Teacher.poll`; every change is an event in the :class:`~sandtray.eventlog.EventLog`
and the metrics are computed from it (:mod:`kitchen.metrics`). Nothing moves, and no time passes,
while the teacher is not attending, so the robot never acts with nobody watching.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any, Literal, Protocol

import numpy as np

from kitchen.learner import ALPHA, GAMMA, QLearner
from kitchen.world import (
    Kitchen,
    KitchenState,
    action_for,
    available,
    guidance_for,
    target_of,
    undo_of,
)
from sandtray.contract import Answers
from sandtray.eventlog import EventLog

Method = Literal["sparc", "irl"]
METHODS: tuple[str, ...] = ("sparc", "irl")
Phase = Literal["teaching", "testing", "done"]
Source = Literal["proposed", "commanded", "guided", "greedy", "undo", "test"]
KitchenEvent = Literal[
    "kitchen_start", "window", "window_close", "input", "execute", "update", "episode_end",
    "episode_start", "teaching_end", "test_start", "test_end", "session_end", "questionnaire",
    "supervision_lost", "supervision_resumed",
]  # fmt: skip
"""Every ``type`` a kitchen session's log can hold (docs/kitchen.md lists them; a test checks)."""


# ------------------------------------------------------------------------------------ inputs
@dataclass(frozen=True)
class Tap:
    """A tap on an object or location: a command (SPARC) or guidance (IRL) in window ``window``."""

    target: str
    window: int | None = None
    """The window the teacher saw when tapping; a tap meant for a closed window is refused as late
    (None: whatever window is open; 0: no window was on screen, refused as such)."""


@dataclass(frozen=True)
class Reward:
    """Interactive RL's slider: a reward in [-1, 1] for the action before window ``window``."""

    value: float
    window: int | None = None


@dataclass(frozen=True)
class Ready:
    """*Sophie is ready*: end teaching and start the test."""


@dataclass(frozen=True)
class StopTest:
    """Stop the test run (e.g. the robot is stuck in a loop)."""


Input = Tap | Reward | Ready | StopTest


# ------------------------------------------------------------------------------------ views
@dataclass(frozen=True)
class WindowView:
    """The open window as a teacher sees it."""

    id: int
    opened_at: float
    deadline: float
    proposal: str | None
    """SPARC: the action about to run (None in Interactive RL, whose intention is not shown)."""
    gaze: tuple[str, ...]
    """What the robot looks at: the proposal's target (SPARC), the targets of its equally valued
    best actions when there are several (IRL), or nothing."""
    rewardable: str | None
    """IRL: the action the slider rewards in this window."""

    @property
    def offered_at(self) -> float:
        return self.opened_at

    @property
    def awaits_sight(self) -> bool:
        """A kitchen window counts down from when it opens."""
        return False

    @property
    def window_start(self) -> float:
        return self.opened_at


@dataclass(frozen=True)
class KitchenView:
    """A read-only snapshot of the session, made once per tick."""

    t: float
    method: Method
    phase: Phase
    state: KitchenState
    episode: int
    window: WindowView | None
    last: tuple[KitchenState, str, KitchenState] | None
    """The last executed step (before, action, after)."""
    busy_until: float
    failures: int
    successes: int
    inputs: int
    performance: int | None


class Teacher(Protocol):
    """Anyone who teaches Sophie: a person's browser or a simulated teacher."""

    @property
    def attending(self) -> bool:
        """Whether somebody watches: the session stands still while nobody does."""

    def observe(self, event: Mapping[str, Any]) -> None:
        """Every logged event, in order."""

    def poll(self, view: KitchenView) -> Sequence[Input]:
        """Called once per tick: the inputs that are ready now."""


@dataclass(frozen=True)
class KitchenConfig:
    method: Method = "sparc"
    window_s: float = 2.0
    """The SPARC paper's 2 s; the same pace for Interactive RL's reward and guidance."""
    action_s: float = 0.5
    """How long an action takes on screen (not in the papers)."""
    tick_s: float = 0.1
    time_limit_s: float = 25 * 60.0
    """The study's hard limit on teaching (seed 000, 4.3)."""
    test_max_steps: int = 100
    passive_reward: float = 0.25
    commanded_reward: float = 0.5
    undo: bool = True
    """Interactive RL undoes the last action after a negative reward (seed 000, 3.1)."""
    alpha: float = ALPHA
    gamma: float = GAMMA

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        for name in ("window_s", "action_s", "tick_s", "time_limit_s"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")


@dataclass
class _Window:
    id: int
    opened_at: float
    deadline: float
    proposal: str | None
    gaze: tuple[str, ...]
    rewardable: tuple[KitchenState, str, KitchenState, float] | None
    """IRL: (before, action, after, environment reward) waiting for the teacher's reward."""
    human_reward: float | None = None

    def view(self) -> WindowView:
        rewarded = self.rewardable[1] if self.rewardable is not None else None
        return WindowView(
            self.id, self.opened_at, self.deadline, self.proposal, self.gaze, rewarded
        )


@dataclass
class _Counts:
    failures: int = 0
    successes: int = 0
    inputs: int = 0
    test_steps: int = 0
    test_best: int = 0


class KitchenSession:
    """Teaching, then the test, in virtual time: call :meth:`tick` until it returns False (or
    :meth:`run`). A real-time runner paces the same ticks to the wall clock for a person."""

    def __init__(
        self,
        teacher: Teacher,
        *,
        config: KitchenConfig | None = None,
        seed: int = 0,
        log: EventLog | None = None,
        teacher_name: str = "person",
        learner: QLearner[KitchenState] | None = None,
    ) -> None:
        self.config = config or KitchenConfig()
        self.teacher = teacher
        self.seed = seed
        self.log = log or EventLog()
        self.teacher_name = teacher_name
        self.rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(1)[0])
        self.learner = learner or QLearner(
            available, alpha=self.config.alpha, gamma=self.config.gamma
        )
        self.env = Kitchen()
        self.env.reset(seed=seed)
        self.t = 0.0
        self.phase: Phase = "teaching"
        self.episode = 1
        self.window: _Window | None = None
        self.busy_until = 0.0
        self.last: tuple[KitchenState, str, KitchenState] | None = None
        self.performance: int | None = None
        self._next_window = 1
        self._undo_next: str | None = None
        self._pending: tuple[KitchenState, str, KitchenState, float] | None = None
        self._reset_after_window = False
        self._attending = True
        self._started = False
        self.counts = _Counts()

    # ------------------------------------------------------------------------ running
    @property
    def finished(self) -> bool:
        return self.phase == "done"

    def start(self) -> None:
        if self._started:
            return
        self._started = True
        self._emit(
            "kitchen_start",
            method=self.config.method,
            seed=self.seed,
            teacher=self.teacher_name,
            config=asdict(self.config),
            state=self.env.state.key(),
        )

    def run(self) -> None:
        self.start()
        while self.tick():
            pass

    def view(self) -> KitchenView:
        c = self.counts
        return KitchenView(
            t=self.t, method=self.config.method, phase=self.phase, state=self.env.state,
            episode=self.episode, window=self.window.view() if self.window else None,
            last=self.last, busy_until=self.busy_until, failures=c.failures,
            successes=c.successes, inputs=c.inputs, performance=self.performance,
        )  # fmt: skip

    def tick(self) -> bool:
        """One step of ``tick_s``; False once the session is over."""
        self.start()
        if self.phase == "done":
            return False
        attending = self.teacher.attending
        if attending != self._attending:
            self._attending = attending
            self._emit("supervision_resumed" if attending else "supervision_lost")
        if not attending:
            return True  # nothing moves and no time passes while nobody watches
        self.t = round(self.t + self.config.tick_s, 9)
        for inp in self.teacher.poll(self.view()):
            self._handle(inp)
            if self.phase == "done":
                return False
        if self.t + 1e-9 < self.busy_until:
            return True
        if self.phase == "teaching":
            self._teach()
        elif self.phase == "testing":
            self._test_step()
        return self.phase != "done"

    # ------------------------------------------------------------------------ events
    def _emit(self, type_: KitchenEvent, **fields: Any) -> dict[str, Any]:
        ev = self.log.append(type_, t=self.t, **fields)
        self.teacher.observe(ev)
        return ev

    # ------------------------------------------------------------------------ inputs
    def _refuse(self, kind: str, reason: str, counted: bool, **fields: Any) -> None:
        if counted:
            self.counts.inputs += 1
        self._emit("input", kind=kind, result="refused", reason=reason, counted=counted, **fields)

    def _handle(self, inp: Input) -> None:
        teaching = self.phase == "teaching"
        if isinstance(inp, Ready):
            if not teaching:
                self._refuse("ready", "the test has already started", counted=False)
                return
            self._emit("input", kind="ready", result="accepted", counted=False)
            self._end_teaching("ready")
            return
        if isinstance(inp, StopTest):
            if self.phase != "testing":
                self._refuse("stop", "no test is running", counted=False)
                return
            self._emit("input", kind="stop", result="accepted", counted=False)
            self._end_test("stopped")
            return
        kind = (
            "reward"
            if isinstance(inp, Reward)
            else ("command" if self.config.method == "sparc" else "guidance")
        )
        what: dict[str, Any] = (
            {"value": inp.value} if isinstance(inp, Reward) else {"target": inp.target}
        )
        if not teaching:
            self._refuse(kind, "teaching is over: inputs are disabled", counted=False, **what)
            return
        w = self.window
        if inp.window == 0:
            why = "Sophie was busy: tap again when she shows what she will do next"
            self._refuse(kind, why, counted=True, **what)
            return
        if w is None or (inp.window is not None and inp.window != w.id):
            self._refuse(kind, "too late: that window has closed", counted=True, **what)
            return
        if isinstance(inp, Reward):
            self._reward(inp, w)
        else:
            self._tap(inp, w, kind)

    def _reward(self, inp: Reward, w: _Window) -> None:
        if self.config.method != "irl":
            why = "SPARC takes no rewards: let the action run or tap another"
            self._refuse("reward", why, counted=False, value=inp.value)
            return
        if not isinstance(inp.value, int | float) or not -1.0 <= float(inp.value) <= 1.0:
            self._refuse("reward", f"a reward must be a number in [-1, 1], got {inp.value!r}", False)  # fmt: skip
            return
        if w.rewardable is None:
            self._refuse("reward", "no action to reward yet", counted=True, value=float(inp.value))
            return
        w.human_reward = float(inp.value)
        self.counts.inputs += 1
        self._emit(
            "input", kind="reward", result="accepted", counted=True, value=w.human_reward,
            window=w.id, action=w.rewardable[1],
        )  # fmt: skip

    def _tap(self, inp: Tap, w: _Window, kind: str) -> None:
        s = self.env.state
        try:
            action = (
                action_for(s, inp.target)
                if self.config.method == "sparc"
                else guidance_for(s, inp.target)
            )
        except ValueError as e:
            self._refuse(kind, str(e), counted=False, target=str(inp.target))
            return
        if action is None:
            why = (
                "asks for nothing here"
                if self.config.method == "sparc"
                else "has no effect (guidance covers objects where Sophie is)"
            )
            self._refuse(kind, f"{inp.target} {why}", counted=True, target=inp.target)
            return
        self.counts.inputs += 1
        self._emit(
            "input", kind=kind, result="accepted", counted=True, target=inp.target, action=action,
            window=w.id,
        )  # fmt: skip
        if self.config.method == "sparc":
            self._close_window()
            self._execute(action, "commanded", self.config.commanded_reward)
        else:
            self._close_irl_window()
            self._undo_next = None  # the teacher's guidance comes before the robot's own undo
            self._execute(action, "guided", None)

    # ------------------------------------------------------------------------ teaching
    def _teach(self) -> None:
        if self.t + 1e-9 >= self.config.time_limit_s and self.window is None:
            self._end_teaching("time_limit")
            return
        if self.window is None:
            if self.config.method == "sparc":
                self._reset_if_due()
            self._open_window()
        elif self.t + 1e-9 >= self.window.deadline:
            if self.config.method == "sparc":
                proposal = self.window.proposal
                self._close_window()
                if proposal is not None:
                    self._execute(proposal, "proposed", self.config.passive_reward)
            else:
                self._close_irl_window()
                if not self._reset_if_due():
                    action, source = self._irl_next()
                    if action is not None:
                        self._execute(action, source, None)

    def _open_window(self) -> None:
        s = self.env.state
        method = self.config.method
        proposal: str | None = None
        gaze: tuple[str, ...] = ()
        rewardable = None
        if method == "sparc":
            proposal = self.learner.choose(s, self.rng)
            gaze = (target_of(s, proposal),) if proposal is not None else ()
        else:
            best = self.learner.best(s)
            if len(best) > 1:
                gaze = tuple(dict.fromkeys(target_of(s, a) for a in best))
            rewardable = self._pending
            self._pending = None
        w = _Window(
            id=self._next_window, opened_at=self.t, deadline=round(self.t + self.config.window_s, 9),
            proposal=proposal, gaze=gaze, rewardable=rewardable,
        )  # fmt: skip
        self._next_window += 1
        self.window = w
        self._emit(
            "window", id=w.id, state=s.key(), proposal=proposal, gaze=list(gaze),
            deadline=w.deadline, rewardable=w.rewardable[1] if w.rewardable else None,
            episode=self.episode,
        )  # fmt: skip

    def _close_window(self) -> None:
        if self.window is not None:
            self._emit("window_close", id=self.window.id)
        self.window = None

    def _close_irl_window(self) -> None:
        """Update the rewarded action with the environment's reward plus the teacher's."""
        w = self.window
        if w is None:
            return
        self._close_window()
        if w.rewardable is None:
            return
        before, action, after, env_r = w.rewardable
        human = w.human_reward
        self._update(before, action, env_r + (human or 0.0), env=env_r, teacher=human)
        if self.config.undo and human is not None and human < 0:
            self._undo_next = undo_of(before, action, after)

    def _irl_next(self) -> tuple[str | None, Source]:
        s = self.env.state
        undo, self._undo_next = self._undo_next, None
        if undo is not None and undo in available(s):
            return undo, "undo"
        return self.learner.choose(s, self.rng), "greedy"

    def _reset_if_due(self) -> bool:
        if not self._reset_after_window:
            return False
        self._reset_after_window = False
        self._undo_next = None
        self.env.reset()
        self.episode += 1
        self._emit("episode_start", episode=self.episode, state=self.env.state.key())
        return True

    def _update(
        self, s: KitchenState, a: str, r: float, *, env: float, teacher: float | None
    ) -> None:
        old, new = self.learner.update(s, a, r)
        self._emit(
            "update", state=s.key(), action=a, reward=round(r, 6), env=env, teacher=teacher,
            q_before=round(old, 6), q_after=round(new, 6),
        )  # fmt: skip

    def _execute(self, action: str, source: Source, teacher_reward: float | None) -> None:
        before = self.env.state
        after, env_r, terminated, _, info = self.env.step(action)
        self.last = (before, action, after)
        self.busy_until = round(self.t + self.config.action_s, 9)
        self._emit(
            "execute", action=action, source=source, target=target_of(before, action),
            before=before.key(), after=after.key(), env_reward=env_r, progress=after.progress,
        )  # fmt: skip
        if self.phase == "testing":
            return
        if self.config.method == "sparc":
            assert teacher_reward is not None
            self._update(before, action, teacher_reward + env_r, env=env_r, teacher=teacher_reward)
        else:
            self._pending = (before, action, after, env_r)
        if terminated:
            if after.outcome == "failure":
                self.counts.failures += 1
            else:
                self.counts.successes += 1
            self._emit(
                "episode_end", episode=self.episode, outcome=after.outcome,
                failure=info["failure"], progress=after.progress,
            )  # fmt: skip
            # SPARC restarts once the action has played; IRL after the window in which the teacher
            # may still reward the action that ended the episode
            self._reset_after_window = True

    def _end_teaching(self, reason: str) -> None:
        if self.config.method == "irl":
            self._close_irl_window()
        else:
            self._close_window()
        self._pending = None
        self._reset_after_window = False
        self._emit(
            "teaching_end", reason=reason, episodes=self.episode, failures=self.counts.failures,
            successes=self.counts.successes, inputs=self.counts.inputs,
        )  # fmt: skip
        self.phase = "testing"
        self.env.reset()
        self.last = None
        self.busy_until = self.t
        self._emit("test_start", state=self.env.state.key())

    # ------------------------------------------------------------------------ testing
    def _test_step(self) -> None:
        s = self.env.state
        if s.terminal:
            self._end_test(str(s.outcome))
            return
        if self.counts.test_steps >= self.config.test_max_steps:
            self._end_test("step_limit")
            return
        action = self.learner.choose(s, self.rng)
        assert action is not None
        self.counts.test_steps += 1
        self._execute(action, "test", None)
        self.counts.test_best = max(self.counts.test_best, self.env.state.progress)

    def answer(self, answers: Answers) -> None:
        """Log a questionnaire the teacher answered after the test (e.g. the NASA-TLX of
        :mod:`sandtray.questionnaire`, in the Sandtray's ``questionnaire`` event). Only once the
        session is over: nobody ticks it then, so the caller is the log's only writer."""
        if not self.finished:
            raise ValueError("the questionnaire comes after the test: the session is not over")
        self._emit(
            "questionnaire", name=answers.name, phase=answers.phase, answers=dict(answers.answers),
            score=answers.score,
        )  # fmt: skip

    def _end_test(self, reason: str) -> None:
        self.performance = self.counts.test_best
        s = self.env.state
        self._emit(
            "test_end", reason=reason, performance=self.performance, steps=self.counts.test_steps,
            outcome=s.outcome, failure=s.failure,
        )  # fmt: skip
        self.phase = "done"
        self._emit("session_end")
        # the teacher sees the final view once; anything it sends now is refused, as in the test
        for inp in self.teacher.poll(self.view()):
            self._refuse(type(inp).__name__.lower(), "the session is over", counted=False)
