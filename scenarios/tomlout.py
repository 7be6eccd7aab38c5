"""Writing the small TOML files the software itself produces (a fitted population), without a
dependency: tables of strings, numbers, booleans and (nested) lists of numbers."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dumps(data: Mapping[str, Any], *, header: str = "") -> str:
    """TOML text for ``data``; ``None`` values are left out, nested mappings become tables."""
    lines = [f"# {line}" if line else "#" for line in header.splitlines()]

    def table(prefix: str, d: Mapping[str, Any]) -> None:
        plain = [(k, v) for k, v in d.items() if v is not None and not isinstance(v, Mapping)]
        nested = [(k, v) for k, v in d.items() if isinstance(v, Mapping)]
        if prefix and (plain or not nested):
            lines.append("")
            lines.append(f"[{prefix}]")
        lines.extend(f"{k} = {_value(v)}" for k, v in plain)
        for k, v in nested:
            table(f"{prefix}.{k}" if prefix else k, v)

    table("", data)
    return "\n".join(lines).lstrip("\n") + "\n"
