"""``mounttune limits [STUDY.toml] [--json]``: the passive front against the best linear active force.

Computes the study's passive front (the tensor grid of ``[optimizer.grid]``, exact H2), the limit
front of an actuator between motor and hub (``active``) and of that actuator together with one
between wheel and body (``active_with_suspension``) — exact LQ state feedback under the study's
variance constraints and an RMS force budget per actuator (:mod:`mounttune.design.limits`) — and
prints them side by side with the passive front's hypervolume as a fraction of the limit's (same
reference point) and each passive design's distance to the limit. ``--json`` prints
``{"passive": …, "semi_active": …, "active": …, "passive_hypervolume_fraction_of_active": x, …}``.

The semi-active front (a clipped hybrid skyhook/groundhook damper in the mount,
:mod:`mounttune.design.semiactive`) is **approximate**: simulated on seeded random roads, each
objective with its 1σ statistical error; ``--no-semi-active`` skips it.
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np

from ..design.limits import LimitComparison, LimitFront, compare_with_limit, limit_front
from ..design.problem import QuarterCarProblem
from ..design.semiactive import (
    SemiActiveFront,
    SemiActiveSettings,
    damping_range,
    semi_active_front,
    semi_active_summary,
)
from ..design.study import Study, load_study
from ..errors import InputError, check_nonnegative, check_positive
from ..optimizers import optimize
from ..optimizers.front import Front
from ..optimizers.grid import GridSettings
from ..optimizers.pareto import default_reference_point, hypervolume
from ..report.tables import format_table, print_json
from .pareto import default_study_path

__all__ = ["add_arguments", "default_weights", "run", "SEMI_ACTIVE_NOTE", "weight_vectors"]


SEMI_ACTIVE_NOTE = "not computed (--no-semi-active)"
# --weights default, per simplex edge: 41 for one or two objectives (41 weight vectors per limit);
# 21 for three or more: 231 vectors for three instead of 861 at 41. On studies/three-objectives.toml
# the active-mount limit's hypervolume (computed points only, a lower bound) is 3.7 % below 41's
# (0.12356 vs 0.12826) and the passive fraction, an upper bound, 0.744 instead of 0.717; the whole
# command 12.0 s instead of 28.3 s wall (13 per edge: 9.4 s, but 11.2 % below, fraction 0.807).
DEFAULT_WEIGHTS_TWO = 41
DEFAULT_WEIGHTS_MORE = 21
MAX_WEIGHT_VECTORS = 500  # weight vectors per limit front: ~0.15 s each, two limits per run (~2.5 min at the cap)
BUDGET_RANGE = (1e-3, 1e8)  # N: an RMS actuator force; above, its square (the variance bound) overflows in the LQ solve
MOUNT_VARIABLES = {"k3", "c3"}
SUSPENSION_VARIABLES = {"k3", "c3", "k2", "c2"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("study", nargs="?", help="study file (TOML) or a ready study's name (a file that exists wins); default studies/default.toml")
    p.add_argument("--json", action="store_true", help="print the fronts and figures as JSON")
    p.add_argument("--budget", type=float, help="RMS force budget per actuator, N (default: the largest RMS mount force on the passive front)")
    p.add_argument("--weights", type=int,
                   help=f"weight vectors per simplex edge on the limit front (default {DEFAULT_WEIGHTS_TWO} for two objectives; "
                   f"{DEFAULT_WEIGHTS_MORE} for three or more, 231 vectors for three: on studies/three-objectives.toml the limit "
                   f"hypervolume, a lower bound, 3.7 %% below {DEFAULT_WEIGHTS_TWO}'s, in under half the time)")
    p.add_argument("--points", type=int, help="grid points per variable for the passive front (default: the study's [optimizer.grid])")
    p.add_argument("--no-semi-active", dest="semi_active", action="store_false", help="skip the semi-active front (a random-road simulation, a few seconds)")
    p.add_argument("--c-min", type=float, help="semi-active damper's lowest damping, N·s/m (default: the study's c3 low bound)")
    p.add_argument("--c-max", type=float, help="semi-active damper's highest damping, N·s/m (default: the study's c3 high bound)")


def weight_vectors(objectives: int, per_edge: int) -> int:
    """How many weight vectors :func:`~mounttune.design.limits.simplex_weights` makes: 1 for one
    objective, ``per_edge`` for two, ``C(per_edge + m − 2, m − 1)`` (the simplex lattice) for more."""
    if objectives <= 1:
        return 1
    if objectives == 2:
        return per_edge
    return math.comb(per_edge + objectives - 2, objectives - 1)


def default_weights(objectives: int) -> int:
    """The ``--weights`` default for a study of ``objectives`` objectives (per simplex edge).

    Parameters
    ----------
    objectives : int
        Number of objectives.

    Returns
    -------
    int
        :data:`DEFAULT_WEIGHTS_TWO` (41) for one or two; :data:`DEFAULT_WEIGHTS_MORE` (21) for
        more, where the simplex lattice has ``C(n + m − 2, m − 1)`` vectors (861 at 41 for three).
    """
    return DEFAULT_WEIGHTS_TWO if objectives <= 2 else DEFAULT_WEIGHTS_MORE


def _reference(study: Study, problem: QuarterCarProblem, passive: Front) -> np.ndarray:
    if isinstance(study.reference_point, str):
        return np.asarray(problem.evaluate_baselines()[study.reference_point].F[0], dtype=float)
    if study.reference_point:
        return np.asarray(study.reference_point, dtype=float)
    return default_reference_point(passive.F)


def _limit_block(lim: LimitFront, cmp: LimitComparison) -> dict[str, Any]:
    lo, hi = cmp.limit_hv_reachable, cmp.limit_hv_bound
    return {
        "front": lim.records(),
        "actuators": list(lim.actuators),
        "method": lim.method,
        "force_budget_N": lim.budgets,
        "force_handling": "bounded in RMS (a budget per actuator, at every operating point); no force penalty",
        "constraints_applied": {k: float(np.sqrt(lim.worst * b)) for k, b in lim.bounds.items()},
        "constraints_applied_note": "RMS bounds at the worst operating point (SI units); actuator_force_* are the budgets",
        "constraints_not_applied": lim.not_applied,
        "hypervolume": lo,
        "hypervolume_bracket": [lo, hi],
        "hypervolume_note": "lower value: points on chords between computed points (reachable by convexity); upper: tangent lines (a bound)"
        if hi is not None
        else "computed points only (a lower bound)",
        "points": lim.details(),
    }


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    from ..design.catalogue import study_argument

    path = study_argument(args.study) if args.study else default_study_path()
    study = load_study(path)
    if study.vehicle is not None:
        raise InputError(
            "study", str(path),
            "be a quarter-car study for the limit front (the LQ/LMI limits are of the quarter car; a vehicle study's "
            "wheelbase delay has no finite-dimensional LQ limit here)",
        )
    if study.robust is not None or study.events:
        raise InputError(
            "study", str(path),
            "be a study without [robust] or [[events]] for the limit front (the LQ limit is of the nominal car under the white "
            "road; a robust front is the worst over scenarios and an event bound is outside the linear problem)",
        )
    names = {v.name for v in study.variables}
    if not names <= MOUNT_VARIABLES:
        raise InputError(
            "study variables", sorted(names),
            f"be k3 and/or c3 for the limit front (with {', '.join(sorted(names - MOUNT_VARIABLES))} varied the passive "
            "front spans other cars or mounts, which one active limit of the study car does not bound)",
        )
    if args.weights is not None and args.weights < 3:
        raise InputError("--weights", args.weights, "be at least 3")
    weights = args.weights if args.weights is not None else default_weights(len(study.objectives))
    vectors = weight_vectors(len(study.objectives), weights)
    if vectors > MAX_WEIGHT_VECTORS:  # before any work: one constrained LQ solve per vector and limit
        raise InputError("--weights", weights, f"give at most {MAX_WEIGHT_VECTORS} weight vectors for {len(study.objectives)} "
                         f"objectives (one LQ solve each per limit, ~0.15 s; {weights} per edge gives {vectors})")
    if args.budget is not None and not (math.isfinite(args.budget) and BUDGET_RANGE[0] <= args.budget <= BUDGET_RANGE[1]):
        raise InputError("--budget", args.budget, f"be a finite RMS force in [{BUDGET_RANGE[0]:g}, {BUDGET_RANGE[1]:g}] N")
    c_min = getattr(args, "c_min", None)
    c_max = getattr(args, "c_max", None)
    if c_min is not None:
        check_nonnegative("--c-min", c_min, "N·s/m")
    if c_max is not None:
        check_positive("--c-max", c_max, "N·s/m")
        if c_min is not None and c_max < c_min:
            raise InputError("--c-max", c_max, f"be at least --c-min = {c_min:g} N·s/m")
    damping_range(study, SemiActiveSettings(c_min=c_min, c_max=c_max), ("--c-min", "--c-max"))  # one flag against the study's other bound
    settings = study.optimizer_settings("grid")
    if args.points is not None:
        settings = settings.replace({"points": "--points"}, points=args.points)
    assert isinstance(settings, GridSettings)
    settings.check_size(len(study.variables), {"points": "--points"} if args.points is not None else {})  # before any work, named as typed
    problem = QuarterCarProblem(study)
    passive = optimize(problem, "grid", settings, study.seed, None)
    if passive.empty:
        raise InputError("study", study.name, "have feasible passive designs (none on the grid satisfies the constraints)")
    ref = _reference(study, problem, passive)
    try:  # a budget far from the passive forces can leave the Riccati equation without a stabilising solution
        active = limit_front(study, ("mount",), budget=args.budget, passive=passive, weights=weights)
        budget = args.budget if args.budget is not None else active.budgets["mount"]
        both = limit_front(study, ("mount", "suspension"), budget=budget, passive=passive, weights=weights)
    except np.linalg.LinAlgError as exc:
        field = "--budget" if args.budget is not None else "budget (the passive front's largest RMS mount force)"
        raise InputError(field, args.budget, f"leave the LQ limit a stabilising solution ({exc})") from None
    cmp = compare_with_limit(active, passive.F, ref)
    cmp2 = compare_with_limit(both, passive.F, ref)
    semi = semi_active_front(study, passive, SemiActiveSettings(c_min=c_min, c_max=c_max)) if getattr(args, "semi_active", True) else None
    frac_lo, frac_hi = cmp.fraction_bracket
    objs = study.objectives
    passive_records = []
    for i, rec in enumerate(passive.records()):
        r = {k: rec[k] for k in list(study.variable_names) + list(objs)}
        if cmp.distance_pct_low is not None and cmp.distance_pct_high is not None:
            r["distance_to_limit_pct"] = {
                o: [float(cmp.distance_pct_low[i, j]), float(cmp.distance_pct_high[i, j])] for j, o in enumerate(objs)
            }
        passive_records.append(r)
    report: dict[str, Any] = {
        "study": study.name,
        "objectives": list(objs),
        "reference_point": {o: float(v) for o, v in zip(objs, ref)},
        "passive": {
            "front": passive_records,
            "method": f"tensor grid ({settings.as_dict()}), exact H2 at every node",
            "designs_on_front": len(passive),
            "hypervolume": hypervolume(passive.F, ref),
            "distance_note": "per design and objective: [low, high] percent by which the active limit lowers the objective "
            "with the others no worse (chords / tangents of the limit front)",
        },
        "semi_active": semi_active_summary(semi, active, ref, cmp.limit_hv_reachable) if semi is not None else None,
        "semi_active_note": None if semi is not None else SEMI_ACTIVE_NOTE,
        "active": _limit_block(active, cmp),
        "active_with_suspension": _limit_block(both, cmp2),
        "passive_hypervolume_fraction_of_active": cmp.fraction,
        "passive_hypervolume_fraction_of_active_bracket": [frac_lo, frac_hi],
        "passive_hypervolume_fraction_of_active_with_suspension": cmp2.fraction,
        "wall_time_s": time.perf_counter() - t0,
    }
    if args.json:
        print_json(report)
        return 0
    print(_text(study, passive, semi, active, both, cmp, cmp2, report))
    return 0


def _text(
    study: Study, passive: Front, semi: SemiActiveFront | None, active: LimitFront, both: LimitFront,
    cmp: LimitComparison, cmp2: LimitComparison, report: dict[str, Any],
) -> str:
    objs = study.objectives
    rows = []
    fronts: list[tuple[str, np.ndarray, str]] = [("passive (grid)", passive.F, f"{report['passive']['hypervolume']:.5g}")]
    if semi is not None:
        fronts.append(("semi-active (simulated)", semi.F, f"≈ {report['semi_active']['hypervolume']:.5g}"))
    for label, F, hv in fronts + [
        ("active mount", active.F, f"{cmp.limit_hv_reachable:.5g}–{cmp.limit_hv_bound:.5g}" if cmp.limit_hv_bound else f"≥ {cmp.limit_hv_reachable:.5g}"),
        ("active mount + suspension", both.F, f"{cmp2.limit_hv_reachable:.5g}–{cmp2.limit_hv_bound:.5g}" if cmp2.limit_hv_bound else f"≥ {cmp2.limit_hv_reachable:.5g}"),
    ]:
        rows.append([label, len(F)] + [f"{F[:, j].min():.5g}–{F[:, j].max():.5g}" for j in range(len(objs))] + [hv])
    lines = [
        f"study {study.name}: {study.road[0].road_class} at {study.road[0].speed:g} m/s"
        + (f" and {len(study.road) - 1} more operating points" if len(study.road) > 1 else ""),
        format_table(["front", "points"] + [f"{o} range" for o in objs] + ["hypervolume"], rows),
        "",
        f"passive hypervolume / active-mount limit's: {cmp.fraction:.4f} (bracket {cmp.fraction_bracket[0]:.4f}–{cmp.fraction_bracket[1]:.4f}); "
        f"/ mount + suspension limit's: {cmp2.fraction:.4f}",
        "reference point: " + ", ".join(f"{o} = {v:.5g}" for o, v in report["reference_point"].items()),
        f"force budget (RMS, N, each actuator): {active.budgets['mount']:.4g}; no force penalty",
        "limit constraints (RMS at the worst point): " + ", ".join(f"{k} ≤ {v:.4g}" for k, v in report["active"]["constraints_applied"].items()),
    ]
    for name, why in active.not_applied.items():
        lines.append(f"not applied to the limit: {name} ({why})")
    if cmp.distance_pct_low is not None:
        for j, o in enumerate(objs):
            d = cmp.distance_pct_low[:, j]
            lines.append(f"distance of passive front designs to the active-mount limit in {o}: {np.nanmin(d):.2f}–{np.nanmax(d):.2f} % (median {np.nanmedian(d):.2f} %)")
    sample = np.linspace(0, len(active.F) - 1, min(9, len(active.F))).round().astype(int)
    psample = np.linspace(0, len(passive.F) - 1, min(9, len(passive.F))).round().astype(int)
    ssample: np.ndarray = np.linspace(0, len(semi.F) - 1, len(sample)).round().astype(int) if semi is not None else np.zeros(0, dtype=int)
    side = []
    for i, (a, b) in enumerate(zip(psample, sample)):
        row = [f"{passive.F[a, j]:.5g}" for j in range(len(objs))]
        if semi is not None:
            c = ssample[i]
            row += [f"{semi.F[c, j]:.5g} ± " + (f"{semi.F_error[c, j]:.2g}" if semi.F_error[c, j] > 1e-9 * semi.F[c, j] else "0 (passive, exact)") for j in range(len(objs))]
        side.append(row + [f"{active.F[b, j]:.5g}" for j in range(len(objs))])
    head = [f"passive {o}" for o in objs] + ([f"semi-active {o} (±1σ)" for o in objs] if semi is not None else []) + [f"active {o}" for o in objs]
    lines += ["", format_table(head, side)]
    if semi is None:
        lines.append(f"semi-active: {SEMI_ACTIVE_NOTE}")
    else:
        sa = report["semi_active"]
        lines.append(f"method (semi-active): {semi.method}")
        lines.append(
            f"semi-active points below the active limit at 3σ: {sa['points_below_active_limit_at_3sigma']}; "
            f"with an RMS mount force above the active budget: {sa['active_budget_exceeded']}"
        )
    lines.append(f"method (active): {active.method}")
    lines.append(f"wall time {report['wall_time_s']:.2f} s")
    return "\n".join(lines)
