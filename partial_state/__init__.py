"""Learning from a supervisor's ratings of actions in partial states (Algorithm 1)."""

from partial_state._snapshot import SizeMismatch
from partial_state.learner import ActionValues, Candidate, Instance, PartialStateLearner, Proposal
from partial_state.reference import ReferenceLearner

__all__ = [
    "ActionValues",
    "Candidate",
    "Instance",
    "PartialStateLearner",
    "Proposal",
    "ReferenceLearner",
    "SizeMismatch",
]
