"""The SPARC session (:class:`Session`): the game, a child, the learner and its supervisors, one
tick at a time. Its parts, one module each, each building on the one before:

* :mod:`~sandtray.session.base` -- what a session holds, and its world: the clock, the learner's
  perspective, the views supervisors read, rounds, the game's and the child's events, the safety
  interlock (``attending``);
* :mod:`~sandtray.session.robot` -- robot execution and the robot link: execute, queue, finish,
  the robot's reports;
* :mod:`~sandtray.session.proposals` -- the proposal lifecycle: propose, seen, countdown, respond,
  select, withdraw, reward, undo;
* :mod:`~sandtray.session.persistence` -- memory files (save, load, reset) and restoring an
  interrupted session from a :class:`Resumption`;
* :mod:`~sandtray.session.controls` -- the command queue, dispatching commands, session controls;
* :mod:`~sandtray.session.core` -- :class:`Session` itself: setting it up, start, run, tick;
* :mod:`~sandtray.session.config` -- :class:`SessionConfig`.

The parts are one class hierarchy, not separate objects: each needs most of the session's state,
and the session stays the one writer of the game and the learner.
"""

from sandtray.session.config import SessionConfig
from sandtray.session.core import Session
from sandtray.session.persistence import Resumption

__all__ = ["Resumption", "Session", "SessionConfig"]
