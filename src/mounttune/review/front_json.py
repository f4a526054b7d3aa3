"""The shape of ``front.json`` checked once, before any reader of a results folder touches it.

``mounttune report`` reads a folder that may have been edited by hand or damaged: every field the
readers use (:mod:`mounttune.review.results`, :mod:`mounttune.review.designs`,
:mod:`mounttune.review.decision`, :mod:`mounttune.report.html`) is checked here for its JSON type,
so that a wrong type anywhere is one line naming its JSON path (``front.json: front[3].k3 must be
a finite number, got 'x'``) instead of a ``KeyError`` or ``TypeError`` deep in the report.
Fields no reader uses are not checked; values inside free-form tables (optimiser settings, a mount
table, the validity warnings) may be any JSON value up to :data:`MAX_DEPTH` levels deep.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from ..errors import InputError

__all__ = ["MAX_DEPTH", "check_front_json"]

MAX_DEPTH = 32  # nesting of a free-form value (front.json as written is at most 6 deep)

Check = Callable[[Any, str], None]


class _Refused(Exception):
    """One failed check: its JSON path, the value found and the rule."""

    def __init__(self, path: str, value: Any, rule: str) -> None:
        super().__init__(path)
        self.path, self.value, self.rule = path, value, rule


def _shown(value: Any) -> Any:
    """The value as the message shows it: a container by its JSON type, a long string cut."""
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, str) and len(value) > 60:
        return value[:57] + "..."
    return value


def _number(nullable: bool = False) -> Check:
    def check(v: Any, path: str) -> None:
        if v is None and nullable:
            return
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _Refused(path, v, "be a finite number" + (" or null" if nullable else ""))

    return check


def _integer(low: int = 0, high: int | None = None, nullable: bool = False) -> Check:
    def check(v: Any, path: str) -> None:
        if v is None and nullable:
            return
        if isinstance(v, bool) or not isinstance(v, int) or v < low or (high is not None and v >= high):
            bound = f">= {low}" if high is None else f"in [{low}, {high - 1}]"
            raise _Refused(path, v, f"be an integer {bound}" + (" or null" if nullable else ""))

    return check


def _string(nullable: bool = False) -> Check:
    def check(v: Any, path: str) -> None:
        if not (isinstance(v, str) or (v is None and nullable)):
            raise _Refused(path, v, "be a string" + (" or null" if nullable else ""))

    return check


def _boolean(v: Any, path: str) -> None:
    if not isinstance(v, bool):
        raise _Refused(path, v, "be true or false")


def _free(v: Any, path: str, depth: int = 0) -> None:
    """Any JSON value, at most :data:`MAX_DEPTH` levels deep."""
    if depth > MAX_DEPTH:
        raise _Refused(path, v, f"be nested at most {MAX_DEPTH} levels deep")
    if isinstance(v, dict):
        for k, x in v.items():
            _free(x, f"{path}.{k}", depth + 1)
    elif isinstance(v, list):
        for i, x in enumerate(v):
            _free(x, f"{path}[{i}]", depth + 1)


def _array(item: Check, length: int | None = None, nullable: bool = False) -> Check:
    def check(v: Any, path: str) -> None:
        if v is None and nullable:
            return
        if not isinstance(v, list):
            raise _Refused(path, v, "be an array" + (" or null" if nullable else ""))
        if length is not None and len(v) != length:
            raise _Refused(path, f"{len(v)} values", f"hold {length} values (one per objective)")
        for i, x in enumerate(v):
            item(x, f"{path}[{i}]")

    return check


def _table(value: Check, nullable: bool = False) -> Check:
    """An object of any keys, each value checked by ``value``."""

    def check(v: Any, path: str) -> None:
        if v is None and nullable:
            return
        if not isinstance(v, dict):
            raise _Refused(path, v, "be an object" + (" or null" if nullable else ""))
        for k, x in v.items():
            value(x, f"{path}.{k}")

    return check


def _record(required: dict[str, Check], optional: dict[str, Check] | None = None, nullable: bool = False) -> Check:
    """An object holding every key of ``required`` (and maybe those of ``optional``), each checked."""

    def check(v: Any, path: str) -> None:
        if v is None and nullable:
            return
        if not isinstance(v, dict):
            raise _Refused(path, v, "be an object" + (" or null" if nullable else ""))
        for k, c in required.items():
            if k not in v:
                raise _Refused(f"{path}.{k}", "missing", "exist")
            c(v[k], f"{path}.{k}")
        for k, c in (optional or {}).items():
            if k in v:
                c(v[k], f"{path}.{k}")

    return check


def _names(v: Any, path: str) -> list[str]:
    """The keys of the object ``v`` (front.json's ``variables`` and ``constraints``)."""
    if not isinstance(v, dict):
        raise _Refused(path, v, "be an object keyed by name")
    return list(v)


def _schema(data: dict[str, Any]) -> dict[str, Check]:
    """The checks of front.json's fields, named after its own variables, objectives and constraints."""
    for key in ("variables", "constraints"):
        if key not in data:
            raise _Refused(key, "missing", "exist")
    variables = _names(data["variables"], "variables")
    constraints = _names(data["constraints"], "constraints")
    if "objectives" not in data:
        raise _Refused("objectives", "missing", "exist")
    _array(_string())(data["objectives"], "objectives")
    objectives: list[str] = data["objectives"]
    front = data.get("front")
    rows = len(front) if isinstance(front, list) else 0
    num, num_or_null = _number(), _number(nullable=True)
    per_constraint = _record({c: num_or_null for c in constraints})
    design = {v: num for v in variables}
    row = _record({**design, **{o: num for o in objectives}, "constraints": per_constraint},
                  {"status": _string(), "validity": _array(_free)})
    robust_check = _record({"checked_samples": _integer(), "worst": _table(num_or_null), "holds": _boolean})
    robust = _record(
        {"mode": _string(), "scenarios_description": _string(), "method": _string()},
        {
            "pick": _record({"design": _record(design), "objectives": _table(num), "nominal_objectives": _table(num),
                             "check": robust_check, "margins_relative": _table(num_or_null), "binding": _string(nullable=True)},
                            nullable=True),
            "nominal_knee": _record({"design": _record(design), "objectives": _table(num), "worst_objectives": _table(num),
                                     "check": robust_check}, nullable=True),
            "holding_designs": _integer(), "front_binding": _table(_integer()), "price_pct": _table(num_or_null, nullable=True),
        },
    )
    baseline = _record(
        {**{o: num_or_null for o in objectives}, "constraints": _table(num_or_null)},
        {"dominated_by": _integer(), "dominating_designs": _array(_integer(0, rows)), "improvement_pct": _table(num_or_null),
         "knee_improvement_pct": _table(num_or_null), "validity": _array(_free)},
    )
    return {
        "study": _string(), "description": _string(), "feasible": _boolean, "front": _array(row),
        "reference_point": _array(num, len(objectives), nullable=True), "hypervolume": num,
        "knee": _record({"index": _integer(0, rows)}, {"validity": _array(_free)}, nullable=True),
        "baselines": _table(baseline), "params": _table(num), "motor": _string(), "car": _string(),
        "road": _free, "model": _string(), "vehicle": _table(_free), "mount": _table(_free),
        "variables": _table(_record({"low": num, "high": num}, {"scale": _string(), "unit": _string()})),
        "constraints": _table(_record({"metric": _string(), "max": num}, {"sigma": num, "description": _string()})),
        "candidates": _record({"evaluated": _integer(), "feasible": _integer(), "infeasible": _integer()}),
        "least_infeasible": _array(_record({**design, "constraints": per_constraint}, {"violation": num_or_null})),
        "robust": robust,
        "provenance": _record(
            {"optimizer": _string()},
            {"settings": _table(_free), "seed": _integer(nullable=True), "evaluations": _integer(), "wall_time_s": num,
             "notes": _string()},
        ),
        "wall_time_s": num, "study_file": _string(), "study_sha256": _string(), "study_source_sha256": _string(),
        "vehicle_file": _table(_free),
    }


def check_front_json(data: dict[str, Any], label: str = "front.json") -> None:
    """Check the JSON types of every field of ``data`` (front.json's object) that a reader uses.

    Parameters
    ----------
    data : dict
        front.json as :func:`json.loads` returned it.
    label : str
        How the message names the file (the path as the user gave the folder).

    Raises
    ------
    InputError
        ``<label>: <JSON path> must <rule>, got <value>`` for the first field of a wrong type,
        missing where required, or nested deeper than :data:`MAX_DEPTH` where free-form.
    """
    try:
        for key, check in _schema(data).items():
            if key in data:
                check(data[key], key)
            elif key in ("front", "baselines", "provenance"):
                raise _Refused(key, "missing", "exist")
    except _Refused as refused:
        raise InputError(f"{label}: {refused.path}", _shown(refused.value), refused.rule) from None
