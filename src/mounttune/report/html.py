"""The design-comparison report: one self-contained HTML file built from a results folder.

The first section is the decision (``decision.json``, :mod:`mounttune.review.decision`, read back
from the folder): the recommendation in one sentence, a one-row table and the warnings, then the
contents. :func:`build_context` recomputes what front.json does not hold (robustness over the tolerance box,
frequency responses, whole-vehicle runs, comfort and lift-off) from the study copied into the
folder; :func:`render` fills the jinja2 template (autoescaped) with it; :func:`write_report` does
both and writes the file atomically. Figures are inline SVG and the page loads nothing else.

How every number is obtained is stated beside it (see :data:`METHODS`).
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..design.baselines import baseline_cars
from ..design.limits import LimitFront, compare_with_limit, limit_front
from ..design.problem import QuarterCarProblem
from ..design.semiactive import (
    SemiActiveFront,
    SemiActiveSettings,
    semi_active_front,
    semi_active_summary,
)
from ..design.study import Study
from ..design.vehicle_problem import VehicleProblem, baseline_vehicles, problem_for
from ..errors import InputError, MounttuneError
from ..metrics.comfort import WK_OUTPUT, comfort_reaction
from ..metrics.derived import DERIVED
from ..metrics.exact import EXACT
from ..metrics.response import frequency_response
from ..metrics.rms import rms
from ..metrics.validity import spectral_warnings, vehicle_spectral_warnings
from ..metrics.vehicle_exact import EXACT_DELAY
from ..metrics.vehicle_rms import COMFORT_OUTPUT, vehicle_rms
from ..models.quarter import CarSpec, QuarterCar
from ..models.vehicle import PRESET_NOTES, VehicleSpec, small_ev_body
from ..road.profiles import SINE_AMPLITUDE, Jump, Sine
from ..simulate.vehicle_run import simulate_vehicle
from ..review.decision import chosen_designs, decide
from ..review.robustness import Robustness, box_budget, robustness
from ..units import (
    BODY_PARAMETERS,
    PARAMETERS,
    SEAT_PARAMETERS,
    axle_parameter,
    describe,
)
from ..units import quantity as _quantity
from .decision_text import limits_of, summary_block
from ..review.design_space import design_space
from ..review.numbers import is_mount_parameter
from ..review.overlay import OVERLAY_POINTS, overlay_front
from .figures_svg import axis_label, design_space_figure, pairs_figure, pareto_figure, response_figure, trace_figure
from .files import atomic_write_text
from .results import Results, __version__, load_results

__all__ = ["ACTIVE_TOL", "build_context", "check_semi_active", "limit_fronts", "chosen_designs", "limit_unavailable", "METHODS", "quantity", "render", "vehicle_figure", "VEHICLE_ROADS", "vehicle_trace", "write_report"]

ACTIVE_TOL = 0.02  # a constraint is active when its value is within 2 % of its limit
FRF_OUTPUTS = ("body_accel", "contact_force", "suspension_travel", "motor_rattle")
FRF_POINTS = 300
VEHICLE_DT = 1e-3  # s
VEHICLE_OUTPUTS = ("cg_accel", "contact_force_fl", "motor_rattle_fl")
METHODS = {
    "h2": f"{EXACT}: closed-form H2 integral of the rational transfer function under white road "
    "velocity (ISO 8608, w = 2); agrees with a Lyapunov solution to ~1e-12 relative",
    "front": "the optimiser's front is a finite sample of the true Pareto set; every value on it is exact H2",
    "limit": "exact: the best linear full-state feedback force between motor and hub (LQ, Riccati) under the study's "
    "variance constraints and an RMS force budget (the largest RMS mount force on this front), for 41 weights; "
    "the same computation as `mounttune limits` (design/limits.py)",
    "semi_active": "approximate: the clipped skyhook/groundhook mount damper of design/semiactive.py simulated on seeded ISO "
    "random roads, each objective ± its 1σ batch-means error (control variate: a passive companion's exact H2), designs selected "
    "on other seeds than those reported; the same computation as `mounttune limits` (its JSON's semi_active block)",
    "limit_hv": "passive hypervolume / the limit's, same reference point; the limit's hypervolume bracketed by chords "
    "between computed points (reachable, used for the fraction) and tangent lines (a bound)",
    "limit_distance": "per design and objective: how many percent lower the limit gets that objective with the other no "
    "worse, [chord, tangent] values of the limit front between computed points",
    "hypervolume": "exact area dominated by the stored front and bounded by the reference point (2-D sweep)",
    "robust": "worst case over a dense grid of the tolerance box (corners and centre included), exact H2 at every sample; "
    "a lower bound of the worst case over the continuous box",
    "frf": "steady-state amplitude |H(j2πf)|·A, the transfer polynomials evaluated at each frequency (exact to rounding)",
    "vehicle": "exact discretisation of the linear 11/7-DOF vehicle for the piecewise-linear interpolant of the road "
    "sampled every 1 ms; peak and RMS exact for the sampled traces (a peak between samples may be missed)",
    "liftoff": "Φ(−F_static/σ) for a Gaussian dynamic tyre load of exact-H2 RMS σ: exact under the Gaussian model",
    "comfort": "ISO 2631-1 Annex C label of the exact-H2 Wk-weighted RMS body acceleration a_w",
    "vehicle_comfort": "ISO 2631-1 Annex C label of the seat's vibration total value a_v = √(a_wz² + 0.63²a_w,rx² + 0.40²a_w,ry²) "
    "(Wk on the seat's vertical, We on roll and pitch acceleration; exact: the weighting filters appended to the vehicle's state "
    "space; axes z, rx, ry of the standard's twelve, so a lower bound of its a_v)",
    "vehicle_h2": f"{EXACT_DELAY}: the whole vehicle's exact variance under white road velocity with the front–rear "
    "delay τ = wheelbase/speed (Gramian, cross-Gramian and e^(Aτ) in the eigenbasis; rounding error estimated per design)",
}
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


def _label(name: str, prefix: str = "") -> str:
    unit = quantity(name)[0]
    return f"{prefix}{name} ({unit})" if unit else f"{prefix}{name}"


def _num(v: Any) -> dict[str, Any]:
    """A table cell: shown to 5 significant digits; ``value`` is the full-precision repr (data-value)."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return {"text": "n/a" if v is None or math.isnan(v) else ("∞" if v > 0 else "−∞"), "value": "" if v is None else repr(float(v))}
    v = float(v)
    return {"text": f"{v:.5g}", "value": repr(v)}


def _value(v: Any) -> float:
    """A number read back from front.json, where a metric that does not apply (NaN) is stored as null."""
    return math.nan if v is None else float(v)


def _pct(v: float | None, ref: float | None) -> dict[str, Any]:
    """Change of ``v`` against ``ref`` in percent; n/a where either does not apply (None: a NaN
    that front.json stores as null, e.g. the motor rattle of the integral motor)."""
    if v is None or ref is None or not (math.isfinite(v) and math.isfinite(ref)) or ref == 0:
        return {"text": "n/a", "value": ""}
    p = 100.0 * (v - ref) / abs(ref)
    return {"text": f"{p:+.1f} %", "value": repr(p)}


# ----- the designs ------------------------------------------------------------------------------
def _vehicle(study: Study, motor: str, values: dict[str, Any]) -> VehicleSpec:
    """The small-EV vehicle whose four corners are the study car, with ``values`` (arrays) set."""
    car = study.car
    corner = CarSpec(
        m_wheel=float(car.m1), m_motor=float(car.m3), m_body=float(car.m2), k1=float(car.k1), c1=float(car.c1),
        k2=float(car.k2), c2=float(car.c2), k3=float(car.k3), c3=float(car.c3),
    )
    mapped = {("m_motor" if k == "m3" else k): v for k, v in values.items()}
    spec = VehicleSpec.from_corner(corner, small_ev_body(4.0 * corner.m_body), name=f"small-ev/{study.car_label}",
                                   source=PRESET_NOTES["small-ev"])
    return spec.with_(**mapped) if mapped else spec


def _road_holding(car: QuarterCar, study: Study) -> dict[str, Any]:
    """Comfort (a_w, label), lift-off probability and the linear model's validity warnings
    (:mod:`mounttune.metrics.validity`) at the study's roughest operating point."""
    point = max(study.road, key=lambda p: p.spectrum().white_velocity_psd)
    extra = [q for q in ("suspension_travel", "motor_rattle") if q in car.output_names()]
    r = rms(car, point.spectrum(), ["contact_force", "body_accel", WK_OUTPUT, *extra])
    aw = float(np.ravel(r.values[WK_OUTPUT])[0])
    p = float(np.ravel(r.road_holding()["lift_off_probability"])[0])
    warnings = spectral_warnings({q: r.values[q] for q in ("contact_force", *extra)}, r.static_load)
    return {"aw": aw, "comfort": comfort_reaction(aw), "lift_off": p, "point": f"ISO {point.road_class} at {point.speed:g} m/s",
            "validity": warnings}


def _axle_of(name: str) -> tuple[str, str]:
    """(corner field, a corner of its axle) of a vehicle design variable: k3_rear → (k3, rl)."""
    base, _, axle = name.rpartition("_")
    if axle in ("front", "rear"):
        return base, "fl" if axle == "front" else "rl"
    return name, "fl"


def _vehicle_road_holding(spec: VehicleSpec, motor: str, study: Study) -> dict[str, Any]:
    """Worst-wheel lift-off probability, the per-wheel validity warnings and, with a seat, the seat's
    ISO 2631-1 vibration total value a_v and its comfort label, of one vehicle at the study's
    roughest operating point (exact vehicle RMS)."""
    point = max(study.road, key=lambda p: p.spectrum().white_velocity_psd)
    names = [o.name for o in spec.outputs(motor)]
    outputs = [f"{q}_{c}" for q in ("contact_force", "suspension_travel", "motor_rattle") for c in ("fl", "fr", "rl", "rr") if f"{q}_{c}" in names]
    seat = spec.seat is not None
    with np.errstate(all="ignore"):
        r = vehicle_rms(spec, motor, point.spectrum(), outputs + ([COMFORT_OUTPUT] if seat else []), study.tracks)
    p = float(np.ravel(r.road_holding()["lift_off_probability"])[0])
    av = float(np.ravel(r.values[COMFORT_OUTPUT])[0]) if seat else None
    return {"aw": av, "comfort": comfort_reaction(av) if av is not None else "n/a (no seat: add seat to [car])", "lift_off": p,
            "point": f"ISO {point.road_class} at {point.speed:g} m/s", "validity": vehicle_spectral_warnings(r)}


def build_context(res: Results, semi_active: bool = False, semi_front: SemiActiveFront | None = None,
                  active_limit: LimitFront | str | None = None) -> dict[str, Any]:
    """Everything the template shows, as plain values (see the module docstring).

    Parameters
    ----------
    res : Results
        A results folder read back (:func:`~mounttune.report.results.load_results`).
    semi_active : bool
        Also simulate the semi-active front (a few seconds) and show it beside the active limit;
        the caller checks the study first (:func:`check_semi_active`). Without it the context is
        the same as before the option existed.
    semi_front : SemiActiveFront, optional
        With ``semi_active``: the semi-active front already computed for this study and front
        (:func:`~mounttune.design.semiactive.semi_active_front`, default settings), so
        ``mounttune pareto`` can find a failure before it writes anything and not simulate twice;
        None simulates it here.
    active_limit : LimitFront or str, optional
        The active-mount limit front already computed for this study and front
        (:func:`limit_fronts`), or why its computation failed (the report says so instead); None
        computes it here when the report has a limit section.

    Returns
    -------
    dict
        The template's values.
    """
    if semi_active:
        check_semi_active(res.study)
    study, data, front = res.study, res.data, res.front
    # the report's own box evaluations are of the nominal car: a robust study's problem would return
    # each box sample's worst over the scenarios (the robust section shows the dense check instead)
    problem = problem_for(replace(study, robust=None))
    vehicle = isinstance(problem, VehicleProblem)
    objectives, cons = study.objectives, study.constraints
    vnames = study.variable_names
    chosen = chosen_designs(data, front.F, objectives)
    baseline_data: dict[str, dict[str, Any]] = data.get("baselines", {})
    tol = dict(study.tolerance)
    robust: dict[str, Robustness] = {lab: robustness(problem, front.X[r], tol, box_budget(vehicle)) for lab, r in chosen.items()}

    # ---- designs table: chosen designs from front.json's rows, baselines from its baseline entries
    designs: list[dict[str, Any]] = []
    for lab, r in chosen.items():
        rec = data["front"][r]
        designs.append({"label": lab, "kind": "chosen", "row": r, "vars": {v: rec[v] for v in vnames},
                        "F": {o: rec[o] for o in objectives}, "C": dict(rec["constraints"]), "motor": study.car.motor})
        if not vehicle:
            designs[-1]["car"] = study.car.with_(**{v: float(rec[v]) for v in vnames})
    bcars = baseline_cars(study) if not vehicle else {}
    bvehicles = baseline_vehicles(study) if vehicle else {}
    for name, b in baseline_data.items():
        if vehicle:
            spec, motor = bvehicles[name]
            vals = {v: (float(np.ravel(spec.corner_value(*_axle_of(v)))[0]) if motor == "suspended" or not v.startswith(("k3", "c3")) else None)
                    for v in vnames}
            extra: dict[str, Any] = {"spec": spec, "motor": motor}
        else:
            car = bcars[name]
            vals = {v: (float(car.value_of(v)) if car.motor == "suspended" or v not in ("k3", "c3", "m3", "b3") else None) for v in vnames}
            extra = {"car": car, "motor": car.motor}
        designs.append({"label": name, "kind": "baseline", "row": None, "vars": vals, "F": {o: _value(b[o]) for o in objectives},
                        "C": {k: _value(v) for k, v in b.get("constraints", {}).items()}, **extra})
    for d in designs:
        if vehicle:
            if d["kind"] == "chosen":
                d["spec"] = problem.car_for(np.array([[float(d["vars"][v]) for v in vnames]]))
            d.update(_vehicle_road_holding(d["spec"], d["motor"], study))
        else:
            d.update(_road_holding(d["car"], study))
        d["active"] = [
            c.name for c in cons
            if d["C"].get(c.name) is not None and math.isfinite(d["C"][c.name]) and d["C"][c.name] >= (1 - ACTIVE_TOL) * c.limit
        ]
    rows = []
    for d in designs:
        rows.append({
            "label": d["label"], "kind": d["kind"], "motor": d["motor"],
            "vars": [_num(d["vars"][v]) for v in vnames],
            "F": [_num(d["F"][o]) for o in objectives],
            "C": [_num(d["C"].get(c.name)) for c in cons],
            "aw": _num(d["aw"]), "comfort": d["comfort"], "lift_off": _num(d["lift_off"]),
            "active": ", ".join(d["active"]) or "none",
            "linear": "warning: " + ", ".join(w.rule for w in d["validity"]) if d["validity"] else "ok",
            "linear_why": " ".join(w.message for w in d["validity"]),
        })
    changes = []
    for d in designs:
        if d["kind"] != "chosen":
            continue
        for b in designs:
            if b["kind"] != "baseline":
                continue
            changes.append({
                "design": d["label"], "baseline": b["label"],
                "F": [_pct(d["F"][o], b["F"][o]) for o in objectives],
                "C": [_pct(d["C"].get(c.name) or math.nan, b["C"].get(c.name) if b["C"].get(c.name) is not None else math.nan) for c in cons],
            })

    # ---- robustness table
    robust_rows = []
    for lab, rb in robust.items():
        rec = data["front"][chosen[lab]]
        worst_vs = {}
        for name, b in baseline_data.items():
            worst_vs[name] = [_pct(float(rb.F_worst[j]), b[o]) for j, o in enumerate(objectives)]
        Cw = rb.C_worst
        robust_rows.append({
            "label": lab,
            "F": [{"nominal": _num(rec[o]), "best": _num(rb.F_best[j]), "worst": _num(rb.F_worst[j])} for j, o in enumerate(objectives)],
            "C": [{"worst": _num(Cw[k]), "holds": bool(math.isnan(Cw[k]) or Cw[k] <= c.limit)}
                  for k, c in enumerate(cons)],
            "worst_vs": worst_vs,
            "samples": rb.samples, "points": rb.points,
        })

    # ---- the limit front (exact, two objectives)
    limit = _limit(study, front, data.get("reference_point"), chosen, semi_active, semi_front, active_limit)
    semi = limit.get("semi") if limit else None

    # ---- figures
    labels = {o: axis_label(o, "" if o in DERIVED else "RMS") for o in objectives}
    figures = []
    fig_data: dict[str, Any] = {}
    if front.F.shape[1] >= 2 and len(front):
        bands = {lab: (rb.F.min(axis=0).tolist(), rb.F.max(axis=0).tolist()) for lab, rb in robust.items()}
        # a co-design study (mount and other variables free): the mount-only front it claims to dominate, overlaid
        mount_only = overlay_front(study) if not vehicle and 0 < sum(map(is_mount_parameter, vnames)) < len(vnames) else None
        svg, fd = pareto_figure(front, labels, {k: [_value(b[o]) for o in objectives] for k, b in baseline_data.items()}, chosen, bands,
                                data.get("reference_point"), limit["F"] if limit and not limit["reason"] else None,
                                semi_active=(semi["F"], semi["F_error"], semi["tag"]) if semi else None,
                                overlay=(f"front with only {', '.join(mount_only.variables)} free", mount_only.F.tolist()) if mount_only else None)
        shown = fd["candidates"]
        figures.append({"id": "fig-pareto", "title": "Pareto front", "svg": svg,
                        "method": METHODS["front"] + (f"; active limit: {METHODS['limit']}" if limit and not limit["reason"] else "")
                        + (f"; semi-active front: {METHODS['semi_active']}" if semi else ""),
                        "caption": "Left: the front (black) of the first two objectives, zoomed on it, with the chosen designs (stars) "
                        "and the baselines named beside them (a baseline outside the zoomed axes is marked at the edge, \"off scale\"), "
                        "and, as shaded rectangles, the range of the chosen designs' objectives over the tolerance box. "
                        "× marks the hypervolume reference point. Right: the full range for context, with the "
                        f"{shown['dominated']['shown']} dominated (grey) and {shown['infeasible']['shown']} infeasible (red) candidates "
                        "drawn (of " f"{shown['dominated']['total']} and {shown['infeasible']['total']}) and the zoomed region framed."
                        + (" The blue line is the active limit: no passive or semi-active mount can lie below it." if limit and not limit["reason"] else "")
                        + (" Magenta circles with ±1σ error bars: the semi-active front (simulated; a point without bars is a "
                           "passive mount, exact; the legend says when bars are smaller than the markers)." if semi else "")
                        + (f" Grey dashes: the front of the same study with only {' and '.join(mount_only.variables)} free and the "
                           f"other variables at the study car's values (grid of {OVERLAY_POINTS} values per variable, exact H2)."
                           if mount_only else "")})
        fig_data["fig-pareto"] = fd
        # the design-space map: the two variables of the study (the two most influential at the knee otherwise)
        if len(study.variables) >= 2:
            space = design_space(problem, n=16 if vehicle else 60, at=front.X[next(iter(chosen.values()))])
            svg, fd = design_space_figure(space, front, chosen, tol, labels, {c.name: c.description for c in cons},
                                          {d["label"]: d["vars"] for d in designs if d["kind"] == "baseline"})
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
    vehicle_rows: list[dict[str, Any]] = []
    if isinstance(problem, QuarterCarProblem):
        figures_frf, frf_data = _frf(study, designs, robust, problem)
        if figures_frf:
            figures.append(figures_frf)
            fig_data["fig-frf"] = frf_data
        vehicle_figs, vehicle_rows, vdata = _vehicle_runs(study, designs, robust)
        figures += vehicle_figs
        fig_data.update(vdata)

    prov = data.get("provenance", {})
    car = study.car
    if vehicle:
        car_rows = [{"name": k, "value": _num(v), "unit": quantity(k)[0], "description": quantity(k)[1], "variable": False}
                    for k, v in study.fixed_params.items()]
    else:
        car_rows = [{"name": k, "value": _num(float(car.value_of(k))), "unit": quantity(k)[0], "description": quantity(k)[1],
                     "variable": k in vnames} for k in car.parameter_names()]
    # ---- the decision (decision.json; computed here only for a folder written without one)
    decision = res.decision if res.decision is not None else decide(study, problem_for(study), front, data).as_dict()
    return {
        "summary": summary_block(decision, limits_of(data)),
        "version": __version__,
        "format": data.get("format"),
        "study": study,
        "study_sha256": data.get("study_sha256"),
        "study_text": res.study_text,
        "car": car_rows,
        "vehicle_absent": (VEHICLE_ABSENT + ("" if study.vehicle is not None and study.vehicle.seat is not None else VEHICLE_NO_SEAT)) if vehicle else "",
        # the comfort column: the quarter car's a_w, the vehicle seat's a_v
        "comfort_quantity": "a_v at the seat" if vehicle else "a_w",
        "road": [{"class": p.road_class, "speed": _num(p.speed), "weight": _num(p.weight),
                  "gd_n0": _num(p.spectrum().gd_n0), "psd": _num(p.spectrum().white_velocity_psd)} for p in study.road],
        "objectives": [{"name": o, "unit": quantity(o)[0], "description": quantity(o)[1]} for o in objectives],
        "constraints": [{"name": c.name, "metric": c.metric, "sigma": _num(c.sigma), "max": _num(c.limit), "unit": quantity(c.metric)[0],
                         "description": c.description} for c in cons],
        "variables": [{"name": v.name, "low": _num(v.low), "high": _num(v.high), "scale": v.scale, "unit": quantity(v.name)[0],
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
        "variable_names": list(vnames),
        "designs": rows,
        "changes": changes,
        "baseline_names": list(baseline_data),
        "robust": robust_rows,
        "tolerance": tol,
        "active_tol": ACTIVE_TOL,
        "figures": figures,
        "figure_data": fig_data,
        "vehicle_rows": vehicle_rows,
        "vehicle_speed": study.road[0].speed,
        "methods": METHODS | ({"h2": METHODS["vehicle_h2"], "comfort": METHODS["vehicle_comfort"]} if vehicle else {}),
        "rough_point": designs[0]["point"] if designs else "",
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
            "label": label, "vars": [_num(design[v]) for v in vnames],
            "worst": [_num(worst_F[o]) if worst_F else _num(None) for o in objectives],
            "nominal": [_num(nominal_F[o]) for o in objectives],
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


LIMIT_VARIABLES = {"k3", "c3"}


def limit_unavailable(study: Study) -> str | None:
    """Why the report has no limit comparison for ``study`` (None: it has one when the front is feasible).

    Parameters
    ----------
    study : Study
        The study of the results folder.

    Returns
    -------
    str or None
        The reason in words (a vehicle study, not two objectives, not a suspended motor with k3
        and/or c3 as the only variables, no motor_rattle constraint), or None.
    """
    if study.vehicle is not None:
        return "not computed for a vehicle study (the LQ/LMI limits are of the quarter car)"
    if study.robust is not None or study.events:
        return ("not computed for a robust study or one with transient events (the LQ limit is of the nominal car under "
                "the white road; the front here is the worst over scenarios, or bounded in an event)")
    if len(study.objectives) != 2:
        return "computed for two objectives only (run `mounttune limits` for the limit points of more)"
    if study.car.motor != "suspended" or not set(study.variable_names) <= LIMIT_VARIABLES:
        return "computed for a suspended motor with k3 and/or c3 as the only variables"
    if not any(c.metric == "motor_rattle" for c in study.constraints):
        return "needs a motor_rattle (rattle-space) constraint to bound the motor's travel"
    return None


def check_semi_active(study: Study) -> None:
    """Refuse ``--semi-active`` for a study whose report has no limit comparison (one line, before any work).

    Parameters
    ----------
    study : Study
        The study given to ``mounttune pareto`` or copied into the results folder.

    Returns
    -------
    None

    Raises
    ------
    InputError
        When :func:`limit_unavailable` gives a reason: the semi-active front is drawn beside the
        active limit of a two-objective quarter-car k3/c3 study and measured against it.
    """
    why = limit_unavailable(study)
    if why is not None:
        raise InputError(
            "--semi-active", study.name,
            f"be used with a two-objective quarter-car study of a suspended motor with k3/c3 variables and a motor_rattle "
            f"constraint (the semi-active front is drawn beside the active limit; limit: {why})",
        )


def limit_fronts(study: Study, front: Any, semi_active: bool = False) -> tuple[LimitFront | str | None, SemiActiveFront | None]:
    """The report's limit front and, with ``semi_active``, its semi-active front, computed from the
    in-memory front so that ``mounttune pareto`` finds their failures before it writes anything.

    Parameters
    ----------
    study : Study
        The study (checked with :func:`check_semi_active` when ``semi_active``).
    front : Front
        The optimiser's front, the one the results folder will hold.
    semi_active : bool
        Also the semi-active front (a few seconds).

    Returns
    -------
    tuple
        ``(limit, semi)``: what :func:`build_context` takes as ``active_limit`` and ``semi_front``;
        ``(None, None)`` when the report has no limit section (:func:`limit_unavailable`, or an
        empty front); ``limit`` is a string — why the report shows no limit front — when its
        computation failed without ``semi_active`` (the limit is an addition to the report: the
        results and the report are still written, the report says why the limit is missing, and
        one warning line goes to stderr).

    Raises
    ------
    MounttuneError
        As :func:`~mounttune.design.semiactive.semi_active_front` (no feasible semi-active design;
        computed first, the failure ``--semi-active`` adds) and, with ``semi_active`` (whose summary
        is measured against the limit), :func:`~mounttune.design.limits.limit_front` (e.g. a dual
        solve that does not converge).
    """
    if limit_unavailable(study) is not None or not len(front):
        return None, None
    semi = semi_active_front(study, front, SemiActiveSettings()) if semi_active else None
    limit = _report_limit(study, front, semi_active)
    if isinstance(limit, str):
        print(f"mounttune: warning: the report shows no active limit front: {limit}", file=sys.stderr)
    return limit, semi


def _report_limit(study: Study, front: Any, semi_active: bool) -> LimitFront | str:
    """The report's active limit front of ``front``, or why it is not shown when its computation
    fails (without ``semi_active``: the limit is an addition to the report; with it, the error)."""
    try:
        return limit_front(study, ("mount",), passive=front, weights=41)
    except MounttuneError as exc:
        if semi_active:
            raise
        return f"its computation failed ({exc})"


def _limit(study: Study, front: Any, reference: Any, chosen: dict[str, int], semi_active: bool = False,
           semi: SemiActiveFront | None = None, lim: LimitFront | str | None = None) -> dict[str, Any] | None:
    """The active-mount limit front and the comparison with ``front`` for the report, or a reason
    why not (``{"reason": …}``): only for two objectives (the comparison's brackets are 2-D) and
    for the studies ``mounttune limits`` accepts. About 1 s (41 Riccati-based solves). With
    ``semi_active`` also the semi-active front (``"semi"``, :func:`_semi`; a few seconds, or ``semi``
    when given); ``lim``: the limit front when already computed (:func:`limit_fronts`)."""
    why = limit_unavailable(study)
    if why is None and (not len(front) or reference is None):
        why = "needs a feasible front and a reference point"
    if why:
        return {"reason": why}
    if lim is None:
        lim = _report_limit(study, front, semi_active)
    if isinstance(lim, str):  # its computation failed
        return {"reason": lim}
    ref = np.asarray(reference, dtype=float)
    cmp = compare_with_limit(lim, front.F, ref)
    lo, hi = cmp.fraction_bracket
    dist = []
    for lab, r in chosen.items():
        assert cmp.distance_pct_low is not None and cmp.distance_pct_high is not None
        dist.append({"label": lab, "cells": [{"low": _num(float(cmp.distance_pct_low[r, j])), "high": _num(float(cmp.distance_pct_high[r, j]))}
                                             for j in range(len(study.objectives))]})
    out = {
        "reason": None,
        "F": lim.F.tolist(),
        "budget": _num(lim.budgets["mount"]),
        "fraction": _num(cmp.fraction),
        "fraction_low": _num(lo),
        "limit_hv": _num(cmp.limit_hv_reachable),
        "limit_hv_bound": _num(cmp.limit_hv_bound),
        "distances": dist,
        "not_applied": lim.not_applied,
    }
    if semi_active:
        out["semi"] = _semi(study, front, lim, ref, cmp.limit_hv_reachable, semi)
    return out


def _semi(study: Study, front: Any, lim: Any, ref: np.ndarray, limit_hv: float, semi: SemiActiveFront | None = None) -> dict[str, Any]:
    """The semi-active front for the report: the same computation and summary as ``mounttune
    limits`` (:func:`~mounttune.design.semiactive.semi_active_front` with the default settings on
    this front, :func:`~mounttune.design.semiactive.semi_active_summary`); ``semi``: that front
    already computed."""
    if semi is None:
        semi = semi_active_front(study, front, SemiActiveSettings())
    block = semi_active_summary(semi, lim, ref, limit_hv)
    objs = list(study.objectives)
    points = []
    for rec in block["front"]:
        points.append({
            "vars": [_num(rec[k]) for k in ("k3", "c_sky", "c_gnd")],
            "F": [{"value": _num(rec[o]), "error": {"text": f"{rec[f'{o}_error']:.2g}", "value": repr(float(rec[f"{o}_error"]))},
                   "exact": rec[f"{o}_error"] <= 1e-9 * rec[o]} for o in objs],
            "force": _num(rec["mount_force_rms"]),
        })
    return {
        "F": semi.F.tolist(),
        "F_error": semi.F_error.tolist(),
        "tag": semi.settings.short(),
        "method": block["method"],
        "law": block["law"],
        "hypervolume": _num(block["hypervolume"]),
        "fraction": _num(block["hypervolume_fraction_of_active"]),
        "below_limit": block["points_below_active_limit_at_3sigma"],
        "budget_exceeded": block["active_budget_exceeded"],
        "designs_simulated": block["simulation"]["designs_simulated"],
        "points": points,
    }


def _frf(study: Study, designs: list[dict[str, Any]], robust: dict[str, Robustness], problem: QuarterCarProblem) -> tuple[dict[str, Any] | None, dict[str, Any]]:
    freqs = np.geomspace(0.5, 30.0, FRF_POINTS)
    curves = []
    outputs = [o for o in FRF_OUTPUTS if any(o in d["car"].output_names() for d in designs)]
    if not designs:
        return None, {}
    for d in designs:
        car = d["car"]
        outs = [o for o in outputs if o in car.output_names()]
        fr = frequency_response(car, freqs, outputs=outs)
        curve: dict[str, Any] = {"label": d["label"], "kind": d["kind"], "amplitude": {o: np.ravel(fr.amplitude[o]) for o in outs}}
        if d["kind"] == "chosen" and d["label"] in robust:
            rb = robust[d["label"]]
            box = problem.car_for(rb.X[rb.coarse])
            fb = frequency_response(box, freqs, outputs=outs)
            curve["band"] = {o: (fb.amplitude[o].min(axis=0), fb.amplitude[o].max(axis=0)) for o in outs}
        curves.append(curve)
    labels = {o: axis_label(o, "Amplitude of") for o in outputs}
    svg, data = response_figure(freqs, outputs, labels, curves)
    fig = {"id": "fig-frf", "title": "Frequency responses", "svg": svg, "method": METHODS["frf"],
           "caption": f"Steady-state amplitudes on a sine road of {SINE_AMPLITUDE * 1e3:g} mm amplitude (the seed's §III "
           "input), chosen designs (solid; shaded: envelope over the tolerance box's corners, mid-edges and centre) "
           "against the baselines (dashed)."}
    return fig, data


VEHICLE_ROADS = (("fig-jump", Jump(), (5.5, 8.5)), ("fig-sine10", Sine(10.0), (4.0, 5.0)), ("fig-sine15", Sine(15.0), (4.0, 5.0)))


def vehicle_trace(label: str, kind: str, result: Any, rows: slice) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """One design's plotted traces and table cells from a batched vehicle run.

    ``rows`` are the design's rows of the batch: the first is the design itself (its trace, peak and
    RMS), all of them (a tolerance box's corners and centre) give the shaded band when there are
    several.
    """
    tr: dict[str, Any] = {"label": label, "kind": kind, "trace": {}}
    band = {}
    for out in VEHICLE_OUTPUTS:
        if out not in result.names:
            continue
        y = result.trace(out)
        y = y.reshape(-1, y.shape[-1])
        tr["trace"][out] = y[rows.start]
        if rows.stop - rows.start > 1:
            band[out] = (y[rows].min(axis=0), y[rows].max(axis=0))
    if band:
        tr["band"] = band
    pk = result.peak.reshape(-1, len(result.names))[rows.start]
    rm = result.rms.reshape(-1, len(result.names))[rows.start]
    cells = [{"peak": _num(pk[result.index(o)]), "rms": _num(rm[result.index(o)])} if o in result.names
             else {"peak": _num(None), "rms": _num(None)} for o in VEHICLE_OUTPUTS]
    return tr, cells


def vehicle_figure(
    fid: str, road: Any, speed: float, window: tuple[float, float], first: Any, traces: list[dict[str, Any]],
    labels: dict[str, str], subject: str, solid: str,
) -> tuple[dict[str, Any], Any]:
    """The figure entry of one road's vehicle traces (and its plotted data): ``subject`` says what
    sits at every corner, ``solid`` which designs are drawn solid."""
    title = f"{road.description} at {speed:g} m/s"
    svg, fd = trace_figure(fid, title, first.t, window, VEHICLE_OUTPUTS, labels, traces, first.road)
    fig = {"id": fid, "title": "Whole vehicle: " + road.description.split(":")[0].split(",")[0], "svg": svg,
           "method": METHODS["vehicle"],
           "caption": f"Small-EV vehicle ({PRESET_NOTES['small-ev'].split(';')[0]}) with {subject} at every corner, "
           f"{title}; shown {window[0]:g}–{window[1]:g} s. {solid} designs solid (shaded: envelope over the tolerance "
           "box's corners and centre), baselines dashed."}
    return fig, fd


def _vehicle_runs(study: Study, designs: list[dict[str, Any]], robust: dict[str, Robustness]) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, Any]]:
    if study.car.motor != "suspended" or not designs:
        return [], [], {}
    if study.car.mount is not None and study.car.mount.layout != "kelvin-voigt":
        # the vehicle model builds Kelvin–Voigt k3/c3 mounts only: another layout's designs would be
        # simulated with a different mount, so the section is left out
        return [], [], {}
    speed = study.road[0].speed
    vnames = study.variable_names
    # suspended designs in one batch: each chosen design's box corners and centre, then listed baselines
    batch: list[np.ndarray] = []
    slots: list[tuple[dict[str, Any], slice]] = []
    for d in designs:
        if d["car"].motor != "suspended":
            continue
        if d["kind"] == "chosen" and d["label"] in robust:
            rb = robust[d["label"]]
            X = rb.X[np.concatenate([[0], rb.corners])]
        else:
            X = np.array([[float(d["car"].value_of(v)) for v in vnames]])
        slots.append((d, slice(sum(len(b) for b in batch), sum(len(b) for b in batch) + len(X))))
        batch.append(X)
    Xs = np.vstack(batch)
    figs, rows, fdata = [], [], {}
    for fid, road, window in VEHICLE_ROADS:
        runs: list[tuple[dict[str, Any], Any, slice]] = []
        spec = _vehicle(study, "suspended", {v: Xs[:, j] for j, v in enumerate(vnames)})
        sus = simulate_vehicle(spec, "suspended", road, speed, dt=VEHICLE_DT)
        for d, sl in slots:
            runs.append((d, sus.result, sl))
        for d in designs:
            if d["car"].motor in ("integral", "detached"):
                r = simulate_vehicle(_vehicle(study, d["car"].motor, {}), d["car"].motor, road, speed, dt=VEHICLE_DT)
                runs.append((d, r.result, slice(0, 1)))
        order = {d["label"]: k for k, d in enumerate(designs)}
        runs.sort(key=lambda x: order[x[0]["label"]])
        traces = []
        for d, result, sl in runs:
            tr, cells = vehicle_trace(d["label"], d["kind"], result, sl)
            traces.append(tr)
            rows.append({"road": road.description, "design": d["label"], "cells": cells})
        labels = {o: axis_label(o, "") for o in VEHICLE_OUTPUTS}
        fig, fd = vehicle_figure(fid, road, speed, window, runs[0][1], traces, labels, "the study car", "Chosen")
        figs.append(fig)
        fdata[fid] = fd
    return figs, rows, fdata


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
