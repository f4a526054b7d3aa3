"""Everything the design report of a results folder shows, computed once (the report renders it).

:func:`gather_evidence` reads the study copied into the folder and computes what ``front.json``
does not hold: the chosen designs and baselines with comfort, lift-off and validity
(:mod:`~mounttune.review.designs`), each chosen design over its tolerance box
(:mod:`~mounttune.review.robustness`), the active limit and semi-active fronts
(:mod:`~mounttune.review.limit`), frequency responses and whole-vehicle runs
(:mod:`~mounttune.review.responses`), and the decision (``decision.json``, recomputed only for a
folder written without one).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..design.limits import LimitFront
from ..design.problem import QuarterCarProblem
from ..design.semiactive import SemiActiveFront
from ..design.study import Study
from ..design.vehicle_problem import VehicleProblem, problem_for
from .decision import chosen_designs, decide
from .design_space import DesignSpace, design_space
from .designs import ReviewedDesign, reviewed_designs, small_ev
from .limit import LimitReview, check_semi_active, review_limit
from .numbers import is_mount_parameter
from .overlay import OVERLAY_POINTS, overlay_front
from .responses import FrequencyCurves, ResponseSubject, RoadRun, frequency_curves, vehicle_runs
from .results import Results
from .robustness import Robustness, box_budget, robustness

__all__ = ["Evidence", "OVERLAY_POINTS", "gather_evidence"]

DESIGN_SPACE_POINTS = 60  # per variable: 3600 exact quarter-car evaluations
VEHICLE_DESIGN_SPACE_POINTS = 16  # the exact vehicle costs ~3 ms per design


@dataclass(frozen=True)
class Evidence:
    """What a results folder's report shows (SI units; see the module docstring).

    Attributes
    ----------
    results : Results
        The folder read back (study, front, front.json, decision).
    vehicle : bool
        A whole-vehicle study.
    chosen : dict
        Label → front row of the chosen designs.
    designs : list of ReviewedDesign
        The chosen designs then the baselines.
    robust : dict
        Label → the chosen design over its tolerance box.
    limit : LimitReview
    frequency : FrequencyCurves or None
        Quarter-car studies only.
    runs : list of RoadRun
        Whole-vehicle jump and sine runs with the study car at every corner (quarter-car studies
        of a Kelvin–Voigt suspended motor).
    decision : dict
        ``decision.json``.
    design_space : DesignSpace or None
        Objectives and constraints on a grid of the two (most influential) variables, at the first
        chosen design's other values (studies of two or more variables with a feasible front).
    overlay : object or None
        A co-design study's mount-only front (:func:`~mounttune.review.overlay.overlay_front`).
    """

    results: Results
    vehicle: bool
    chosen: dict[str, int]
    designs: list[ReviewedDesign]
    robust: dict[str, Robustness]
    limit: LimitReview
    frequency: FrequencyCurves | None
    runs: list[RoadRun]
    decision: dict[str, Any]
    design_space: DesignSpace | None = None
    overlay: Any = None


def _subjects(study: Study, problem: QuarterCarProblem, designs: list[ReviewedDesign],
              robust: dict[str, Robustness]) -> tuple[list[ResponseSubject], list[ResponseSubject]]:
    """(frequency-response subjects, vehicle-run subjects) of a quarter-car study's designs.

    The vehicle runs put the study car at every corner of the small EV: suspended designs (each
    chosen one with its box corners) share one batch; they are left out for a mount layout other
    than Kelvin–Voigt, which the vehicle model does not build.
    """
    freq = []
    for d in designs:
        box = None
        if d.kind == "chosen" and d.label in robust:
            rb = robust[d.label]
            box = problem.car_for(rb.X[rb.coarse])
        freq.append(ResponseSubject(d.label, d.kind, d.motor, car=d.car, box_car=box))
    if study.car.motor != "suspended" or (study.car.mount is not None and study.car.mount.layout != "kelvin-voigt"):
        return freq, []
    vnames = study.variable_names
    rows: list[np.ndarray] = []
    slots: dict[str, slice] = {}
    start = 0
    for d in designs:
        if d.motor != "suspended" or d.car is None:
            continue
        if d.kind == "chosen" and d.label in robust:
            rb = robust[d.label]
            X = rb.X[np.concatenate([[0], rb.corners])]
        else:
            X = np.array([[float(d.car.value_of(v)) for v in vnames]])
        slots[d.label] = slice(start, start + len(X))
        start += len(X)
        rows.append(X)
    batch = small_ev(study, {v: np.vstack(rows)[:, j] for j, v in enumerate(vnames)}) if rows else None
    runs = []
    for d in designs:
        if d.label in slots:
            runs.append(ResponseSubject(d.label, d.kind, d.motor, vehicle=batch, vehicle_rows=slots[d.label]))
        elif d.motor in ("integral", "detached"):
            runs.append(ResponseSubject(d.label, d.kind, d.motor, vehicle=small_ev(study, {})))
    return freq, runs


def gather_evidence(res: Results, semi_active: bool = False, semi_front: SemiActiveFront | None = None,
                    active_limit: LimitFront | str | None = None) -> Evidence:
    """Compute everything the report of ``res`` shows.

    Parameters
    ----------
    res : Results
        A results folder read back (:func:`~mounttune.review.results.load_results`).
    semi_active : bool
        Also simulate the semi-active front (a few seconds); checked first (:func:`check_semi_active`).
    semi_front : SemiActiveFront, optional
        With ``semi_active``: the semi-active front already computed for this study and front, so
        ``mounttune pareto`` can find a failure before it writes anything and not simulate twice.
    active_limit : LimitFront or str, optional
        The limit front already computed (:func:`~mounttune.review.limit.limit_fronts`), or why it
        failed; None computes it here when the report has a limit section.

    Returns
    -------
    Evidence
    """
    if semi_active:
        check_semi_active(res.study)
    study, data, front = res.study, res.data, res.front
    # the report's own box evaluations are of the nominal car: a robust study's problem would return
    # each box sample's worst over the scenarios (the robust section shows the dense check instead)
    problem = problem_for(replace(study, robust=None))
    vehicle = isinstance(problem, VehicleProblem)
    chosen = chosen_designs(data, front.F, study.objectives)
    tol = dict(study.tolerance)
    robust = {lab: robustness(problem, front.X[r], tol, box_budget(vehicle)) for lab, r in chosen.items()}
    designs = reviewed_designs(study, problem, data, chosen)
    limit = review_limit(study, front, data.get("reference_point"), chosen, semi_active, semi_front, active_limit)
    frequency, runs = None, []
    if isinstance(problem, QuarterCarProblem):
        freq_subjects, run_subjects = _subjects(study, problem, designs, robust)
        frequency = frequency_curves(freq_subjects)
        runs = vehicle_runs(run_subjects, study.road[0].speed)
    decision = res.decision if res.decision is not None else decide(study, problem_for(study), front, data).as_dict()
    space = overlay = None
    if front.F.shape[1] >= 2 and len(front):
        vnames = study.variable_names
        # a co-design study (mount and other variables free): the mount-only front it claims to dominate
        if not vehicle and 0 < sum(map(is_mount_parameter, vnames)) < len(vnames):
            overlay = overlay_front(study)
        if len(vnames) >= 2:
            space = design_space(problem, n=VEHICLE_DESIGN_SPACE_POINTS if vehicle else DESIGN_SPACE_POINTS,
                                 at=front.X[next(iter(chosen.values()))])
    return Evidence(res, vehicle, chosen, designs, robust, limit, frequency, runs, decision, space, overlay)
