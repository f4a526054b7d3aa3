"""Plain-text tables and strict JSON for the command line."""

from __future__ import annotations

import json
import math
from typing import Any, Sequence

import numpy as np

__all__ = ["format_table", "jsonable", "print_json"]


def jsonable(obj: Any) -> Any:
    """Convert numpy values and containers to JSON types; non-finite floats become None (null)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    return obj


def print_json(obj: Any) -> None:
    """Print ``obj`` as strict JSON (no NaN/Infinity literals)."""
    print(json.dumps(jsonable(obj), indent=2, allow_nan=False))


def format_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A plain-text table with right-aligned numeric columns."""

    def cell(v: Any) -> str:
        if isinstance(v, (float, np.floating)):
            v = float(v)
            if not math.isfinite(v):
                return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
            return f"{v:.5g}"
        return str(v)

    cells = [[cell(v) for v in row] for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    def is_number(v: Any) -> bool:
        return isinstance(v, (int, float, np.number)) or v in ("-", "")

    numeric = [all(is_number(row[i]) for row in rows) for i in range(len(headers))]

    def line(vals: Sequence[str]) -> str:
        return "  ".join(v.rjust(w) if num else v.ljust(w) for v, w, num in zip(vals, widths, numeric)).rstrip()

    out = [line(list(headers)), line(["-" * w for w in widths])]
    out += [line(r) for r in cells]
    return "\n".join(out)
