"""Row storage for the partial-state learner.

The learner's hot path is one matrix-vector product over every stored instance, so instances
live in a single contiguous, preallocated block that BLAS can stream through without gathers:

    rows[:, :n]  the masked values s' (0 outside the mask)
    rows[:, n:]  the mask itself, as 0/1 in the same float dtype

Keeping the mask as floats costs memory (BLAS has no boolean or bit-packed kernels), but it is
what lets ``rows @ [-2s, s*s]`` produce ``sum_mask(s'^2 - 2 s' s + s^2) - sum_mask(s'^2)`` for all
instances in a single memory-bound pass. Per-row scalars sit in parallel 1-D arrays.

Everything here is bookkeeping that keeps the learner's arithmetic free of Python loops over
instances: stable ids survive swap-with-last removal, a recency stamp orders instances for the
tie-break, per-action row lists make "closest instance of one action" independent of the other
actions, and a hash map finds an identical partial state without a scan.
"""

from __future__ import annotations

from typing import Any

import numpy as np

GROWTH = 1.5
ACTION_DTYPE = np.int32
"""Action ids per row (at most ``partial_state._snapshot.MAX_ACTIONS``, well within int32)."""
"""Capacity multiplier when the block is full: amortised O(1) inserts with at most 50% slack
(doubling would allow up to 100% slack, which the memory budget cannot afford)."""


class InstanceStore:
    """Contiguous, growable arrays of instances with O(1) insert, replace and remove."""

    def __init__(
        self,
        n_features: int,
        n_actions: int,
        capacity: int,
        dtype: np.dtype[Any],
        *,
        whole: bool = False,
    ):
        self.n_features = n_features
        self.n_actions = n_actions
        self.dtype = dtype
        self.size = 0
        cap = max(int(capacity), 1)
        n = n_features
        self.rows = np.empty((cap, 2 * n), dtype=dtype)
        # D = 1 - (sum s'^2 + rows @ [-2s, s*s]) / n' = base - (rows @ [-2s, s*s]) * inv_n:
        # the query-independent part is folded into ``base`` once, at insert. Both serve only the
        # inexact first pass, so they are kept in the storage dtype (half the bytes to stream).
        self.base = np.empty(cap, dtype=dtype)
        self.inv_n = np.empty(cap, dtype=dtype)  # 1 / n'
        self.action = np.empty(cap, dtype=ACTION_DTYPE)
        self.reward = np.empty(cap, dtype=np.float64)
        self.ident = np.empty(cap, dtype=np.int64)
        self.stamp = np.empty(cap, dtype=np.int64)  # larger = more recent
        self.slot = np.empty(cap, dtype=np.intp)  # position of the row in its action's list
        # With ``whole`` (learned relevance): the whole state each instance was rated in, and
        # whether its mask grows with what the learner learns matters for its action.
        self.whole = whole
        self.full = np.empty((cap, n if whole else 0), dtype=dtype)
        self.grows = np.empty(cap if whole else 0, dtype=bool)
        self.row_of_id: dict[int, int] = {}
        self.id_of_key: dict[bytes, int] = {}
        self.action_rows: list[np.ndarray] = [np.empty(0, dtype=np.intp)] * n_actions
        self.action_count = np.zeros(n_actions, dtype=np.intp)
        self.next_id = 0
        self.next_stamp = 0
        self._groups: tuple[np.ndarray, np.ndarray, np.ndarray, int] | None = None
        """Rows sorted by action (see :meth:`max_per_action`), or None once a removal moved rows."""

    # -- sizes ---------------------------------------------------------------------------------

    @property
    def capacity(self) -> int:
        return int(self.rows.shape[0])

    def _row_arrays(self) -> tuple[np.ndarray, ...]:
        plain = (
            self.rows,
            self.base,
            self.inv_n,
            self.action,
            self.reward,
            self.ident,
            self.stamp,
            self.slot,
        )
        return (*plain, self.full, self.grows) if self.whole else plain

    def allocated_nbytes(self) -> int:
        """Bytes held by the row arrays, including unused capacity."""
        per_action = sum(a.nbytes for a in self.action_rows) + self.action_count.nbytes
        return sum(a.nbytes for a in self._row_arrays()) + per_action

    def used_nbytes(self) -> int:
        """Bytes of the row arrays that hold live instances (excludes spare capacity)."""
        per_row = sum(a.itemsize * (a.shape[1] if a.ndim == 2 else 1) for a in self._row_arrays())
        # each live row also occupies one entry in its action's row list
        return self.size * (per_row + np.dtype(np.intp).itemsize)

    def _grow(self, need: int) -> None:
        cap = self.capacity
        if need <= cap:
            return
        new_cap = max(need, int(cap * GROWTH) + 1)
        names = ["rows", "base", "inv_n", "action", "reward", "ident", "stamp", "slot"]
        if self.whole:
            names += ["full", "grows"]
        for name in names:
            old = getattr(self, name)
            new = np.empty((new_cap, *old.shape[1:]), dtype=old.dtype)
            new[: self.size] = old[: self.size]
            setattr(self, name, new)

    # -- keys ----------------------------------------------------------------------------------

    def key(
        self,
        action: int,
        mask: np.ndarray,
        masked_values: np.ndarray,
        grows: bool = True,
        full: np.ndarray | None = None,
    ) -> bytes:
        """Identity of a partial state: action, mask bits and the masked values' stored bytes.
        With ``whole``, whether the mask grows; and a growing instance is identified by its whole
        state (``full``), since the dimensions outside its mask may join it later."""
        values = full if self.whole and grows else masked_values
        assert values is not None
        key = (
            int(action).to_bytes(8, "little", signed=True)
            + np.packbits(mask).tobytes()
            + values.tobytes()
        )
        return key + (b"g" if grows else b"x") if self.whole else key

    def key_of_row(self, row: int) -> bytes:
        n = self.n_features
        mask = self.rows[row, n:] != 0
        grows = bool(self.grows[row]) if self.whole else True
        full = self.full[row] if self.whole else None
        return self.key(int(self.action[row]), mask, self.rows[row, :n][mask], grows, full)

    # -- mutation ------------------------------------------------------------------------------

    def append(
        self,
        action: int,
        mask: np.ndarray,
        masked_values: np.ndarray,
        reward: float,
        *,
        ident: int | None = None,
        stamp: int | None = None,
        full: np.ndarray | None = None,
        grows: bool = True,
    ) -> int:
        """Store a new instance and return its id (``ident``/``stamp`` are used when reloading;
        ``full``, the whole state, and ``grows`` with ``whole`` only)."""
        self._grow(self.size + 1)
        r = self.size
        if self.whole:
            assert full is not None
            self.full[r] = full
            self.grows[r] = grows
        self.set_mask(r, mask, masked_values)
        self.action[r] = action
        self.reward[r] = reward
        if ident is None:
            ident = self.next_id
        self.next_id = max(self.next_id, ident + 1)
        self.ident[r] = ident
        self.stamp[r] = self.take_stamp() if stamp is None else stamp
        self.next_stamp = max(self.next_stamp, int(self.stamp[r]) + 1)
        self.row_of_id[ident] = r
        self._link(action, r)
        self.size += 1
        return ident

    def set_mask(self, r: int, mask: np.ndarray, masked_values: np.ndarray) -> None:
        """Row ``r`` rests on ``mask`` with these values: the block and its precomputed terms."""
        n = self.n_features
        row = self.rows[r]
        row[:n] = 0
        row[:n][mask] = masked_values
        row[n:] = mask
        self._fold(r, r + 1)

    def extend(
        self,
        action: np.ndarray,
        mask: np.ndarray,
        values: np.ndarray,
        reward: np.ndarray,
        ident: np.ndarray,
        stamp: np.ndarray,
        *,
        full: np.ndarray | None = None,
        grows: np.ndarray | None = None,
    ) -> None:
        """Store many instances at once (loading a memory): ``values`` dense, (count, n), read
        only where ``mask`` is set; ids and stamps given (with ``whole``, the whole states and
        whether each grows). What :meth:`append` does one row at a time, in array operations, so
        a million instances load in about the time it takes to read them."""
        n, k0, m = self.n_features, self.size, int(action.shape[0])
        self._grow(k0 + m)
        if self.whole:
            assert full is not None and grows is not None
            np.copyto(self.full[k0 : k0 + m], full, casting="unsafe")
            self.grows[k0 : k0 + m] = grows
        rows = self.rows[k0 : k0 + m]
        np.copyto(rows[:, :n], np.where(mask, values, 0), casting="unsafe")
        rows[:, n:] = mask
        self._fold(k0, k0 + m)
        new = slice(k0, k0 + m)
        self.action[new], self.reward[new] = action, reward
        self.ident[new], self.stamp[new] = ident, stamp
        if m:
            self.next_id = max(self.next_id, int(ident.max()) + 1)
            self.next_stamp = max(self.next_stamp, int(stamp.max()) + 1)
        self.row_of_id.update(zip(ident.tolist(), range(k0, k0 + m), strict=True))
        order = np.argsort(action, kind="stable")
        counts = np.bincount(action, minlength=self.n_actions)
        ends = np.cumsum(counts)
        for a in np.flatnonzero(counts).tolist():
            self._link_many(a, order[ends[a] - counts[a] : ends[a]] + k0)
        self.size = k0 + m

    def keys_of_rows(self, start: int, stop: int) -> list[bytes]:
        """:meth:`key_of_row` of every row in ``[start, stop)``, built from whole arrays."""
        if self.whole:  # keys of growing rows hold whole states: row by row (small memories)
            return [self.key_of_row(r) for r in range(start, stop)]
        n = self.n_features
        rows = self.rows[start:stop]
        mask = rows[:, n:] != 0
        head = np.concatenate(
            [
                self.action[start:stop].astype("<i8").view(np.uint8).reshape(-1, 8),
                np.packbits(mask, axis=1),
            ],
            axis=1,
        )
        width = head.shape[1]
        heads = head.tobytes()
        values = rows[:, :n][mask].tobytes()  # row by row, each row's masked values in order
        ends = (np.cumsum(mask.sum(axis=1)) * self.dtype.itemsize).tolist()
        out, lo = [], 0
        for i, hi in enumerate(ends):
            out.append(heads[i * width : (i + 1) * width] + values[lo:hi])
            lo = hi
        return out

    def _fold(self, start: int, stop: int) -> None:
        """``base`` and ``inv_n`` of rows ``[start, stop)`` from their values and masks."""
        n = self.n_features
        rows = self.rows[start:stop]
        vals64 = rows[:, :n].astype(np.float64)
        inv_n = 1.0 / np.count_nonzero(rows[:, n:], axis=1)
        self.base[start:stop] = 1.0 - np.einsum("ij,ij->i", vals64, vals64) * inv_n
        self.inv_n[start:stop] = inv_n

    def take_stamp(self) -> int:
        stamp = self.next_stamp
        self.next_stamp += 1
        return stamp

    def _link(self, action: int, row: int) -> None:
        rows = self.action_rows[action]
        count = int(self.action_count[action])
        if count == rows.shape[0]:
            grown = np.empty(max(4, int(count * GROWTH) + 1), dtype=np.intp)
            grown[:count] = rows[:count]
            self.action_rows[action] = rows = grown
        rows[count] = row
        self.slot[row] = count
        self.action_count[action] = count + 1

    def _link_many(self, action: int, rows: np.ndarray) -> None:
        have = int(self.action_count[action])
        need = have + rows.shape[0]
        if need > self.action_rows[action].shape[0]:
            grown = np.empty(max(4, int(need * GROWTH) + 1), dtype=np.intp)
            grown[:have] = self.action_rows[action][:have]
            self.action_rows[action] = grown
        self.action_rows[action][have:need] = rows
        self.slot[rows] = np.arange(have, need)
        self.action_count[action] = need

    def _unlink(self, action: int, row: int) -> None:
        rows = self.action_rows[action]
        last = int(self.action_count[action]) - 1
        k = int(self.slot[row])
        moved = int(rows[last])
        rows[k] = moved
        self.slot[moved] = k
        self.action_count[action] = last

    def delete_row(self, row: int) -> int:
        """Remove a row by moving the last row into its place; returns the removed id."""
        self._groups = None
        ident = int(self.ident[row])
        self.id_of_key.pop(self.key_of_row(row), None)
        self._unlink(int(self.action[row]), row)
        del self.row_of_id[ident]
        last = self.size - 1
        if row != last:
            for arr in self._row_arrays():
                arr[row] = arr[last]
            # the moved row keeps its slot but its action's list must point at the new row
            self.action_rows[int(self.action[row])][int(self.slot[row])] = row
            self.row_of_id[int(self.ident[row])] = row
        self.size = last
        return ident

    def rows_of_action(self, action: int) -> np.ndarray:
        return self.action_rows[action][: int(self.action_count[action])]

    # -- per-action reductions -----------------------------------------------------------------

    def max_per_action(self, values: np.ndarray) -> np.ndarray:
        """The largest of ``values`` (one per stored row) for each action; -inf for none.

        A scatter (``np.maximum.at``) costs as much as the whole matrix-vector product, so the
        rows are kept sorted by action in one index array and reduced segment by segment
        (``np.maximum.reduceat``). Sorting is lazy: rows added since the last sort (a few, between
        two proposals) are scattered on their own, and the sort is redone once they are many, or
        after a removal has moved a row.
        """
        top = np.full(self.n_actions, -np.inf, dtype=values.dtype)
        order, starts, actions, upto = self._grouped()
        if upto:
            top[actions] = np.maximum.reduceat(values[order], starts)
        if upto < self.size:
            np.maximum.at(top, self.action[upto : self.size], values[upto : self.size])
        return top

    def _grouped(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """(rows sorted by action, where each non-empty action's run starts, those actions, how
        many rows the sort covers)."""
        g = self._groups
        k = self.size
        if g is None or k - g[3] > max(64, g[3] // 8):
            act = self.action[:k]
            order = np.argsort(act, kind="stable").astype(np.int32 if k < 2**31 else np.intp)
            counts = np.bincount(act, minlength=self.n_actions)
            actions = np.flatnonzero(counts)
            starts = (np.cumsum(counts) - counts)[actions]
            g = self._groups = (order, starts, actions, k)
        return g
