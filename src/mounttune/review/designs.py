"""The designs a study's report compares: the chosen front designs and the baselines, each with its
objectives and constraints (from ``front.json``), its ride comfort, tyre lift-off probability and the
linear model's validity warnings at the study's roughest operating point, and the constraints it
holds active.

Every value is exact H2 (quarter car: :mod:`mounttune.metrics.rms`; vehicle:
:mod:`mounttune.metrics.vehicle_rms`); lift-off is Φ(−F_static/σ) under the Gaussian model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..design.baselines import baseline_cars
from ..design.study import Study
from ..design.vehicle_problem import VehicleProblem, baseline_vehicles
from ..metrics.comfort import WK_OUTPUT, comfort_reaction
from ..metrics.rms import rms
from ..metrics.validity import spectral_warnings, vehicle_spectral_warnings
from ..metrics.vehicle_rms import COMFORT_OUTPUT, vehicle_rms
from ..models.quarter import CarSpec, QuarterCar
from ..models.vehicle import PRESET_NOTES, VehicleSpec, small_ev_body

__all__ = ["ACTIVE_TOL", "ReviewedDesign", "axle_of", "comfort_objective", "json_value", "reviewed_designs", "small_ev"]

ACTIVE_TOL = 0.02  # a constraint is active when its value is within 2 % of its limit


@dataclass
class ReviewedDesign:
    """One design of the report (SI units).

    Attributes
    ----------
    label, kind : str
        Its name; ``"chosen"`` (a front design) or ``"baseline"``.
    row : int or None
        Its row of the front (None for a baseline).
    vars : dict
        The study's variables (None where the design has no such parameter, e.g. k3 of the integral motor).
    F, C : dict
        Objectives and constraint values (NaN where a metric does not apply).
    motor : str
    car : QuarterCar or None
        The quarter car (quarter-car studies).
    spec : VehicleSpec or None
        The vehicle (vehicle studies).
    comfort_value : float or None
        a_w (m/s², quarter car) or the seat's a_v (vehicle with a seat), else None.
    comfort : str
        Its ISO 2631-1 Annex C label.
    lift_off : float
        Tyre lift-off probability (worst wheel for a vehicle).
    point : str
        The operating point of these three ("ISO C at 20 m/s").
    validity : list
        The linear model's warnings (:mod:`mounttune.metrics.validity`).
    active : list of str
        Constraints within :data:`ACTIVE_TOL` of their limit.
    """

    label: str
    kind: str
    row: int | None
    vars: dict[str, float | None]
    F: dict[str, float]
    C: dict[str, float]
    motor: str
    car: QuarterCar | None = None
    spec: VehicleSpec | None = None
    comfort_value: float | None = None
    comfort: str = ""
    lift_off: float = math.nan
    point: str = ""
    validity: list[Any] = field(default_factory=list)
    active: list[str] = field(default_factory=list)


def json_value(v: Any) -> float:
    """A number read back from front.json, where a metric that does not apply (NaN) is stored as null."""
    return math.nan if v is None else float(v)


def small_ev(study: Study, values: Mapping[str, Any]) -> VehicleSpec:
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


def _roughest(study: Study) -> Any:
    return max(study.road, key=lambda p: p.spectrum().white_velocity_psd)


def road_holding(car: QuarterCar, study: Study) -> dict[str, Any]:
    """Comfort (a_w, label), lift-off probability and the validity warnings of a quarter car at the
    study's roughest operating point."""
    point = _roughest(study)
    extra = [q for q in ("suspension_travel", "motor_rattle") if q in car.output_names()]
    r = rms(car, point.spectrum(), ["contact_force", "body_accel", WK_OUTPUT, *extra])
    aw = float(np.ravel(r.values[WK_OUTPUT])[0])
    p = float(np.ravel(r.road_holding()["lift_off_probability"])[0])
    warnings = spectral_warnings({q: r.values[q] for q in ("contact_force", *extra)}, r.static_load)
    return {"comfort_value": aw, "comfort": comfort_reaction(aw), "lift_off": p,
            "point": f"ISO {point.road_class} at {point.speed:g} m/s", "validity": warnings}


def comfort_objective(study: Study) -> str | None:
    """The objective whose values are the designs' comfort value (a_w of the quarter car, the seat's
    a_v of a vehicle), or None: where a study has one operating point and optimises that quantity,
    a report's comfort column would repeat the objective's column (the roughest point is the only one)."""
    quantity = COMFORT_OUTPUT if study.vehicle is not None else WK_OUTPUT
    return quantity if len(study.road) == 1 and quantity in study.objectives else None


def vehicle_road_holding(spec: VehicleSpec, motor: str, study: Study) -> dict[str, Any]:
    """Worst-wheel lift-off probability, the per-wheel validity warnings and, with a seat, the seat's
    ISO 2631-1 vibration total value a_v and its label, at the study's roughest operating point."""
    point = _roughest(study)
    names = [o.name for o in spec.outputs(motor)]
    outputs = [f"{q}_{c}" for q in ("contact_force", "suspension_travel", "motor_rattle") for c in ("fl", "fr", "rl", "rr")
               if f"{q}_{c}" in names]
    seat = spec.seat is not None
    with np.errstate(all="ignore"):
        r = vehicle_rms(spec, motor, point.spectrum(), outputs + ([COMFORT_OUTPUT] if seat else []), study.tracks)
    p = float(np.ravel(r.road_holding()["lift_off_probability"])[0])
    av = float(np.ravel(r.values[COMFORT_OUTPUT])[0]) if seat else None
    return {"comfort_value": av, "comfort": comfort_reaction(av) if av is not None else "n/a (no seat: add seat to [car])",
            "lift_off": p, "point": f"ISO {point.road_class} at {point.speed:g} m/s", "validity": vehicle_spectral_warnings(r)}


def axle_of(name: str) -> tuple[str, str]:
    """(corner field, a corner of its axle) of a vehicle design variable: k3_rear → (k3, rl)."""
    base, _, axle = name.rpartition("_")
    if axle in ("front", "rear"):
        return base, "fl" if axle == "front" else "rl"
    return name, "fl"


def reviewed_designs(study: Study, problem: Any, data: Mapping[str, Any], chosen: Mapping[str, int]) -> list[ReviewedDesign]:
    """The chosen designs (from ``front.json``'s rows) then the baselines (its baseline entries).

    Parameters
    ----------
    study : Study
    problem : QuarterCarProblem or VehicleProblem
        The nominal problem of the study (its ``car_for`` builds a vehicle design's spec).
    data : mapping
        ``front.json`` as read back.
    chosen : mapping
        Label → front row (:func:`mounttune.review.decision.chosen_designs`).

    Returns
    -------
    list of ReviewedDesign
    """
    vehicle = isinstance(problem, VehicleProblem)
    objectives, cons, vnames = study.objectives, study.constraints, study.variable_names
    designs: list[ReviewedDesign] = []
    for lab, r in chosen.items():
        rec = data["front"][r]
        d = ReviewedDesign(lab, "chosen", r, {v: rec[v] for v in vnames}, {o: rec[o] for o in objectives},
                           dict(rec["constraints"]), study.car.motor)
        if vehicle:
            d.spec = problem.car_for(np.array([[float(rec[v]) for v in vnames]]))
        else:
            d.car = study.car.with_(**{v: float(rec[v]) for v in vnames})
        designs.append(d)
    baseline_data: Mapping[str, Any] = data.get("baselines", {})
    bcars = baseline_cars(study) if not vehicle else {}
    bvehicles = baseline_vehicles(study) if vehicle else {}
    for name, b in baseline_data.items():
        F = {o: json_value(b[o]) for o in objectives}
        C = {k: json_value(v) for k, v in b.get("constraints", {}).items()}
        if vehicle:
            spec, motor = bvehicles[name]
            vals: dict[str, float | None] = {
                v: (float(np.ravel(spec.corner_value(*axle_of(v)))[0]) if motor == "suspended" or not v.startswith(("k3", "c3")) else None)
                for v in vnames}
            designs.append(ReviewedDesign(name, "baseline", None, vals, F, C, motor, spec=spec))
        else:
            car = bcars[name]
            vals = {v: (float(car.value_of(v)) if car.motor == "suspended" or v not in ("k3", "c3", "m3", "b3") else None) for v in vnames}
            designs.append(ReviewedDesign(name, "baseline", None, vals, F, C, car.motor, car=car))
    for d in designs:
        found = vehicle_road_holding(d.spec, d.motor, study) if d.spec is not None else road_holding(d.car, study)  # type: ignore[arg-type]
        d.comfort_value, d.comfort, d.lift_off = found["comfort_value"], found["comfort"], found["lift_off"]
        d.point, d.validity = found["point"], found["validity"]
        d.active = [c.name for c in cons
                    if d.C.get(c.name) is not None and math.isfinite(d.C[c.name]) and d.C[c.name] >= (1 - ACTIVE_TOL) * c.limit]
    return designs
