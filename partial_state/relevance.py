"""Relevance learned from the answers: which dimensions, beyond the masks given, separate what a
supervisor accepts from what it refuses, per action.

Algorithm 1 compares a state with an instance only over the instance's mask. When a supervisor's
answers depend on something no mask holds (a weak prey, a child who looks away), an accepted
instance and a refused one look the same over their masks, and the supervisor refuses the same
thing again and again. The rule:

* every instance keeps the whole state it was rated in, not only its masked part;
* each action has a set of *learned* dimensions, empty at first and only ever growing. An instance
  that *grows* (a rating on the proposal's own partial state or on a command's: the supervisor
  pointed at nothing exact) rests on its mask plus the learned dimensions of its action; an
  instance whose mask the supervisor set exactly (a reason it gave) rests on that mask alone;
* when a growing rating comes in, it is compared with the stored instances of its action over its
  own mask plus the learned dimensions. If the closest instance with a reward of the other sign is
  at least ``confusion`` similar and at least as close as the closest one of the same sign, the
  memory could not tell the two answers apart: a *conflict*. Of the dimensions outside that mask,
  the one where the new state differs most from that opposite instance, counting against it how
  much it differs from the same-sign one (``|s - x_opposite| - |s - x_same|``), gets a vote, if
  that margin is at least ``difference``;
* a supervisor who marks something with a rating (an item, on the tablet) points at dimensions
  (``pointed``): of those outside the mask, the one where the state differs most from the closest
  opposite instance gets ``votes`` votes at once, if it differs by at least ``difference``;
* a dimension with ``votes`` votes is put to the test: over the action's last ``window`` ratings,
  each one's closest other rating (Algorithm 1's similarity, over that other rating's mask) is
  looked up with the dimension and without it. If the dimension makes that closest rating agree
  with the rating's own answer (the sign of its reward) at least ``gain`` more times, it joins the
  action's learned dimensions; otherwise its votes start again from zero. A dimension the
  supervisor pointed at joins at once: their mark is the test;
* from then on every growing instance of the action, old and new, rests on the learned dimension
  too (when that makes two growing instances' partial states identical, the more recent one
  stays, as for any identical partial state).

Everything is deterministic (ties go to the lowest dimension, then the most recent instance). The
rule only changes which dimensions stored instances rest on, so proposing costs what it did.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any


@dataclass(frozen=True)
class Relevance:
    """The numbers of the rule (see the module docstring)."""

    confusion: float = 0.98
    """A rating conflicts with an opposite one at least this similar over its own mask."""
    difference: float = 0.3
    """A dimension separates two states when they differ by at least this (values in [0, 1])."""
    votes: int = 3
    """A dimension is put to the test after this many votes."""
    window: int = 300
    """How many of the action's latest ratings the test looks at."""
    gain: int = 2
    """How many more of them a dimension must answer right to join."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.confusion <= 1.0:
            raise ValueError(f"confusion must be in [0, 1], got {self.confusion!r}")
        if not 0.0 < self.difference <= 1.0:
            raise ValueError(f"difference must be in (0, 1], got {self.difference!r}")
        for name in ("votes", "window", "gain"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Any) -> Relevance:
        names = {"confusion", "difference", "votes", "window", "gain"}
        if not isinstance(data, dict) or set(data) != names:
            raise ValueError(f"relevance must hold {', '.join(sorted(names))}, got {data!r}")
        return cls(**data)
