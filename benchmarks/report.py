"""What every benchmark script shares: a description of the machine, and rewriting its own section
of BENCHMARKS.md (between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``) without touching the rest."""

from __future__ import annotations

import os
import platform
import re
from pathlib import Path

import numpy as np

BENCHMARKS_MD = Path(__file__).resolve().parent.parent / "BENCHMARKS.md"


def machine() -> dict[str, str]:
    cpu = platform.processor() or "unknown"
    try:
        found = re.search(r"^model name\s*:\s*(.+)$", Path("/proc/cpuinfo").read_text(), re.M)
        if found:
            cpu = found.group(1).strip()
    except OSError:
        pass
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]  # type: ignore[index]
        blas_s = f"{blas.get('name', '?')} {blas.get('version', '')}".strip()
    except Exception:
        blas_s = "unknown"
    return {
        "CPU": f"{cpu}, {os.cpu_count()} logical cores",
        "Python": platform.python_version(),
        "numpy": np.__version__,
        "BLAS": blas_s,
        "OS": platform.platform(),
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE", "(unset)"),
    }


def markers(name: str) -> tuple[str, str]:
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def write_section(name: str, body: str, path: Path = BENCHMARKS_MD) -> None:
    """Replace (or append) the section ``name``; ``body`` is written between its markers."""
    begin, end = markers(name)
    section = f"{begin}\n{body.strip()}\n{end}"
    text = path.read_text() if path.exists() else "# Benchmarks\n\n"
    if begin in text and end in text:
        start, stop = text.index(begin), text.index(end) + len(end)
        text = text[:start] + section + text[stop:]
    else:
        text = text.rstrip("\n") + "\n\n" + section + "\n"
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
