"""The compare report (``mounttune compare``): named designs on one road, rendered from
:func:`~mounttune.review.compare.review_comparison`'s evidence into ``compare.html.j2`` (which
shares its blocks with the design report)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..review.compare import (
    DESIGN_PARAMETERS,
    Comparison,
    ComparisonEvidence,
    comfort_reaction,
    compare_decision,
    review_comparison,
)
from ..review.methods import PRESET_NOTES
from ..review.results import __version__
from ..units import PARAMETERS
from .decision_text import summary_block
from .files import atomic_write_text
from .html import METHODS, _num, _pct, _prob, _spread, _unit, quantity, response_figures
from .pages import render_page

__all__ = ["DECISION_FILE", "REPORT_FILE", "build_compare_context", "render_compare", "write_compare"]

REPORT_FILE = "compare.html"
DECISION_FILE = "decision.json"  # beside compare.html (review.compare.compare_decision)


def _change_rows(comp: Comparison, values: dict[str, dict[str, float]]) -> list[dict[str, Any]]:
    rows = []
    for d in comp.designs:
        for b in comp.baselines:
            if b == d.name:
                continue
            rows.append({"design": d.name, "baseline": b,
                         "cells": [_pct(values[d.name][m], values[b][m]) for m in comp.metrics]})
    return rows


def _span(F: np.ndarray, reduce: Any) -> float:
    return float(reduce(F)) if np.any(np.isfinite(F)) else math.nan


def build_compare_context(comp: Comparison, evidence: ComparisonEvidence | None = None,
                          decision: dict[str, Any] | None = None) -> dict[str, Any]:
    """Everything ``compare.html.j2`` shows, as display values (``evidence``, ``decision``: already computed)."""
    ev = evidence if evidence is not None else review_comparison(comp)
    decision = decision if decision is not None else compare_decision(ev)
    values, point = ev.values, comp.road
    rows = []
    for d in comp.designs:
        aw = values[d.name]["aw"]
        rows.append({
            "label": d.name, "kind": "baseline" if d.name in comp.baselines else "design", "motor": d.motor,
            "F": [_num(values[d.name][m], quantity(m)[0]) for m in comp.metrics], "aw": _num(aw), "comfort": comfort_reaction(aw),
            "lift_off": _prob(values[d.name]["lift_off"]),
        })
    robust_rows = []
    for name, rb in ev.robust.items():
        F = rb["F"]
        robust_rows.append({
            "label": name, "samples": F.shape[0], "points": rb["points"],
            "box": ", ".join(f"{k} ± {comp.tolerance[k] * 100:.0f} %" for k in rb["names"]),
            "F": [_spread(values[name][m], _span(F[:, j], np.nanmin), _span(F[:, j], np.nanmax), quantity(m)[0])
                  for j, m in enumerate(comp.metrics)],
            "worst_vs": {b: [_pct(float(np.max(F[:, j])), values[b][m]) for j, m in enumerate(comp.metrics)]
                         for b in comp.baselines if b != name},
        })
    figures: list[dict[str, Any]] = []
    fig_data: dict[str, Any] = {}
    vrows = response_figures(ev.frequency, ev.runs, figures, fig_data, "compared designs", "each design", "Compared")
    spectrum = point.spectrum()
    params = []
    for d in comp.designs:
        params.append({"name": d.name, "preset": d.preset, "motor": d.motor, "note": d.note,
                       "overrides": ", ".join(sorted(d.overrides)) or "none",
                       "values": [_num(float(getattr(d.car, k)), PARAMETERS[k].unit) if k in d.car.parameter_names() else _num(None)
                                  for k in DESIGN_PARAMETERS],
                       "source": PRESET_NOTES[d.preset]})
    return {
        "summary": summary_block(decision, {}),
        "decision": decision,
        "version": __version__,
        "comparison": comp,
        "sha256": comp.sha256,
        "text": comp.text,
        "param_names": [{"name": k, "unit": _unit(k), "description": PARAMETERS[k].description} for k in DESIGN_PARAMETERS],
        "params": params,
        "road": {"class": point.road_class, "speed": _num(point.speed), "gd_n0": _num(spectrum.gd_n0),
                 "psd": _num(spectrum.white_velocity_psd)},
        "metrics": [{"name": m, "unit": _unit(m), "description": quantity(m)[1]} for m in comp.metrics],
        "metric_names": list(comp.metrics),
        # a_w is the body_accel_wk metric at the same road: its column would repeat that one (the label stays)
        "comfort_metric": "body_accel_wk" if "body_accel_wk" in comp.metrics else None,
        "designs": rows,
        "changes": _change_rows(comp, values),
        "baseline_names": list(comp.baselines),
        "robust": robust_rows,
        "tolerance": comp.tolerance,
        "figures": figures,
        "figure_data": fig_data | {"metrics": values},
        "vehicle_rows": vrows,
        "vehicle_speed": point.speed,
        "methods": METHODS,
    }


def render_compare(comp: Comparison) -> str:
    """The comparison report's HTML."""
    return render_page("compare.html.j2", build_compare_context(comp))


def write_compare(comp: Comparison, out_dir: str | Path) -> Path:
    """Render the report of ``comp`` and write ``out_dir/compare.html`` atomically."""
    return atomic_write_text(Path(out_dir) / REPORT_FILE, render_compare(comp))
