"""The proposal lifecycle: the learner proposes, the supervisor sees, answers or overrides it, the
countdown runs it, and every answer becomes a rating of the learner (or takes one back).

Every proposal ends with exactly one ``response`` event: answered (cancel, skip, do it, remove),
none (the countdown ran out), corrected or superseded (the supervisor commanded an action), withheld
(nobody watched when it ran out) or withdrawn (round end, condition or memory change, resume).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from sandtray.actions import RobotAction
from sandtray.session.robot import RobotExecution
from sandtray.supervision import UNDO_WINDOW_S, Respond, Seen, Select, Selecting, Undo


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


class Proposals(RobotExecution):
    """Part of :class:`~sandtray.session.Session`: proposing, answering and rating."""

    def _maybe_propose(self) -> None:
        if self.condition == "passive" or self._running is not None or self._selecting:
            return
        if not self._attending:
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
        if not self._attending:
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
            if self.config.mode.not_now == "refuse":
                self._reward(
                    p.action, p.state, mask, -1.0, source="skip", proposal=p.id, marked=marked
                )
            else:
                wait = self.catalogue.wait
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

    def _composing(self, cmd: Selecting) -> None:
        """The supervisor starts or stops composing an action of their own."""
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
