"""Reading and writing the ``.npz`` snapshot of a learner's memory, trusting nothing in the file.

A memory file comes from disk, maybe from someone else's study, maybe damaged or crafted. Before any
of it is used, :func:`read_snapshot` checks, in this order and without reading more than it has to:

* it is a regular file (a FIFO at its path would block the reader; it is opened non-blocking and
  refused);
* it is a zip archive holding exactly the arrays :func:`write_snapshot` writes (not a plain ``.npy``,
  not a truncated file);
* the sizes the zip directory declares fit in the file itself (``save`` stores the arrays
  uncompressed, so a 3 MB file declaring 1 GiB is a zip bomb, refused before a byte is inflated),
  and each array's header agrees with its declared size;
* the metadata: format, sizes (the caller's game's, when it says them: checked before any other
  array is read, so a small file declaring 10^8 actions allocates nothing), threshold, flags, a
  capacity within reason;
* every array's dtype and shape: ``mask`` is boolean (a 0/1 integer mask would turn every instance
  into something else), actions are ids of this learner, rewards and masked values are finite and in
  range, every mask selects at least one feature, ids and recency stamps are unique.

Everything wrong is a :class:`ValueError` of one line that names the file and the problem.
:func:`write_snapshot` writes atomically and keeps the permissions of the file it replaces.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import stat
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

FORMAT = "partial-state-learner/1"
ARRAYS = ("meta", "values", "mask", "action", "reward", "ident", "stamp")
#: What a memory with learned relevance (:mod:`partial_state.relevance`) holds besides: whether each
#: instance's mask grows, and per action the learned dimensions and their votes. Its ``values`` are
#: the whole states the instances were rated in.
RELEVANCE_ARRAYS = ("grows", "learned", "votes")
MAX_FEATURES = 1_000_000
MAX_ACTIONS = 100_000_000
MAX_ALLOCATION = 16 * 2**30
"""Bytes a loaded memory may ask to allocate (its capacity times a row)."""
MAX_META_BYTES = 1_000_000


class SnapshotError(ValueError):
    """A file that is not a usable learner memory; the message names the file and why."""


def write_snapshot(path: Path, arrays: dict[str, Any]) -> None:
    """Write ``arrays`` as an uncompressed ``.npz`` atomically (a crash never leaves half a file).

    The replaced file's permission bits are kept (a new file gets the usual ``0o666 & ~umask``),
    and the folder is fsynced so the rename itself survives a power cut.
    """
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        try:
            mode = stat.S_IMODE(path.stat().st_mode)
        except FileNotFoundError:
            mode = 0o666 & ~_umask()
        os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as f:
            np.savez(f, **arrays)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    with contextlib.suppress(OSError):
        dir_fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)


def _umask() -> int:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    return 0o022


class SizeMismatch(SnapshotError):
    """A memory of other sizes than the caller's game (refused before anything is allocated)."""

    def __init__(self, message: str, n_features: int, n_actions: int) -> None:
        super().__init__(message)
        self.n_features = n_features
        self.n_actions = n_actions


def _open_regular(path: Path) -> Any:
    """``path`` opened for reading, if it is a regular file: never blocks (a FIFO or a device at a
    memory's path would hang the reader), never reads a directory or a socket."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(path, flags)
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise SnapshotError(f"{path}: not a learner memory (not a regular file)")
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_snapshot(
    path: Path, *, sizes: tuple[int, int] | None = None
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The checked metadata and arrays of a memory file (see the module docstring). ``sizes``:
    the (features, actions) the caller's game has; a memory of others is a :class:`SizeMismatch`,
    found from its metadata before any array is read or allocated."""
    where = str(path)

    def bad(why: str) -> SnapshotError:
        return SnapshotError(f"{where}: not a usable learner memory: {why}")

    f = _open_regular(path)
    try:
        size = os.fstat(f.fileno()).st_size
        archive = zipfile.ZipFile(f)
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, NotImplementedError):
        f.close()
        raise SnapshotError(
            f"{where}: not a learner memory (an .npz written by PartialStateLearner.save; "
            "this is not a zip archive, or a truncated one)"
        ) from None
    with f, archive:
        infos = {i.filename: i for i in archive.infolist()}
        expected = {f"{name}.npy" for name in ARRAYS}
        extra = {f"{name}.npy" for name in RELEVANCE_ARRAYS}
        if extra <= set(infos):
            expected |= extra
        if set(infos) != expected:
            found = ", ".join(sorted(infos)[:8]) or "nothing"
            raise bad(f"it holds {found}; a memory holds {', '.join(sorted(expected))}")
        declared = sum(i.file_size for i in infos.values())
        if declared > size:
            raise bad(
                f"its entries declare {declared:,} bytes in a file of {size:,} (a memory is stored "
                "uncompressed; this looks like a zip bomb)"
            )
        odd = [
            i.filename
            for i in infos.values()
            if i.compress_type != zipfile.ZIP_STORED or i.flag_bits & 0x61  # encrypted, patched
        ]
        if odd:
            raise bad(
                f"{', '.join(sorted(odd))}: compressed, encrypted or patched; a memory is stored "
                "plainly, as PartialStateLearner.save writes it"
            )
        meta = _check_meta(_read_array(archive, infos["meta.npy"], bad), bad)
        if sizes is not None and (meta["n_features"], meta["n_actions"]) != tuple(sizes):
            raise SizeMismatch(
                f"{where}: memory is for {meta['n_features']} features / {meta['n_actions']} "
                f"actions, expected {sizes[0]} / {sizes[1]}",
                meta["n_features"],
                meta["n_actions"],
            )
        if ("relevance" in meta) != (extra <= set(infos)):
            raise bad(
                "meta.relevance and the arrays grows, learned and votes come together, or not at "
                "all"
            )
        names = [n.removesuffix(".npy") for n in sorted(expected) if n != "meta.npy"]
        arrays = {name: _read_array(archive, infos[f"{name}.npy"], bad) for name in names}
    _check_arrays(meta, arrays, bad)
    return meta, arrays


def _read_array(archive: zipfile.ZipFile, info: zipfile.ZipInfo, bad: Any) -> np.ndarray:
    name = info.filename.removesuffix(".npy")
    try:
        with archive.open(info) as f:
            version = np.lib.format.read_magic(f)
            header = (
                np.lib.format.read_array_header_1_0(f)
                if version == (1, 0)
                else np.lib.format.read_array_header_2_0(f)
            )
            shape, _, dtype = header
            if dtype.hasobject:
                raise bad(f"{name}: holds Python objects")
            need = math.prod(shape) * dtype.itemsize
            if need > info.file_size:
                raise bad(
                    f"{name}: its header claims {need:,} bytes, the entry has {info.file_size:,}"
                )
        with archive.open(info) as f:
            return np.lib.format.read_array(f, allow_pickle=False)
    except SnapshotError:
        raise
    except (
        ValueError,
        OSError,
        EOFError,
        zipfile.BadZipFile,
        KeyError,
        TypeError,
        NotImplementedError,
        RuntimeError,
    ) as e:  # zipfile raises the last two for entries it cannot decode (a damaged version field)
        raise bad(f"{name}: cannot be read ({e})") from None


def _check_meta(raw: np.ndarray, bad: Any) -> dict[str, Any]:
    if raw.shape != () or raw.dtype.kind != "U" or raw.nbytes > MAX_META_BYTES:
        raise bad("meta: not a JSON text")
    try:
        meta = json.loads(str(raw))
    except (ValueError, RecursionError):
        raise bad("meta: not a JSON text") from None
    if not isinstance(meta, dict):
        raise bad("meta: not a JSON object")
    if meta.get("format") != FORMAT:
        raise bad(f"format {meta.get('format')!r}, expected {FORMAT!r}")

    def integer(key: str, lo: int, hi: int) -> int:
        value = meta.get(key)
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise bad(f"meta.{key} must be an integer in [{lo}, {hi}], got {value!r}")
        return value

    integer("n_features", 1, MAX_FEATURES)
    integer("n_actions", 1, MAX_ACTIONS)
    integer("capacity", 1, 2**40)
    integer("next_id", 0, 2**62)
    integer("next_stamp", 0, 2**62)
    threshold = meta.get("threshold")
    if isinstance(threshold, bool) or not isinstance(threshold, int | float):
        raise bad(f"meta.threshold must be a number, got {threshold!r}")
    if not math.isfinite(threshold):
        raise bad(f"meta.threshold must be finite, got {threshold!r}")
    for flag in ("adapt_threshold", "replace_identical"):
        if not isinstance(meta.get(flag), bool):
            raise bad(f"meta.{flag} must be true or false, got {meta.get(flag)!r}")
    if meta.get("dtype") not in ("float32", "float64"):
        raise bad(f"meta.dtype must be float32 or float64, got {meta.get('dtype')!r}")
    if "relevance" in meta:
        from partial_state.relevance import Relevance

        try:
            Relevance.from_dict(meta["relevance"])
        except (TypeError, ValueError) as e:
            raise bad(f"meta.relevance: {e}") from None
    return meta


def _check_arrays(meta: dict[str, Any], a: dict[str, np.ndarray], bad: Any) -> None:
    n, n_actions = meta["n_features"], meta["n_actions"]
    k = a["values"].shape[0] if a["values"].ndim == 2 else -1
    if a["values"].shape != (k, n) or k < 0:
        raise bad(f"values: shape {a['values'].shape}, expected (instances, {n})")
    if a["values"].dtype != np.dtype(meta["dtype"]):
        raise bad(f"values: dtype {a['values'].dtype}, the memory says {meta['dtype']}")
    if a["mask"].dtype != np.bool_:
        raise bad(f"mask: dtype {a['mask'].dtype}; a mask must be boolean")
    if a["mask"].shape != (k, n):
        raise bad(f"mask: shape {a['mask'].shape}, expected {(k, n)}")
    for name, kind in (("action", "iu"), ("ident", "iu"), ("stamp", "iu"), ("reward", "f")):
        arr = a[name]
        if arr.shape != (k,) or arr.dtype.kind not in kind:
            raise bad(
                f"{name}: {arr.dtype} of shape {arr.shape}, expected {k} {'integers' if kind == 'iu' else 'numbers'}"
            )
    row_bytes = 2 * n * np.dtype(meta["dtype"]).itemsize + 64
    if meta["capacity"] < k or meta["capacity"] * row_bytes > MAX_ALLOCATION:
        raise bad(
            f"meta.capacity {meta['capacity']} for {k} instances (at least {k}, at most "
            f"{MAX_ALLOCATION // row_bytes:,} rows of this size)"
        )
    if "relevance" in meta:
        _check_relevance(meta, a, bad)
    if k == 0:
        return
    empty = np.flatnonzero(~a["mask"].any(axis=1))
    if empty.size:
        raise bad(f"instance {int(empty[0])}: its mask selects no feature")
    bad_action = np.flatnonzero((a["action"] < 0) | (a["action"] >= n_actions))
    if bad_action.size:
        i = int(bad_action[0])
        raise bad(f"instance {i}: action {int(a['action'][i])} is not in [0, {n_actions})")
    if not np.all(np.isfinite(a["reward"])):
        raise bad(
            f"instance {int(np.flatnonzero(~np.isfinite(a['reward']))[0])}: reward is not finite"
        )
    whole = "relevance" in meta
    values = a["values"] if whole else np.where(a["mask"], a["values"], 0)
    off = ~((values >= 0) & (values <= 1))  # also true for nan
    if off.any():
        i = int(np.flatnonzero(off.any(axis=1))[0])
        raise bad(f"instance {i}: a masked value is not a number in [0, 1]")
    for name, limit in (("ident", "next_id"), ("stamp", "next_stamp")):
        arr = a[name].astype(np.int64)
        if arr.min() < 0 or arr.max() >= meta[limit]:
            raise bad(f"{name}: values must be in [0, meta.{limit} = {meta[limit]})")
        if np.unique(arr).size != k:
            dup = int(arr[np.flatnonzero(np.diff(np.sort(arr)) == 0)[0]])
            raise bad(f"{name}: {dup} appears more than once")


def _check_relevance(meta: dict[str, Any], a: dict[str, np.ndarray], bad: Any) -> None:
    """The arrays of learned relevance: a flag per instance, per action a mask and its votes."""
    n, n_actions, k = meta["n_features"], meta["n_actions"], a["values"].shape[0]
    if a["grows"].dtype != np.bool_ or a["grows"].shape != (k,):
        raise bad(f"grows: {a['grows'].dtype} of shape {a['grows'].shape}, expected {k} booleans")
    if a["learned"].dtype != np.bool_ or a["learned"].shape != (n_actions, n):
        raise bad(
            f"learned: {a['learned'].dtype} of shape {a['learned'].shape}, expected booleans of "
            f"shape {(n_actions, n)}"
        )
    votes = a["votes"]
    if votes.dtype.kind not in "iu" or votes.shape != (n_actions, n) or (votes < 0).any():
        raise bad(
            f"votes: {votes.dtype} of shape {votes.shape}, expected non-negative integers of "
            f"shape {(n_actions, n)}"
        )
