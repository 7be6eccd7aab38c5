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
  much it differs from the same-sign one (``|s - x_opposite| - |s - x_same|``, in spreads of the
  dimension: its standard deviation over the action's stored states), gets a vote, if that margin
  is at least ``difference`` spreads;
* a supervisor who marks something with a rating (an item, on the tablet) points at dimensions
  (``pointed``): of those outside the mask, the one where the state differs most from the closest
  opposite instance gets ``votes`` votes at once, if it differs by at least ``difference``;
* a dimension with ``votes`` votes is put to the test, over the action's last ``window`` ratings
  in the order they came: each was answered, when it came, by the most similar earlier rating
  (Algorithm 1's similarity, over that earlier rating's mask; the most recent among equals), and
  that answer was right or wrong (the sign of its reward). The dimension passes when it sets the
  wrongly answered ratings apart from the rating that answered them (by at least ``difference``
  spreads) ``contrast`` more often, as a share, than the rightly answered ones, and does so for
  at least ``votes`` of them: it is what the memory's mistakes have in common, not something that
  varies anyway. Then it joins the action's learned dimensions; otherwise its votes start again
  from zero. A dimension the supervisor pointed at joins at once: their mark is the test;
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
    difference: float = 1.0
    """A dimension separates two states when they differ by at least this many of its spreads
    (its standard deviation over the action's stored states): so that a binary dimension and a
    distance that varies by a tenth are measured alike."""
    floor: float = 0.05
    """The smallest spread a dimension is given (one that never varied so far)."""
    votes: int = 2
    """A dimension is put to the test after this many votes."""
    window: int = 300
    """How many of the action's latest ratings the test looks at."""
    contrast: float = 0.25
    """How much more often (a share) a dimension must set the wrongly answered ratings apart than
    the rightly answered ones."""

    def __post_init__(self) -> None:
        if not 0.0 <= self.confusion <= 1.0:
            raise ValueError(f"confusion must be in [0, 1], got {self.confusion!r}")
        if not self.difference > 0.0:
            raise ValueError(f"difference must be positive, got {self.difference!r}")
        if not self.floor > 0.0:
            raise ValueError(f"floor must be positive, got {self.floor!r}")
        if not -1.0 <= self.contrast <= 1.0:
            raise ValueError(f"contrast must be in [-1, 1], got {self.contrast!r}")
        for name in ("votes", "window"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: Any) -> Relevance:
        names = {"confusion", "difference", "floor", "votes", "window", "contrast"}
        if not isinstance(data, dict) or set(data) != names:
            raise ValueError(f"relevance must hold {', '.join(sorted(names))}, got {data!r}")
        return cls(**data)
