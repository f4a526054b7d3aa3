"""The decision (``decision.json``, :mod:`mounttune.review.decision`) in words: the recommendation in
one sentence, the warnings one line each, and the summary block of the HTML report.

Everything here reads the decision's dict (as written to and read back from ``decision.json``) and
the constraint limits of front.json, so the terminal summary and the report show the same numbers.
Numbers follow :mod:`mounttune.review.numbers`: 3 significant figures, k3 in kN/m, c3 in N·s/m,
percentages with one decimal.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..review.decision import worst_margin
from ..review.numbers import display_unit, percent, show
from ..units import unit_of

__all__ = ["decision_lines", "limits_of", "recommendation_sentence", "summary_block", "warning_lines"]


def limits_of(report: Mapping[str, Any]) -> dict[str, float]:
    """Constraint name → limit (SI units) from front.json's ``constraints``."""
    return {c: float(d["max"]) for c, d in report.get("constraints", {}).items()}


def _box(tolerance: Mapping[str, Any]) -> str:
    return ", ".join(f"±{100 * float(b['relative']):g} % {n}" for n, b in tolerance.get("box", {}).items()) or "no toleranced variable"


def _margin_text(rec: Mapping[str, Any], limits: Mapping[str, float]) -> str:
    m = worst_margin(rec["tolerance"]["worst"], limits)
    if m is None:
        return "no constraint applies over its tolerance box"
    c, v = m
    return (f"its worst margin over the tolerance box ({_box(rec['tolerance'])}) is {100 * v:.1f} % of the {c} limit"
            + ("" if rec["tolerance"]["holds"] else " (broken)"))


def _gain(v: Any) -> float:
    return math.nan if v is None else float(v)


def recommendation_sentence(decision: Mapping[str, Any], limits: Mapping[str, float]) -> str:
    """The recommendation in one sentence: the rounded design, its gains over each baseline, its worst
    tolerance margin; or why nothing is recommended."""
    rec = decision.get("recommended")
    if rec is None:  # the decision's first rule says why (no feasible design; a comparison recommends none)
        rules = decision.get("rules") or []
        return str(rules[0]) if rules else "Nothing is recommended: no design satisfies the study's constraints."
    design = ", ".join(f"{n} = {show(v, unit_of(n))}" for n, v in rec["design"].items())
    gains = "; ".join(
        f"{', '.join(f'{o} {percent(_gain(g))}' for o, g in by.items())} against {b}" for b, by in rec["gains_percent"].items()
    )
    return (f"Recommended: the {rec['name']}, specified as {design}; it gains {gains or 'nothing (no baseline)'}; "
            f"{_margin_text(rec, limits)}.")


def warning_lines(decision: Mapping[str, Any]) -> list[str]:
    """One line per warning: ``WARNING <kind> (<design>): <message>``."""
    return [f"WARNING {w['kind']} ({w['design']}): {w['message']}" for w in decision.get("warnings", [])]


def decision_lines(decision: Mapping[str, Any], limits: Mapping[str, float]) -> list[str]:
    """The top of the terminal summary: the sentence, then the warnings (or that there are none)."""
    return [recommendation_sentence(decision, limits), *(warning_lines(decision) or ["no warnings"])]


def _cell(value: float | None, unit: str = "") -> dict[str, Any]:
    """A table cell: ``text`` in the display unit of ``unit`` (3 significant figures; the unit is in the
    header), ``value`` the SI value in full precision (repr)."""
    if value is None or not math.isfinite(float(value)):
        return {"text": "n/a", "value": ""}
    _, factor = display_unit(unit)
    return {"text": show(float(value) * factor), "value": repr(float(value))}


def summary_block(decision: Mapping[str, Any], limits: Mapping[str, float]) -> dict[str, Any] | None:
    """The report's first section: the sentence, a one-row table (design, its variables, each objective,
    its gain against each baseline, its worst margin over the tolerance box), the warnings and the rules.

    Returns None when nothing is recommended (the block then shows the sentence and the warnings only).
    """
    rec = decision.get("recommended")
    out: dict[str, Any] = {
        "sentence": recommendation_sentence(decision, limits),
        "warnings": [dict(w) for w in decision.get("warnings", [])],
        "rules": list(decision.get("rules", [])),
        "table": None,
    }
    if rec is None:
        return out
    variables = [{"name": n, "unit": display_unit(unit_of(n))[0], "cell": _cell(v, unit_of(n))} for n, v in rec["design"].items()]
    objectives = [{"name": o, "unit": display_unit(unit_of(o))[0], "cell": _cell(v, unit_of(o))} for o, v in rec["objectives"].items()]
    gains = [{"baseline": b, "objective": o, "cell": _pct_cell(g)} for b, by in rec["gains_percent"].items() for o, g in by.items()]
    m = worst_margin(rec["tolerance"]["worst"], limits)
    out["table"] = {
        "name": rec["name"], "variables": variables, "objectives": objectives, "gains": gains,
        "baselines": list(rec["gains_percent"]), "objective_names": list(rec["objectives"]),
        "margin": _pct_cell(None if m is None else 100 * m[1]), "margin_constraint": None if m is None else m[0],
        "holds": bool(rec["tolerance"]["holds"]), "box": _box(rec["tolerance"]),
    }
    return out


def _pct_cell(v: Any) -> dict[str, Any]:
    """A percentage cell: one decimal, signed; ``value`` the full-precision percentage."""
    if v is None or not math.isfinite(float(v)):
        return {"text": "n/a", "value": ""}
    return {"text": percent(float(v)).removesuffix(" %"), "value": repr(float(v))}
