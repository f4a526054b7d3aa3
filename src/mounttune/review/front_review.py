"""A run's front reviewed: reference point, hypervolume, knee, each baseline against the front,
the linear model's validity of the chosen designs, the candidates' counts — the content of
``front.json`` (:func:`build_report`; written by :mod:`mounttune.report.pareto`).

Every value is exact (H2 metrics of the front and the baselines; the hypervolume is the exact
area of the stored front).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..design.baselines import baseline_cars
from ..design.study import Study
from ..design.vehicle_problem import VehicleProblem, baseline_vehicles
from ..metrics.rms import rms
from ..metrics.validity import LIFT_OFF_LIMIT, spectral_warnings, vehicle_spectral_warnings
from ..metrics.vehicle_rms import vehicle_rms
from ..optimizers.front import Front, violation
from ..optimizers.pareto import compare_baseline, default_reference_point, hypervolume, knee_point

__all__ = ["LIFT_OFF_LIMIT", "build_report", "design_validity"]


def design_validity(study: Study, front: Front, knee: int) -> dict[str, list[dict[str, Any]]]:
    """The linear model's validity warnings (:mod:`mounttune.metrics.validity`) of the chosen designs:
    ``"knee"`` (when the front is not empty) and every baseline by name.

    Checked on the study's roughest operating point (largest white-velocity PSD): every RMS grows with
    it, so a design that passes there passes at every point.
    """
    spectrum = max((p.spectrum() for p in study.road), key=lambda s: s.white_velocity_psd)
    if study.vehicle is not None:
        return _vehicle_validity(study, front, knee, spectrum)
    cars = dict(baseline_cars(study))
    if not front.empty:
        cars = {"knee": study.car.with_(**{v: float(front.X[knee, j]) for j, v in enumerate(front.variables)})} | cars
    out: dict[str, list[dict[str, Any]]] = {}
    for name, car in cars.items():
        outputs = [q for q in ("contact_force", "suspension_travel", "motor_rattle") if q in car.output_names()]
        with np.errstate(all="ignore"):
            res = rms(car, spectrum, outputs)
        out[name] = [w.as_dict() for w in spectral_warnings(res.values, res.static_load)]
    return out


def _vehicle_validity(study: Study, front: Front, knee: int, spectrum: Any) -> dict[str, list[dict[str, Any]]]:
    """:func:`design_validity` of a vehicle study: the rules per wheel of the exact vehicle RMS
    (every operating point has the roughest point's speed or a lower level at its own speed; the
    roughest point is checked, as for the quarter car)."""
    vehicles = dict(baseline_vehicles(study))
    if not front.empty:
        vehicles = {"knee": (VehicleProblem(study).vehicle_for(front.X[knee : knee + 1]), study.car.motor)} | vehicles
    out: dict[str, list[dict[str, Any]]] = {}
    for name, (spec, motor) in vehicles.items():
        names = [o.name for o in spec.outputs(motor)]
        outputs = [f"{q}_{c}" for q in ("contact_force", "suspension_travel", "motor_rattle") for c in ("fl", "fr", "rl", "rr") if f"{q}_{c}" in names]
        with np.errstate(all="ignore"):
            res = vehicle_rms(spec, motor, spectrum, outputs, study.tracks)
        out[name] = [w.as_dict() for w in vehicle_spectral_warnings(res)]
    return out


def build_report(study: Study, front: Front, baselines: dict[str, tuple[np.ndarray, np.ndarray]],
                 robust: dict[str, Any] | None = None) -> dict[str, Any]:
    """The JSON report of a run (see ``docs/optimisation.md`` for the fields).

    ``robust`` (a robust study: :func:`~mounttune.design.robust.robust_review`) adds each front
    design's dense check and nominal values to its record and the block ``robust`` (the pick, the
    nominal knee, the price of robustness) to the report."""
    objectives = list(front.objectives)
    report: dict[str, Any] = {
        "study": study.name,
        "description": study.description,
        "objectives": objectives,
        "feasible": not front.empty,
        "front": front.records(),
    }
    knee = knee_point(front.F) if not front.empty else -1
    if not front.empty:
        if isinstance(study.reference_point, str):  # a baseline: the region of designs that beat it
            ref = np.asarray(baselines[study.reference_point][0], dtype=float)
        elif study.reference_point:
            ref = np.asarray(study.reference_point, dtype=float)
        else:
            ref = default_reference_point(front.F)
        report["reference_point"] = ref.tolist()
        report["hypervolume"] = hypervolume(front.F, ref)
        report["knee"] = {"index": knee, **front.records()[knee]}
    else:
        report["reference_point"] = None
        report["hypervolume"] = 0.0
        report["knee"] = None
    rows = []
    for name, (F, C) in baselines.items():
        entry: dict[str, Any] = {o: float(F[j]) for j, o in enumerate(objectives)}
        entry["constraints"] = {c: float(C[j]) for j, c in enumerate(front.constraints)}
        if not front.empty:
            cmp = compare_baseline(front.F, F, knee)
            entry["dominated_by"] = int(cmp.dominating.size)
            entry["dominating_designs"] = cmp.dominating.tolist()
            entry["improvement_pct"] = {o: float(cmp.improvement_pct[j]) for j, o in enumerate(objectives)}
            entry["knee_improvement_pct"] = {o: float(cmp.knee_improvement_pct[j]) for j, o in enumerate(objectives)}
        rows.append((name, entry))
    report["baselines"] = dict(rows)
    validity = design_validity(study, front, knee)  # one more entry per chosen design; nothing else changes
    if report["knee"] is not None:
        report["knee"]["validity"] = validity["knee"]
    for name, entry in report["baselines"].items():
        entry["validity"] = validity[name]
    report["params"] = study.fixed_params
    report["motor"] = study.car.motor
    report["car"] = study.car_label
    if study.vehicle is not None:  # quarter-car reports keep their fields as they were
        report["model"] = study.model
        report["vehicle"] = {"name": study.vehicle.name, "tracks": study.tracks, "source": study.vehicle.source}
    if study.car.mount is not None:  # the mount as used (a mount file's contents are not in study.toml)
        report["mount"] = study.car.mount.table()
    report["road"] = study.road_dict()
    report["variables"] = {v.name: v.as_dict() for v in study.variables}
    report["constraints"] = {c.name: c.as_dict() for c in study.constraints}
    cand = front.candidates
    feas = front.feasible_candidates
    report["candidates"] = {"evaluated": len(cand), "feasible": int(feas.sum()), "infeasible": int((~feas).sum())}
    if front.empty:
        idx = front.least_infeasible(5)
        v = violation(cand.C[idx], front.limits)
        report["least_infeasible"] = [
            {
                **{n: float(cand.X[i, j]) for j, n in enumerate(front.variables)},
                **{o: float(cand.F[i, j]) for j, o in enumerate(objectives)},
                "constraints": {c: float(cand.C[i, j]) for j, c in enumerate(front.constraints)},
                "violation": float(vi),
            }
            for i, vi in zip(idx, v)
        ]
    if robust is not None:
        per = robust.get("per_design", [])
        for rec, extra in zip(report["front"], per):
            rec.update(extra)
        if report["knee"] is not None and per:
            report["knee"].update(per[report["knee"]["index"]])
        report["robust"] = {k: v for k, v in robust.items() if k != "per_design"}
    report["provenance"] = front.provenance.as_dict()
    return report
