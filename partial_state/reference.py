"""Algorithm 1 of the core paper, written straightforwardly: the version to read next to the paper.

One ``numpy.ma`` masked array of instances per action (masked = a dimension outside the partial
state), grown by ``vstack`` (copying the action's whole array on every insert, as the original
study's code did), a scan for an identical partial state, and a Python loop over the actions when
selecting. :class:`partial_state.PartialStateLearner` gives the same answers (the tests check it on
random streams) and is what the platform runs; this one is the specification it is checked
against, and the yardstick of ``benchmarks/bench_learner.py``.

Algorithm 1, line by line:

* similarity of an instance (s', a, r) to the state s over the n' dimensions s' defines:
  ``D = 1 - sum_i (s'(i) - s(i))^2 / n'`` (:meth:`ReferenceLearner.similarities`);
* for each action its most similar instance (the most recent wins a tie), expected reward ``D * r``
  (:meth:`ReferenceLearner.expected_rewards`);
* propose the argmax if it beats the threshold t (:meth:`ReferenceLearner.propose`);
* the study's threshold rule, applied with the closest instance of the rated action before the new
  one is stored: on a positive reward with D < t, t -= (t - D)/10; on a negative one with D > t,
  t += (D - t)/5 (:meth:`ReferenceLearner.add`).
"""

from __future__ import annotations

import numpy as np


class ReferenceLearner:
    """Instances per action, in insertion order; see the module docstring for the algorithm."""

    def __init__(
        self,
        n_features: int,
        n_actions: int,
        *,
        threshold: float = 0.8,
        adapt_threshold: bool = True,
        replace_identical: bool = True,
    ) -> None:
        self.n_features = n_features
        self.n_actions = n_actions
        self.threshold = threshold
        self.adapt_threshold = adapt_threshold
        self.replace_identical = replace_identical
        self.instances: list[np.ma.MaskedArray | None] = [None] * n_actions
        self.rewards: list[np.ndarray] = [np.empty(0) for _ in range(n_actions)]

    @classmethod
    def from_instances(
        cls,
        n_features: int,
        n_actions: int,
        actions: np.ndarray,
        states: np.ndarray,
        masks: np.ndarray,
        rewards: np.ndarray,
        **kw: object,
    ) -> ReferenceLearner:
        """Build the final memory in one go (inserting 1M instances one by one is quadratic)."""
        ref = cls(n_features, n_actions, **kw)  # type: ignore[arg-type]
        order = np.argsort(actions, kind="stable")  # keeps insertion order within each action
        bounds = np.searchsorted(actions[order], np.arange(n_actions + 1))
        for a in range(n_actions):
            idx = order[bounds[a] : bounds[a + 1]]
            if idx.size:
                data = states[idx].astype(np.float64)
                ref.instances[a] = np.ma.MaskedArray(data, mask=~masks[idx])
                ref.rewards[a] = rewards[idx].astype(np.float64)
        return ref

    def __len__(self) -> int:
        return sum(0 if x is None else x.shape[0] for x in self.instances)

    def nbytes(self) -> int:
        total = 0
        for arr, r in zip(self.instances, self.rewards, strict=True):
            if arr is not None:
                total += arr.data.nbytes + np.ma.getmaskarray(arr).nbytes + r.nbytes
        return total

    def similarities(self, action: int, state: np.ndarray) -> np.ndarray:
        arr = self.instances[action]
        assert arr is not None
        return 1.0 - ((arr - state) ** 2).mean(axis=1).filled(np.nan)

    def closest(self, action: int, state: np.ndarray) -> tuple[int, float]:
        d = self.similarities(action, state)
        i = d.shape[0] - 1 - int(np.argmax(d[::-1]))  # the most recent instance wins ties
        return i, float(d[i])

    def add(self, action: int, state: np.ndarray, mask: np.ndarray, reward: float) -> None:
        arr = self.instances[action]
        if arr is not None and self.adapt_threshold:
            d = self.closest(action, state)[1]
            t = self.threshold
            if reward > 0 and d < t:
                self.threshold = t - (t - d) / 10
            elif reward < 0 and d > t:
                self.threshold = t + (d - t) / 5
        row = np.ma.MaskedArray(np.asarray(state, dtype=np.float64)[None], mask=~mask[None])
        rewards = self.rewards[action]
        if arr is not None and self.replace_identical:
            same = np.all(np.ma.getmaskarray(arr) == ~mask, axis=1) & np.all(
                (arr == row).filled(True), axis=1
            )
            if same.any():
                arr, rewards = arr[~same], rewards[~same]
        self.instances[action] = row if arr is None else np.ma.vstack((arr, row))
        self.rewards[action] = np.concatenate((rewards, [reward]))

    def expected_rewards(self, state: np.ndarray) -> np.ndarray:
        out = np.full(self.n_actions, -np.inf)
        for a in range(self.n_actions):
            if self.instances[a] is not None:
                i, d = self.closest(a, state)
                out[a] = d * self.rewards[a][i]
        return out

    def propose(self, state: np.ndarray) -> int | None:
        r_hat = self.expected_rewards(state)
        a = int(np.argmax(r_hat))
        return a if r_hat[a] > self.threshold else None
