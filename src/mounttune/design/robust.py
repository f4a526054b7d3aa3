"""Robust design: scenarios (tolerance samples × load cases) as one more batch axis, and the dense check.

A study's ``[robust]`` table (:mod:`mounttune.design.tables.robust`) names relative tolerances
(half-widths, by seed name: a design variable or a fixed car parameter) and named load cases (car
variants, any car parameter by its seed name, SI units). A **scenario** is one tolerance sample
(a point of the box ``value·(1 + t·u)``, ``u ∈ [−1, 1]`` per toleranced name) in one load case;
the nominal car is always the first case and the centre ``u = 0`` always the first sample, so
scenario 0 is the nominal design. The samples are the box's 2^d corners and its centre, plus
``samples`` scrambled Halton points of the interior (``scipy.stats.qmc``, seeded by the study's
seed). Operating points stay as they are (every variance at operating point i is the first
point's times the spectra's ratio), so a scenario × operating point costs nothing extra.

:class:`~mounttune.design.problem.QuarterCarProblem` evaluates every design in every scenario in
one batch (the scenarios are the leading axis of the flattened car; no Python loop over designs)
and reduces: in ``worst`` mode every objective and every constraint is its worst value over the
scenarios; in ``mean`` mode an objective is the RMS of its weighted mean square over the
scenarios (case weight × an equal share of the case's samples), while every constraint is still
its worst value — a constraint must hold in every scenario.

The worst case over a box need not lie on a sample. :func:`dense_check` therefore checks chosen
designs afterwards on a dense grid of their box (``points`` per toleranced axis, odd, so the grid
holds the corners and the centre) in every case: exact at every grid point, a lower bound of the
true worst over the continuous box.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError

__all__ = [
    "DENSE_POINTS", "LoadCase", "MAX_SCENARIO_DESIGNS", "MODES", "RobustCheck", "RobustSpec", "Scenarios",
    "apply_scenarios", "dense_check", "reduce_scenarios", "review_robust_study", "robust_review",
]

Array = NDArray[np.float64]
MODES = ("worst", "mean")
DENSE_POINTS = 9  # dense check: points per toleranced axis (odd: corners and centre included)
# designs × scenarios of one robust evaluation or check, refused above this before any work
# (about 1e8 exact H2 evaluations of the 3-DOF car: minutes on this machine, memory ~10 GB per output)
MAX_SCENARIO_DESIGNS = 50_000_000


@dataclass(frozen=True)
class LoadCase:
    """A named car variant: car parameters by seed name (SI units), and its weight in ``mean`` mode."""

    name: str
    values: dict[str, float] = field(default_factory=dict)
    weight: float = 1.0

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, **self.values, "weight": self.weight}


@dataclass(frozen=True)
class RobustSpec:
    """The ``[robust]`` table of a study (see the module docstring).

    Attributes
    ----------
    mode : str
        ``"worst"`` or ``"mean"``.
    tolerance : dict
        Seed name → relative half-width (dimensionless, 0 ≤ t < 1).
    samples : int
        Quasi-random interior points of the box beside its corners and centre.
    cases : tuple of LoadCase
        The load cases, the nominal car (``"nominal"``, no overrides) first.
    check_points : int
        Points per toleranced axis of the dense check after the optimiser (odd, ≥ 3).
    """

    mode: str = "worst"
    tolerance: dict[str, float] = field(default_factory=dict)
    samples: int = 0
    cases: tuple[LoadCase, ...] = (LoadCase("nominal"),)
    check_points: int = DENSE_POINTS

    @property
    def toleranced(self) -> tuple[str, ...]:
        """The names with a tolerance > 0, in the table's order."""
        return tuple(k for k, v in self.tolerance.items() if v > 0.0)

    def box_units(self, seed: int) -> Array:
        """Sample points u (s, d) of the unit box [−1, 1]^d: the centre, the 2^d corners, then the
        ``samples`` Halton points (scrambled, seeded)."""
        d = len(self.toleranced)
        rows = [np.zeros(d)]
        if d:
            rows += [np.array(c, dtype=float) for c in itertools.product((-1.0, 1.0), repeat=d)]
        pts = np.array(rows)
        if self.samples and d:
            from scipy.stats import qmc

            sob = qmc.Halton(d, scramble=True, seed=seed).random(self.samples)  # any count (Sobol wants powers of 2)
            pts = np.vstack([pts, 2.0 * sob - 1.0])
        return pts

    def scenarios(self, seed: int) -> "Scenarios":
        """Every tolerance sample in every case; scenario 0 is the nominal design."""
        u = self.box_units(seed)
        s = u.shape[0]
        cases = np.repeat(np.arange(len(self.cases)), s)
        units = np.tile(u, (len(self.cases), 1))
        w = np.repeat(np.array([c.weight for c in self.cases], dtype=float) / s, s)
        return Scenarios(self, units, cases, w / w.sum())

    def as_dict(self) -> dict[str, Any]:
        return {
            "mode": self.mode, "tolerance": dict(self.tolerance), "samples": self.samples,
            "cases": [c.as_dict() for c in self.cases], "check_points": self.check_points,
        }


@dataclass(frozen=True)
class Scenarios:
    """Scenarios of a robust study: unit-box points ``units`` (S, d) over the toleranced names,
    the case of each ``case`` (S,), and the weights ``weights`` (S,) of ``mean`` mode (sum 1)."""

    spec: RobustSpec
    units: Array
    case: NDArray[np.int64]
    weights: Array

    def __len__(self) -> int:
        return int(self.units.shape[0])

    def factors(self, name: str) -> Array:
        """``1 + t·u`` per scenario (S,) for seed name ``name`` (ones without a tolerance)."""
        names = self.spec.toleranced
        if name not in names:
            return np.ones(len(self))
        return 1.0 + self.spec.tolerance[name] * self.units[:, names.index(name)]

    def describe(self) -> str:
        spec = self.spec
        d = len(spec.toleranced)
        box = f"{2**d} corners + centre" + (f" + {spec.samples} Halton points" if spec.samples else "") if d else "the nominal values"
        return f"{len(self)} scenarios: {box} in each of {len(spec.cases)} case(s) (" + ", ".join(c.name for c in spec.cases) + ")"


def apply_scenarios(base: Any, names: tuple[str, ...], X: Array, sc: Scenarios, uses: tuple[str, ...] | None = None) -> dict[str, Array]:
    """Parameter arrays (S·n,) of n designs X (n, v) in every scenario, scenario-major.

    Parameters
    ----------
    base : object with ``value_of(name)``
        The study car at its nominal values (fixed parameters).
    names : tuple of str
        The design variables' seed names (the columns of X).
    X : array (n, v)
        Designs, SI units.
    sc : Scenarios
    uses : tuple of str, optional
        The parameters the car has (``base.parameter_names()``, the default): a case value or a
        tolerance of a parameter the car lacks (m3 of an integral motor) does not apply to it.

    Returns
    -------
    dict
        Seed name → values (S·n,) for every design variable, every case-overridden parameter and every
        toleranced fixed parameter; row ``s·n + i`` is design i in scenario s.
    """
    n = X.shape[0]
    out: dict[str, Array] = {}
    for j, name in enumerate(names):
        out[name] = (sc.factors(name)[:, None] * X[None, :, j]).ravel()
    # a case never overrides a design variable (the parser refuses it): the design sets its variables
    fixed = ({k for c in sc.spec.cases for k in c.values} | set(sc.spec.toleranced)) & set(uses if uses is not None else base.parameter_names())
    for name in sorted(fixed - set(names)):
        per_case = np.array([float(c.values.get(name, base.value_of(name))) for c in sc.spec.cases])
        value = per_case[sc.case] * sc.factors(name)
        out[name] = np.repeat(value, n)
    return out


def reduce_scenarios(F: Array, C: Array, sc: Scenarios) -> tuple[Array, Array]:
    """Objectives and constraints (n, m), (n, c) from their values in every scenario (S, n, ·).

    ``worst``: maxima over the scenarios (NaN in a scenario makes the design's value NaN → it is
    refused as infeasible or unstable). ``mean``: objectives the RMS of the weighted mean square,
    constraints the maxima.
    """
    Cw = np.max(C, axis=0)
    if sc.spec.mode == "worst":
        return np.max(F, axis=0), Cw
    return np.sqrt(np.tensordot(sc.weights, F**2, axes=(0, 0))), Cw


@dataclass(frozen=True)
class RobustCheck:
    """The dense check of one design over its tolerance box in every case (SI units).

    Attributes
    ----------
    samples : int
        Grid points × cases evaluated.
    worst : dict
        Constraint name → its worst value over the grid and cases.
    worst_objectives : dict
        Objective name → its worst value.
    holds : bool
        Every constraint within its limit at every grid point in every case.
    where : dict
        Constraint name → the case and relative offsets (per toleranced name) of its worst point.
    """

    samples: int
    worst: dict[str, float]
    worst_objectives: dict[str, float]
    holds: bool
    where: dict[str, dict[str, Any]]


def dense_grid_scenarios(spec: RobustSpec, points: int) -> Scenarios:
    """The dense grid (``points`` per toleranced axis, corners and centre included) in every case."""
    if points < 3 or points % 2 == 0:
        raise InputError("robust.check_points", points, "be an odd integer >= 3 (the grid then holds the box's corners and centre)")
    d = len(spec.toleranced)
    u = np.array(list(itertools.product(np.linspace(-1.0, 1.0, points), repeat=d))) if d else np.zeros((1, 0))
    centre = np.flatnonzero(np.all(u == 0.0, axis=1))
    u = np.concatenate([u[centre], np.delete(u, centre, axis=0)])
    s = u.shape[0]
    cases = np.repeat(np.arange(len(spec.cases)), s)
    w = np.full(s * len(spec.cases), 1.0 / (s * len(spec.cases)))
    return Scenarios(spec, np.tile(u, (len(spec.cases), 1)), cases, w)


def check_size(designs: int, scenarios: int, what: str) -> None:
    """Refuse ``designs × scenarios`` above :data:`MAX_SCENARIO_DESIGNS`, before any work."""
    if designs * scenarios > MAX_SCENARIO_DESIGNS:
        raise InputError(
            what, f"{designs} designs × {scenarios} scenarios = {designs * scenarios:.3g}",
            f"be at most {MAX_SCENARIO_DESIGNS:.0e} design-scenarios (fewer designs, samples, cases or check points)",
        )


def dense_check(
    evaluate_all: Any, X: Array, spec: RobustSpec, objectives: tuple[str, ...], constraints: tuple[str, ...],
    limits: Array, points: int | None = None,
) -> list[RobustCheck]:
    """Check designs X (n, v) on the dense grid of their tolerance box in every case.

    Parameters
    ----------
    evaluate_all : callable
        ``evaluate_all(X, scenarios) -> (F, C)`` with F (S, n, m), C (S, n, c): the problem's
        evaluation in every scenario (:meth:`QuarterCarProblem.evaluate_scenarios`).
    X : array (n, v)
    spec : RobustSpec
    objectives, constraints : tuple of str
        Names of the columns of F and C.
    limits : array (c,)
        Constraint limits (SI units).
    points : int, optional
        Points per toleranced axis (default ``spec.check_points``).

    Returns
    -------
    list of RobustCheck
        One per design.
    """
    grid = dense_grid_scenarios(spec, points or spec.check_points)
    X = np.atleast_2d(np.asarray(X, dtype=float))
    check_size(X.shape[0], len(grid), "robust check")
    F, C = evaluate_all(X, grid)
    out = []
    names = spec.toleranced
    for i in range(X.shape[0]):
        Ci, Fi = C[:, i, :], F[:, i, :]
        with np.errstate(invalid="ignore"):
            bad = np.isnan(Ci)
            worst_idx = np.argmax(np.where(bad, np.inf, Ci), axis=0)
        worst = {c: float(Ci[worst_idx[j], j]) if not bad[:, j].any() else float("nan") for j, c in enumerate(constraints)}
        holds = bool(np.all(~bad) and np.all(Ci <= limits[None, :]))
        where = {
            c: {"case": spec.cases[int(grid.case[worst_idx[j]])].name,
                **{n: float(spec.tolerance[n] * grid.units[worst_idx[j], k]) for k, n in enumerate(names)}}
            for j, c in enumerate(constraints)
        }
        out.append(RobustCheck(len(grid), worst, {o: float(np.max(Fi[:, j])) for j, o in enumerate(objectives)}, holds, where))
    return out


def robust_review(problem: Any, front: Any, nominal_front: Any | None, nominal_method: str | None = None) -> dict[str, Any]:
    """What a robust study's results say beside the front (``front.json``'s ``robust`` block).

    Parameters
    ----------
    problem : QuarterCarProblem
        The robust problem (its ``evaluate`` reduces over the scenarios).
    front : Front
        The robust front (its F and C are the reduced values).
    nominal_front : Front or None
        The front of the same study without ``[robust]`` (the nominal optimum), for the price of
        robustness; None when it was not computed.
    nominal_method : str, optional
        How the nominal front was obtained (for the record).

    Returns
    -------
    dict
        ``per_design`` (one entry per front design: the dense check and the nominal values),
        ``pick`` (the robust pick: the knee of the front designs whose dense check holds, or None),
        ``nominal_knee`` (the nominal front's knee, its worst-case values and its own dense check),
        ``price_pct`` (the pick's nominal objectives against the nominal knee's, percent) and the
        binding constraint of the pick (the smallest relative margin over its dense check).
    """
    from ..optimizers.pareto import knee_point

    sc = problem.scenarios
    spec: RobustSpec = problem.robust
    objectives, constraints = tuple(problem.objectives), tuple(problem.constraint_names)
    limits = np.asarray(problem.limits, dtype=float)
    out: dict[str, Any] = {
        "mode": spec.mode, "spec": spec.as_dict(), "scenarios": len(sc), "scenarios_description": sc.describe(),
        "check_points": spec.check_points,
        "method": (
            "every design in every scenario (tolerance sample × load case) by exact H2, reduced "
            + ("to the worst" if spec.mode == "worst" else "to the weighted mean square (objectives) and the worst (constraints)")
            + f"; dense check after the optimiser: {spec.check_points} points per toleranced axis in every case (exact at each point, "
            "a lower bound of the worst over the continuous box)"
        ),
    }
    if front.empty:
        out |= {"per_design": [], "pick": None, "nominal_knee": None, "price_pct": None}
        return out
    checks = problem.robust_check(front.X)
    nominal = problem.evaluate_nominal(front.X)
    per = []
    for i, chk in enumerate(checks):
        per.append({
            "robust": {"mode": spec.mode, "scenarios": len(sc), "checked_samples": chk.samples, "worst": chk.worst,
                       "worst_objectives": chk.worst_objectives, "holds": chk.holds, "where": chk.where},
            "nominal": {"objectives": {o: float(nominal.F[i, j]) for j, o in enumerate(objectives)},
                        "constraints": {c: float(nominal.C[i, j]) for j, c in enumerate(constraints)}},
        })
    out["per_design"] = per
    # which constraints shape the robust front: front designs whose reduced value is within 0.1 % of the limit
    with np.errstate(invalid="ignore"):
        near = np.asarray(front.C) >= (1.0 - 1e-3) * limits[None, :]
    out["front_binding"] = {c: int(near[:, j].sum()) for j, c in enumerate(constraints) if near[:, j].any()}
    holding = np.flatnonzero([c.holds for c in checks])
    out["holding_designs"] = int(holding.size)
    pick: dict[str, Any] | None = None
    if holding.size:
        i = int(holding[knee_point(front.F[holding])])
        chk = checks[i]
        margins = {c: float((lim - chk.worst[c]) / lim) if lim != 0 else float("nan") for c, lim in zip(constraints, limits)}
        binding = min(margins, key=lambda c: margins[c]) if margins else None
        pick = {
            "index": i, "design": {v.name: float(front.X[i, j]) for j, v in enumerate(problem.variables)},
            "objectives": {o: float(front.F[i, j]) for j, o in enumerate(objectives)},
            "nominal_objectives": per[i]["nominal"]["objectives"], "check": per[i]["robust"],
            "margins_relative": margins, "binding": binding,
        }
    out["pick"] = pick
    nk: dict[str, Any] | None = None
    if nominal_front is not None and not nominal_front.empty:
        k = knee_point(nominal_front.F)
        x = nominal_front.X[k : k + 1]
        worst = problem.evaluate(x)
        kchk = problem.robust_check(x)[0]
        nk = {
            "design": {v.name: float(x[0, j]) for j, v in enumerate(problem.variables)},
            "objectives": {o: float(nominal_front.F[k, j]) for j, o in enumerate(objectives)},
            "worst_objectives": {o: float(worst.F[0, j]) for j, o in enumerate(objectives)},
            "worst_constraints": {c: float(worst.C[0, j]) for j, c in enumerate(constraints)},
            "check": {"checked_samples": kchk.samples, "worst": kchk.worst, "holds": kchk.holds, "where": kchk.where},
            "method": nominal_method,
        }
    out["nominal_knee"] = nk
    if nominal_front is not None and not nominal_front.empty:
        # each objective's best end: the robust front's best worst-case value against the nominal front's best
        out["best_end_pct"] = {o: 100.0 * (float(np.min(front.F[:, j])) / float(np.min(nominal_front.F[:, j])) - 1.0)
                               for j, o in enumerate(objectives)}
    if pick is not None and nk is not None:
        out["price_pct"] = {o: 100.0 * (pick["nominal_objectives"][o] / nk["objectives"][o] - 1.0) for o in objectives}
        out["price_note"] = ("the robust pick's nominal objectives against the nominal knee's (percent; > 0 is what robustness "
                             "costs at the nominal car)")
    else:
        out["price_pct"] = None
    return out


def review_robust_study(study: Any, problem: Any, front: Any, method: str, settings: Any, seed: int) -> dict[str, Any]:
    """:func:`robust_review` of a robust study's front, with the nominal front computed here.

    The nominal front is the same study without ``[robust]``, by the same optimiser and settings
    (optuna: in memory, so the study's storage holds only the robust study's trials).

    Parameters
    ----------
    study : Study
        A study with a ``[robust]`` table.
    problem : QuarterCarProblem or VehicleProblem
        Its (robust) problem.
    front : Front
        The robust front.
    method : str
        The optimiser that produced ``front``.
    settings : Settings or None
        Its settings (None: the study's own).
    seed : int

    Returns
    -------
    dict
        As :func:`robust_review`.
    """
    import dataclasses

    from ..optimizers import optimize

    nominal_settings = settings if settings is not None else study.optimizer_settings(method)
    if method == "optuna":
        nominal_settings = dataclasses.replace(nominal_settings, storage=None)
    nominal_front = optimize(type(problem)(dataclasses.replace(study, robust=None)), method, nominal_settings, seed, None)
    return robust_review(problem, front, nominal_front, method + (" (in memory)" if method == "optuna" else ""))
