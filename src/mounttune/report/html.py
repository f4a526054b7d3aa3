"""The design-comparison report: one self-contained HTML file built from a results folder.

The report renders only: :func:`~mounttune.review.evidence.gather_evidence` computes everything it
shows (the designs with comfort and lift-off, robustness over the tolerance box, the limit and
semi-active fronts, frequency responses, whole-vehicle runs, the decision); :func:`build_context`
turns that evidence into the template's display values (every number through :func:`_num` or
:func:`_pct`, its full-precision value kept in ``data-value``); :func:`render` fills the jinja2
template (autoescaped); :func:`write_report` does the three and writes the file atomically. Figures
are inline SVG and the page loads nothing else. The first section is the decision
(``decision.json``): the recommendation in one sentence, a one-row table and the warnings.

How every number is obtained is stated beside it (see :data:`METHODS`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from ..review.designs import ACTIVE_TOL, ReviewedDesign, comfort_objective, json_value
from ..review.evidence import OVERLAY_POINTS, Evidence, gather_evidence
from ..review.limit import LimitFront, LimitReview, SemiActiveFront
from ..review.methods import METHODS, SINE_AMPLITUDE, VEHICLE_NOTE, is_rms
from ..review.numbers import digits_apart, display_unit, number, probability
from ..review.responses import VEHICLE_OUTPUTS, FrequencyCurves, RoadRun, Trace
from ..review.results import Results, __version__, load_results
from ..units import (
    BODY_PARAMETERS,
    PARAMETERS,
    SEAT_PARAMETERS,
    axle_parameter,
    describe,
)
from ..units import quantity as _quantity
from .decision_text import limits_of, summary_block
from .figures_svg import axis_label, design_space_figure, pairs_figure, pareto_figure, response_figure, trace_figure
from .files import atomic_write_text

__all__ = ["METHODS", "build_context", "frequency_figure", "quantity", "render", "response_figures", "run_cells", "run_figure", "write_report"]

VEHICLE_ABSENT = ("Frequency-response overlays and whole-vehicle jump and sine runs are not shown for a vehicle study: the "
                  "frequency responses of this report are the quarter car's, and the time-domain vehicle runs of this "
                  "report place one corner design at all four wheels; the objectives, constraints and robustness above "
                  "are the exact whole-vehicle values.")
VEHICLE_NO_SEAT = " ISO 2631-1 comfort is not shown: the vehicle has no seat (add seat = \"driver\" or a [car.seat] table to [car])."

def quantity(name: str) -> tuple[str, str]:
    """Unit and description of a parameter, output or metric (from :mod:`mounttune.units`)."""
    if name in PARAMETERS:
        return PARAMETERS[name].unit, PARAMETERS[name].description
    if name in BODY_PARAMETERS:
        return BODY_PARAMETERS[name].unit, BODY_PARAMETERS[name].description
    if name in SEAT_PARAMETERS:
        return SEAT_PARAMETERS[name].unit, SEAT_PARAMETERS[name].description
    axle = axle_parameter(name)
    if axle is not None:
        return axle.unit, describe(name).rsplit(" (", 1)[0]
    try:
        q = _quantity(name)
    except KeyError:
        return "", name
    corner = name[len(q.name) + 1 :]
    return q.unit, q.description + (f" (wheel {corner})" if corner else "")


def _num(v: Any, unit: str = "", digits: int = 3) -> dict[str, Any]:
    """A table cell: ``text`` in the display unit of the SI ``unit`` (mm, kN/m, …) to ``digits``
    significant figures (:mod:`mounttune.review.numbers`); ``value`` the full-precision SI repr (data-value)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return {"text": "n/a" if v is None or math.isnan(v) else ("∞" if v > 0 else "−∞"), "value": "" if v is None else repr(float(v))}
    v = float(v)
    return {"text": number(v, unit, digits), "value": repr(v)}


def _prob(p: Any) -> dict[str, Any]:
    """A probability cell (``< 1e-6`` below the Gaussian model's floor)."""
    cell = _num(p)
    if cell["value"] and math.isfinite(float(p)):
        cell["text"] = probability(float(p))
    return cell


def _unit(name: str) -> str:
    """The display unit of a quantity's SI unit (kN/m for N/m, mm for m)."""
    return display_unit(quantity(name)[0])[0]


def _pct(v: float | None, ref: float | None) -> dict[str, Any]:
    """Change of ``v`` against ``ref`` in percent; n/a where either does not apply (None: a NaN
    that front.json stores as null, e.g. the motor rattle of the integral motor)."""
    if v is None or ref is None or not (math.isfinite(v) and math.isfinite(ref)) or ref == 0:
        return {"text": "n/a", "value": ""}
    p = 100.0 * (v - ref) / abs(ref)
    return {"text": f"{p:+.1f} %", "value": repr(p)}



# ----- display values of the evidence -------------------------------------------------------------
def _design_row(d: ReviewedDesign, vnames: tuple[str, ...], objectives: tuple[str, ...], cons: Any) -> dict[str, Any]:
    return {
        "label": d.label, "kind": d.kind, "motor": d.motor,
        "vars": [_num(d.vars[v], quantity(v)[0]) for v in vnames],
        "F": [_num(d.F[o], quantity(o)[0]) for o in objectives],
        "C": [_num(d.C.get(c.name), quantity(c.metric)[0]) for c in cons],
        "aw": _num(d.comfort_value), "comfort": d.comfort, "lift_off": _prob(d.lift_off),
        "active": ", ".join(d.active) or "none",
        "linear": "warning: " + ", ".join(w.rule for w in d.validity) if d.validity else "ok",
        "linear_why": " ".join(w.message for w in d.validity),
    }


def _changes(designs: list[ReviewedDesign], objectives: tuple[str, ...], cons: Any) -> list[dict[str, Any]]:
    """Each chosen design against each baseline, in percent."""
    out = []
    for d in designs:
        if d.kind != "chosen":
            continue
        for b in designs:
            if b.kind != "baseline":
                continue
            out.append({
                "design": d.label, "baseline": b.label,
                "F": [_pct(d.F[o], b.F[o]) for o in objectives],
                "C": [_pct(d.C.get(c.name) or math.nan, b.C.get(c.name) if b.C.get(c.name) is not None else math.nan) for c in cons],
            })
    return out


def _spread(nominal: Any, best: float, worst: float, unit: str) -> dict[str, Any]:
    """Nominal / best / worst cells with as many digits as tell best and worst apart (3 to 6)."""
    nominal = math.nan if nominal is None else float(nominal)
    digits = digits_apart([nominal, best, worst], unit)
    return {"nominal": _num(nominal, unit, digits), "best": _num(best, unit, digits), "worst": _num(worst, unit, digits)}


def _robust_rows(ev: Evidence) -> list[dict[str, Any]]:
    study, data = ev.results.study, ev.results.data
    rows = []
    for lab, rb in ev.robust.items():
        rec = data["front"][ev.chosen[lab]]
        worst_vs = {name: [_pct(float(rb.F_worst[j]), b[o]) for j, o in enumerate(study.objectives)]
                    for name, b in data.get("baselines", {}).items()}
        Cw = rb.C_worst
        rows.append({
            "label": lab,
            "F": [_spread(rec[o], float(rb.F_best[j]), float(rb.F_worst[j]), quantity(o)[0]) for j, o in enumerate(study.objectives)],
            "C": [{"worst": _num(Cw[k], quantity(c.metric)[0]), "holds": bool(math.isnan(Cw[k]) or Cw[k] <= c.limit)}
                  for k, c in enumerate(study.constraints)],
            "worst_vs": worst_vs, "samples": rb.samples, "points": rb.points,
        })
    return rows


def _limit_context(lim: LimitReview, objectives: tuple[str, ...]) -> dict[str, Any]:
    """The template's limit section: its numbers, or only the reason why the report has none."""
    if lim.reason is not None:
        return {"reason": lim.reason}
    assert lim.F is not None and lim.distances is not None
    out: dict[str, Any] = {
        "reason": None, "F": lim.F.tolist(), "budget": _num(lim.budget), "fraction": _num(lim.fraction),
        "fraction_low": _num(lim.fraction_low), "limit_hv": _num(lim.limit_hv), "limit_hv_bound": _num(lim.limit_hv_bound),
        "distances": [{"label": lab, "cells": [{"low": _num(float(lo[j]), "", 2), "high": _num(float(hi[j]), "", 2)} for j in range(len(objectives))]}
                      for lab, (lo, hi) in lim.distances.items()],
        "not_applied": lim.not_applied,
    }
    if lim.semi is not None:
        block = lim.semi.summary
        points = []
        for rec in block["front"]:
            points.append({
                "vars": [_num(rec[k], quantity("k3" if k == "k3" else "c3")[0]) for k in ("k3", "c_sky", "c_gnd")],
                "F": [_with_error(rec[o], rec[f"{o}_error"], quantity(o)[0]) for o in objectives],
                "force": _num(rec["mount_force_rms"], "N"),
            })
        out["semi"] = {
            "F": lim.semi.F.tolist(), "F_error": lim.semi.F_error.tolist(), "tag": lim.semi.tag,
            "method": block["method"], "law": block["law"], "hypervolume": _num(block["hypervolume"]),
            "fraction": _num(block["hypervolume_fraction_of_active"]), "below_limit": block["points_below_active_limit_at_3sigma"],
            "budget_exceeded": block["active_budget_exceeded"], "designs_simulated": block["simulation"]["designs_simulated"],
            "points": points,
        }
    return out


def _with_error(value: float, error: float, unit: str) -> dict[str, Any]:
    """A simulated value ± its 1σ error: the error to 2 significant figures and the value to the same
    decimal place (no digit the error does not earn); an exact value (error ≤ 1e-9 of it) to 3 figures."""
    exact = error <= 1e-9 * abs(value)
    if exact or not math.isfinite(error) or error <= 0:
        return {"value": _num(value, unit), "error": {"text": number(error, unit, 2), "value": repr(float(error))}, "exact": exact}
    factor = display_unit(unit)[1]
    e, v = error * factor, value * factor
    decimals = max(0, 1 - math.floor(math.log10(e)))
    return {"value": {"text": f"{v:.{decimals}f}", "value": repr(float(value))},
            "error": {"text": f"{e:.{decimals}f}", "value": repr(float(error))}, "exact": False}


def frequency_figure(curves: FrequencyCurves, subject: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """The frequency-response figure entry (and its plotted data); ``subject`` names the solid curves."""
    labels = {o: axis_label(o, "Amplitude of") for o in curves.outputs}
    svg, data = response_figure(curves.freqs_hz, curves.outputs, labels, curves.curves)
    fig = {"id": "fig-frf", "title": "Frequency responses", "svg": svg, "method": METHODS["frf"],
           "caption": f"Steady-state amplitudes on a sine road of {SINE_AMPLITUDE * 1e3:g} mm amplitude (the seed's §III "
           f"input), {subject} (solid; shaded: envelope over the tolerance box's corners, mid-edges and centre) "
           "against the baselines (dashed)."}
    return fig, data


def run_cells(tr: Trace) -> list[dict[str, Any]]:
    """Peak and RMS cells of one design's run, per output of :data:`VEHICLE_OUTPUTS`."""
    return [{"peak": _num(tr.peak[o], quantity(o)[0]), "rms": _num(tr.rms[o], quantity(o)[0])} if o in tr.trace
            else {"peak": _num(None), "rms": _num(None)}
            for o in VEHICLE_OUTPUTS]


def run_figure(run: RoadRun, subject: str, solid: str) -> tuple[dict[str, Any], Any]:
    """The figure entry of one road's vehicle traces (and its plotted data): ``subject`` says what
    sits at every corner, ``solid`` which designs are drawn solid."""
    road, window = run.road, run.window
    title = f"{road.description} at {run.speed:g} m/s"
    labels = {o: axis_label(o, "") for o in VEHICLE_OUTPUTS}
    svg, fd = trace_figure(run.figure_id, title, run.t, window, VEHICLE_OUTPUTS, labels, [t.as_plot() for t in run.traces],
                           run.road_heights)
    fig = {"id": run.figure_id, "title": "Whole vehicle: " + road.description.split(":")[0].split(",")[0], "svg": svg,
           "method": METHODS["vehicle"],
           "caption": f"Small-EV vehicle ({VEHICLE_NOTE}) with {subject} at every corner, "
           f"{title}; shown {window[0]:g}–{window[1]:g} s. {solid} designs solid (shaded: envelope over the tolerance "
           "box's corners and centre), baselines dashed."}
    return fig, fd


def _figures(ev: Evidence, limit: dict[str, Any] | None) -> tuple[list[dict[str, Any]], dict[str, Any], list[dict[str, Any]]]:
    """(figure entries, their plotted data, vehicle-run table rows)."""
    study, data, front = ev.results.study, ev.results.data, ev.results.front
    objectives = study.objectives
    semi = limit.get("semi") if limit else None
    with_limit = bool(limit and not limit["reason"])
    labels = {o: axis_label(o, "RMS" if is_rms(o) else "") for o in objectives}
    figures: list[dict[str, Any]] = []
    fig_data: dict[str, Any] = {}
    if front.F.shape[1] >= 2 and len(front):
        bands = {lab: (rb.F.min(axis=0).tolist(), rb.F.max(axis=0).tolist()) for lab, rb in ev.robust.items()}
        baselines = {k: [json_value(b[o]) for o in objectives] for k, b in data.get("baselines", {}).items()}
        mount_only = ev.overlay
        svg, fd = pareto_figure(front, labels, baselines, ev.chosen, bands, data.get("reference_point"),
                                limit["F"] if with_limit and limit else None,
                                semi_active=(semi["F"], semi["F_error"], semi["tag"]) if semi else None,
                                overlay=(f"front with only {', '.join(mount_only.variables)} free", mount_only.F.tolist()) if mount_only else None)
        shown = fd["candidates"]
        figures.append({"id": "fig-pareto", "title": "The front and the chosen designs", "svg": svg,
                        "method": METHODS["front"] + (f"; active limit: {METHODS['limit']}" if with_limit else "")
                        + (f"; semi-active front: {METHODS['semi_active']}" if semi else ""),
                        "caption": "Left: the front (black) of the first two objectives, zoomed on it, with the chosen designs (stars) "
                        "and the baselines named beside them (a baseline outside the zoomed axes is marked at the edge, \"off scale\"), "
                        "and, as shaded rectangles, the range of the chosen designs' objectives over the tolerance box. "
                        "× marks the hypervolume reference point. Right: the full range for context, with the "
                        f"{shown['dominated']['shown']} dominated (grey) and {shown['infeasible']['shown']} infeasible (red) candidates "
                        "drawn (of " f"{shown['dominated']['total']} and {shown['infeasible']['total']}) and the zoomed region framed."
                        + (" The blue line is the active limit: no passive or semi-active mount can lie below it." if with_limit else "")
                        + (" Magenta circles with ±1σ error bars: the semi-active front (simulated; a point without bars is a "
                           "passive mount, exact; the legend says when bars are smaller than the markers)." if semi else "")
                        + (f" Grey dashes: the front of the same study with only {' and '.join(mount_only.variables)} free and the "
                           f"other variables at the study car's values (grid of {OVERLAY_POINTS} values per variable, exact H2)."
                           if mount_only else "")})
        fig_data["fig-pareto"] = fd
        space = ev.design_space
        if space is not None:
            svg, fd = design_space_figure(space, front, ev.chosen, dict(study.tolerance), labels, {c.name: c.description for c in study.constraints},
                                          {d.label: d.vars for d in ev.designs if d.kind == "baseline"})
            figures.append({"id": "fig-design-space", "title": f"Design space: {space.variables[0]} and {space.variables[1]}", "svg": svg,
                            "method": f"the study's problem (nominal car, exact H2) evaluated on a {len(space.axes[0])} × "
                            f"{len(space.axes[1])} grid{' (log-spaced)' if any(space.log) else ''} spanning the variables' bounds; "
                            "contours and limit lines by marching squares (linear between grid points)",
                            "caption": f"One panel per objective over {space.variables[0]} and {space.variables[1]}: its contours (grey, "
                            "values labelled), the line where each constraint reaches its limit (coloured dashes; shaded: a "
                            "constraint broken), the front designs (black dots), the chosen designs (stars) with their tolerance "
                            "boxes and the baselines that have these variables."
                            + (f" The other variables are held at the knee's values ({', '.join(f'{k} = {v:.3g}' for k, v in space.fixed.items())}); "
                               f"{space.variables[0]} and {space.variables[1]} move the objectives most (each swept over its bounds alone); "
                               "the front designs are projected onto the plane." if space.fixed else "")})
            fig_data["fig-design-space"] = fd
    if front.F.shape[1] >= 3 and len(front):
        svg, fd = pairs_figure(front, labels)
        figures.append({"id": "fig-pareto-pairs", "title": "Pareto front: every pair of objectives", "svg": svg, "method": METHODS["front"],
                        "caption": f"All {len(front)} front designs projected on each pair of the {front.F.shape[1]} objectives "
                        "(a design non-dominated in all of them may look dominated in one projection)."})
        fig_data["fig-pareto-pairs"] = fd
    rows = response_figures(ev.frequency, ev.runs, figures, fig_data, "chosen designs", "the study car", "Chosen")
    return figures, fig_data, rows


def response_figures(frequency: FrequencyCurves | None, runs: list[RoadRun], figures: list[dict[str, Any]],
                     fig_data: dict[str, Any], frf_subject: str, run_subject: str, solid: str) -> list[dict[str, Any]]:
    """Append the frequency-response and vehicle-run figures (and their data) of a report; returns the
    vehicle table's row groups: per road its description and a row (peak and RMS) per design."""
    if frequency is not None:
        fig, fd = frequency_figure(frequency, frf_subject)
        figures.append(fig)
        fig_data["fig-frf"] = fd
    rows = []
    for run in runs:
        fig, fd = run_figure(run, run_subject, solid)
        figures.append(fig)
        fig_data[run.figure_id] = fd
        rows.append({"road": run.road.description, "rows": [{"design": tr.label, "cells": run_cells(tr)} for tr in run.traces]})
    return rows


def build_context(res: Results, semi_active: bool = False, semi_front: SemiActiveFront | None = None,
                  active_limit: LimitFront | str | None = None, evidence: Evidence | None = None) -> dict[str, Any]:
    """Everything the template shows, as display values (see the module docstring).

    Parameters
    ----------
    res : Results
        A results folder read back (:func:`~mounttune.review.results.load_results`).
    semi_active, semi_front, active_limit
        As :func:`~mounttune.review.evidence.gather_evidence`.
    evidence : Evidence, optional
        The folder's evidence when already gathered (the other arguments are then unused).

    Returns
    -------
    dict
        The template's values.
    """
    ev = evidence if evidence is not None else gather_evidence(res, semi_active, semi_front, active_limit)
    study, data, front = res.study, res.data, res.front
    objectives, cons, vnames = study.objectives, study.constraints, study.variable_names
    vehicle = ev.vehicle
    tol = dict(study.tolerance)
    limit = _limit_context(ev.limit, objectives)
    figures, fig_data, vehicle_rows = _figures(ev, limit)
    prov = data.get("provenance", {})
    car = study.car
    if vehicle:
        car_rows = [{"name": k, "value": _num(v, quantity(k)[0]), "unit": _unit(k), "description": quantity(k)[1], "variable": False}
                    for k, v in study.fixed_params.items()]
    else:
        car_rows = [{"name": k, "value": _num(float(car.value_of(k)), quantity(k)[0]), "unit": _unit(k), "description": quantity(k)[1],
                     "variable": k in vnames} for k in car.parameter_names()]
    return {
        "summary": summary_block(ev.decision, limits_of(data)),
        "version": __version__,
        "format": data.get("format"),
        "study": study,
        "study_sha256": data.get("study_sha256"),
        "study_text": res.study_text,
        "car": car_rows,
        "vehicle_absent": (VEHICLE_ABSENT + ("" if study.vehicle is not None and study.vehicle.seat is not None else VEHICLE_NO_SEAT)) if vehicle else "",
        # the comfort column: the quarter car's a_w, the vehicle seat's a_v
        "comfort_quantity": "a_v at the seat" if vehicle else "a_w",
        # an objective that is the comfort value: the comfort column would repeat it (its label stays)
        "comfort_objective": comfort_objective(study),
        "road": [{"class": p.road_class, "speed": _num(p.speed), "weight": _num(p.weight),
                  "gd_n0": _num(p.spectrum().gd_n0), "psd": _num(p.spectrum().white_velocity_psd)} for p in study.road],
        "objectives": [{"name": o, "unit": _unit(o), "description": quantity(o)[1]} for o in objectives],
        "constraints": [{"name": c.name, "metric": c.metric, "sigma": _num(c.sigma), "max": _num(c.limit, quantity(c.metric)[0]), "unit": _unit(c.metric),
                         "description": c.description} for c in cons],
        "variables": [{"name": v.name, "low": _num(v.low, quantity(v.name)[0]), "high": _num(v.high, quantity(v.name)[0]), "scale": v.scale,
                       "unit": _unit(v.name),
                       "tolerance": tol.get(v.name)} for v in study.variables],
        "optimizer": prov.get("optimizer"),
        "settings": json.dumps(prov.get("settings", {}), sort_keys=True),
        "seed": prov.get("seed"),
        "evaluations": prov.get("evaluations"),
        "wall_time": _num(data.get("wall_time_s", prov.get("wall_time_s"))),
        "notes": prov.get("notes", ""),
        "candidates": data.get("candidates", {}),
        "feasible": bool(len(front)),
        "front_size": len(front),
        "hypervolume": _num(data.get("hypervolume")),
        "reference_point": [_num(v) for v in (data.get("reference_point") or [])],
        "reference_name": study.reference_point if isinstance(study.reference_point, str) else None,
        "objective_names": list(objectives),
        "constraint_objs": list(cons),
        "variable_names": [f"{v} ({_unit(v)})" if _unit(v) else v for v in vnames],  # header text
        "designs": [_design_row(d, vnames, objectives, cons) for d in ev.designs],
        "changes": _changes(ev.designs, objectives, cons),
        "baseline_names": list(data.get("baselines", {})),
        "robust": _robust_rows(ev),
        "tolerance": tol,
        "active_tol": ACTIVE_TOL,
        "figures": figures,
        "figure_data": fig_data,
        "vehicle_rows": vehicle_rows,
        "vehicle_speed": study.road[0].speed,
        "methods": METHODS | ({"h2": METHODS["vehicle_h2"], "comfort": METHODS["vehicle_comfort"]} if vehicle else {}),
        "rough_point": ev.designs[0].point if ev.designs else "",
        "least_infeasible": data.get("least_infeasible", []),
        "limit": limit,
        "robust_design": _robust_section(data, objectives, vnames),
    }

def _robust_section(data: dict[str, Any], objectives: tuple[str, ...], vnames: tuple[str, ...]) -> dict[str, Any] | None:
    """The robust pick beside the nominal knee, from front.json's ``robust`` block (None without one)."""
    rb = data.get("robust")
    if not rb:
        return None
    cons = data.get("constraints", {})

    def row(label: str, design: dict[str, float], worst_F: dict[str, float] | None, nominal_F: dict[str, float],
            check: dict[str, Any]) -> dict[str, Any]:
        return {
            "label": label, "vars": [_num(design[v], quantity(v)[0]) for v in vnames],
            "worst": [_num(worst_F[o], quantity(o)[0]) if worst_F else _num(None) for o in objectives],
            "nominal": [_num(nominal_F[o], quantity(o)[0]) for o in objectives],
            "holds": bool(check["holds"]),
            "broken": [f"{c} ({check['worst'][c]:.4g} > {cons[c]['max']:.4g})" for c, v in check["worst"].items()
                       if c in cons and not v <= cons[c]["max"]],
            "samples": check["checked_samples"],
        }

    rows = []
    pick, nk = rb.get("pick"), rb.get("nominal_knee")
    if pick is not None:
        rows.append(row("robust pick", pick["design"], pick["objectives"], pick["nominal_objectives"], pick["check"]))
    if nk is not None:
        rows.append(row("nominal knee", nk["design"], nk["worst_objectives"], nk["objectives"], nk["check"]))
    return {
        "mode": rb["mode"], "scenarios": rb["scenarios_description"], "method": rb["method"], "rows": rows,
        "holding": rb.get("holding_designs", 0), "front_size": len(data.get("front", [])),
        "binding": pick["binding"] if pick else None,
        "margin": _num(100 * pick["margins_relative"][pick["binding"]]) if pick and pick.get("binding") else None,
        "price": [{"objective": o, "pct": _num(v)} for o, v in (rb.get("price_pct") or {}).items()],
        "front_binding": rb.get("front_binding", {}),
    }


# ----- rendering --------------------------------------------------------------------------------
def render(context: dict[str, Any]) -> str:
    """The report's HTML from :func:`build_context`'s dict (jinja2, autoescape on)."""
    from .pages import render_page

    return render_page("report.html.j2", context)


def write_report(folder: str | Path, out: str | Path | None = None, semi_active: bool = False,
                 semi_front: SemiActiveFront | None = None, active_limit: LimitFront | str | None = None) -> Path:
    """Build the report of a results folder and write it (default ``folder/report.html``);
    ``semi_active``, ``semi_front``, ``active_limit``: see :func:`build_context`."""
    res = load_results(folder)
    target = Path(out) if out is not None else res.folder / "report.html"
    html = render(build_context(res, semi_active, semi_front, active_limit))
    return atomic_write_text(target, html)
