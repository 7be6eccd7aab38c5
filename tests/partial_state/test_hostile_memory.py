"""Crafted memory files: each is refused in one line that names the file and the problem, before any
of it is used; a zip bomb is refused from the zip directory alone; saving keeps the permissions."""

from __future__ import annotations

import io
import json
import os
import stat
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings

from partial_state import PartialStateLearner
from sandtray.cli import main

N, A = 6, 4


def taught() -> PartialStateLearner:
    learner = PartialStateLearner(N, A, threshold=0.5)
    rng = np.random.default_rng(3)
    for i in range(12):
        mask = rng.random(N) < 0.5
        mask[i % N] = True
        learner.add(i % A, rng.random(N), mask, 1.0 if i % 3 else -1.0)
    return learner


def arrays_of(path: Path) -> dict[str, Any]:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def write(path: Path, arrays: dict[str, Any]) -> None:
    with path.open("wb") as f:
        np.savez(f, **arrays)


def with_meta(arrays: dict[str, Any], **changes: Any) -> dict[str, Any]:
    meta = json.loads(str(arrays["meta"]))
    meta.update(changes)
    return {**arrays, "meta": np.array(json.dumps(meta))}


def _set(
    arrays: dict[str, Any], name: str, fn: Callable[[np.ndarray], np.ndarray]
) -> dict[str, Any]:
    return {**arrays, name: fn(arrays[name].copy())}


def _at(arr: np.ndarray, index: Any, value: Any) -> np.ndarray:
    arr[index] = value
    return arr


CASES: dict[str, tuple[Callable[[dict[str, Any]], dict[str, Any]], str]] = {
    "wrong shape": (
        lambda a: _set(a, "values", lambda v: np.zeros((v.shape[0], N + 1), v.dtype)),
        "values: shape",
    ),
    "wrong mask shape": (lambda a: _set(a, "mask", lambda m: m[:-1]), "mask: shape"),
    "empty mask row": (
        lambda a: _set(a, "mask", lambda m: _at(m, 2, False)),
        "instance 2: its mask selects no feature",
    ),
    "bad action id": (
        lambda a: _set(a, "action", lambda x: _at(x, 1, A)),
        f"instance 1: action {A} is not in [0, {A})",
    ),
    "negative action id": (
        lambda a: _set(a, "action", lambda x: _at(x, 0, -1)),
        "instance 0: action -1",
    ),
    "nan value": (
        lambda a: _set(a, "values", lambda v: np.full_like(v, np.nan)),
        "instance 0: a masked value is not a number in [0, 1]",
    ),
    "nan reward": (
        lambda a: _set(a, "reward", lambda r: _at(r, 3, np.nan)),
        "instance 3: reward is not finite",
    ),
    "huge capacity": (lambda a: with_meta(a, capacity=10**12), "meta.capacity 1000000000000"),
    "capacity below the instances": (
        lambda a: with_meta(a, capacity=2),
        "meta.capacity 2 for 12 instances",
    ),
    "0/1 integer mask": (
        lambda a: _set(a, "mask", lambda m: m.astype(np.int8)),
        "mask: dtype int8; a mask must be boolean",
    ),
    "duplicate ids": (lambda a: _set(a, "ident", lambda x: _at(x, 5, x[4])), "ident: "),
    "id past next_id": (
        lambda a: with_meta(a, next_id=3),
        "ident: values must be in [0, meta.next_id = 3)",
    ),
    "nan threshold": (
        lambda a: with_meta(a, threshold=float("nan")),
        "meta.threshold must be finite",
    ),
    "threshold as text": (
        lambda a: with_meta(a, threshold="0.5"),
        "meta.threshold must be a number",
    ),
    "n_features zero": (lambda a: with_meta(a, n_features=0), "meta.n_features must be an integer"),
    "other format": (lambda a: with_meta(a, format="pickle/9"), "format 'pickle/9'"),
    "meta not JSON": (lambda a: {**a, "meta": np.array("{nope")}, "meta: not a JSON text"),
    "missing array": (lambda a: {k: v for k, v in a.items() if k != "stamp"}, "it holds"),
    "an object array": (
        lambda a: {**a, "reward": np.array([object()] * 12)},
        None,
    ),  # np.savez pickles it
    "same partial state twice": (
        lambda a: _set(
            _set(_set(a, "values", lambda v: _at(v, 1, v[0])), "mask", lambda m: _at(m, 1, m[0])),
            "action",
            lambda x: _at(x, 1, x[0]),
        ),
        "two instances of one action hold the same partial state",
    ),
}


@pytest.fixture
def good(tmp_path: Path) -> Path:
    path = tmp_path / "good.npz"
    taught().save(path)
    assert len(PartialStateLearner.load(path)) == 12
    return path


def refused(path: Path, *expected: str) -> str:
    with pytest.raises(ValueError) as err:
        PartialStateLearner.load(path)
    message = str(err.value)
    assert message.startswith(f"{path}: ") and "\n" not in message and len(message) < 300, message
    for text in expected:
        assert text in message, message
    return message


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_crafted_memory_is_one_line(case: str, good: Path, tmp_path: Path) -> None:
    edit, expected = CASES[case]
    path = tmp_path / "crafted.npz"
    write(path, edit(arrays_of(good)))
    refused(path, *(() if expected is None else (expected,)))


def test_a_truncated_file_and_a_plain_npy_are_one_line(good: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.npz"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    refused(cut, "not a learner memory", "truncated")
    plain = tmp_path / "plain.npy"
    np.save(plain, np.zeros((3, 3)))
    refused(plain, "not a learner memory")
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    refused(empty, "not a learner memory")


def test_a_zip_bomb_is_refused_from_the_directory(good: Path, tmp_path: Path) -> None:
    """3 MB on disk, 1 GiB of zeros declared: refused before a byte is inflated."""
    arrays = arrays_of(good)
    bomb = tmp_path / "bomb.npz"
    k = 2**30 // (N * 4)
    with zipfile.ZipFile(bomb, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for name, arr in arrays.items():
            if name == "values":
                with z.open("values.npy", "w", force_zip64=True) as f:
                    header = io.BytesIO()
                    np.lib.format.write_array_header_1_0(
                        header, {"descr": "<f4", "fortran_order": False, "shape": (k, N)}
                    )
                    f.write(header.getvalue())
                    chunk = bytes(2**24)
                    for _ in range(2**30 // len(chunk)):
                        f.write(chunk)
            else:
                buf = io.BytesIO()
                np.lib.format.write_array(buf, arr, allow_pickle=False)
                z.writestr(f"{name}.npy", buf.getvalue())
    assert bomb.stat().st_size < 5 * 2**20
    refused(bomb, "zip bomb")


def test_a_bad_memory_on_the_command_line_is_one_line_and_writes_nothing(
    good: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "int-mask.npz"
    write(path, _set(arrays_of(good), "mask", lambda m: m.astype(np.int64)))
    before = path.read_bytes()
    out = tmp_path / "out"
    assert main(["simulate", "--memory", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    # the sizes are checked first (before anything is read or allocated): this one is refused there
    assert err.count("\n") == 1 and "memory is for 6 features" in err and "Traceback" not in err
    assert not out.exists() and path.read_bytes() == before  # never saved over


def test_saving_keeps_the_file_permissions(tmp_path: Path) -> None:
    path = tmp_path / "memory.npz"
    taught().save(path)
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~umask
    path.chmod(0o640)
    taught().save(path)
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    assert not [p for p in tmp_path.iterdir() if p.name != "memory.npz"]  # no temporary left


@settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    flips=st.lists(st.tuples(st.integers(min_value=0), st.integers(1, 255)), min_size=1, max_size=4)
)
@example(
    flips=[(3240, 64)]
)  # a central directory's "version needed" byte: zipfile's NotImplementedError
def test_damaged_bytes_give_a_memory_or_one_line(
    tmp_path: Path, flips: list[tuple[int, int]]
) -> None:
    path = tmp_path / "fuzz.npz"
    taught().save(path)
    data = bytearray(path.read_bytes())
    for pos, xor in flips:
        data[pos % len(data)] ^= xor
    path.write_bytes(bytes(data))
    try:
        learner = PartialStateLearner.load(path)
    except ValueError as e:
        assert "\n" not in str(e) and str(e).startswith(f"{path}: ")
        return
    assert len(learner) == 12  # a flip that changed nothing that matters (say, a zip comment)
