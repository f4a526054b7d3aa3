"""The decision of a run: which design to specify, checked, with what could overturn it (``decision.json``).

:func:`decide` takes a study, its problem, its front and the report dict of the run (front.json's
content, :func:`mounttune.report.pareto.build_report`) and returns a :class:`Decision`. Its rules,
each also written into :attr:`Decision.rules`:

1. **Which design.** The robust pick where the study has a ``[robust]`` table (front.json's
   ``robust.pick``: the knee of the front designs whose dense check holds), otherwise the knee of
   the front (:func:`~mounttune.optimizers.pareto.knee_point`).
2. **Rounded to what can be specified** (:func:`~mounttune.review.numbers.specifiable`: k3 and c3 to
   2 significant figures, 3 when the leading digit is 1; other variables to 3) and **re-evaluated
   exactly** with the study problem's ``evaluate`` (exact H2; in a robust study the values reduced
   over its scenarios). Should the rounded design break a constraint, 3 significant figures are
   tried, then the design as found.
3. **Checked over the report's tolerance box** (the study's ``[report.tolerance]``) on a dense grid
   (:func:`~mounttune.review.robustness.robustness`, at the nominal car in a robust study, as the
   report's robustness table): the worst value of every constraint and whether each holds.
4. **Gains** against every baseline, per objective, in percent: ``100·(baseline − design)/baseline``
   (positive = better), from the baselines' values in front.json.

Warnings, each only when it applies, each with its evidence in numbers (SI units):
``tolerance_violation`` (a chosen design — the knee, each objective's best, the recommendation —
breaks a limit within its tolerance box), ``baseline_better`` (a baseline beats every front design
on an objective), ``variable_bound`` (the recommended design lies on a variable bound, within 1e-6
relative), ``transient_limit`` (a transient run given to :func:`decide` as :class:`TransientPeak`
breaks its limit) and ``unlike_designs`` (:func:`unlike_designs`: compared designs differ in a fixed
parameter).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..design.study import Study
from ..design.vehicle_problem import VehicleProblem, problem_for
from ..units import unit_of
from .numbers import show, show_apart, significant, specifiable
from .robustness import Robustness, box_budget, robustness

__all__ = [
    "BOUND_TOL", "Decision", "DecisionWarning", "Recommendation", "ToleranceCheck", "TransientPeak", "WARNING_KINDS",
    "chosen_designs", "decide", "gains_percent", "unlike_designs", "worst_margin",
]

BOUND_TOL = 1e-6  # a design variable within this relative distance of a bound sits on it
WARNING_KINDS = ("tolerance_violation", "transient_limit", "baseline_better", "variable_bound", "unlike_designs")
Array = NDArray[np.float64]


@dataclass(frozen=True)
class ToleranceCheck:
    """A design over its tolerance box (SI units).

    Attributes
    ----------
    box : dict
        Toleranced variable → ``{"relative": t, "low": x·(1 − t), "high": x·(1 + t)}``.
    holds : bool
        Every constraint within its limit at every sample of the box (a metric that does not apply,
        NaN, holds).
    worst : dict
        Constraint name → its worst (largest) value over the box.
    samples : int
        Samples of the box evaluated (not in ``decision.json``; the rules state it).
    """

    box: dict[str, dict[str, float]]
    holds: bool
    worst: dict[str, float]
    samples: int = 1

    def as_dict(self) -> dict[str, Any]:
        return {"box": {k: dict(v) for k, v in self.box.items()}, "holds": self.holds, "worst": dict(self.worst)}


@dataclass(frozen=True)
class Recommendation:
    """The recommended design, rounded to what can be specified and re-evaluated exactly (SI units).

    Attributes
    ----------
    name : str
        Which rule chose it: ``"knee"`` or ``"robust pick"``.
    design : dict
        Variable → rounded value.
    objectives, constraints : dict
        The rounded design's objective and constraint values (``problem.evaluate``).
    tolerance : ToleranceCheck
        The rounded design over the report's tolerance box.
    gains_percent : dict
        Baseline → objective → ``100·(baseline − design)/baseline`` (NaN where either does not apply).
    index : int
        Front row it was rounded from (not in ``decision.json``).
    found : dict
        That front design before rounding (not in ``decision.json``).
    """

    name: str
    design: dict[str, float]
    objectives: dict[str, float]
    constraints: dict[str, float]
    tolerance: ToleranceCheck
    gains_percent: dict[str, dict[str, float]]
    index: int = -1
    found: dict[str, float] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            "name": self.name, "design": dict(self.design), "objectives": dict(self.objectives),
            "constraints": dict(self.constraints), "tolerance": self.tolerance.as_dict(),
            "gains_percent": {b: dict(g) for b, g in self.gains_percent.items()},
        }


@dataclass(frozen=True)
class DecisionWarning:
    """A fact that could overturn the decision: its ``kind`` (:data:`WARNING_KINDS`), the design it
    concerns, one sentence, and its evidence (name → number, SI units)."""

    kind: str
    design: str
    message: str
    evidence: dict[str, float]

    def as_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "design": self.design, "message": self.message, "evidence": dict(self.evidence)}


@dataclass(frozen=True)
class TransientPeak:
    """A transient run's peak of one limited quantity, for the ``transient_limit`` warning.

    Attributes
    ----------
    design : str
        The design that ran (``"knee"``, a baseline's name …).
    run : str
        The run (``"jump"``, ``"sine"`` …).
    quantity : str
        What is limited (``motor_rattle``, ``suspension_travel``, ``tyre_contact`` …).
    peak, limit : float
        The peak and its limit (SI units of ``unit``).
    unit : str
        SI unit of ``peak`` and ``limit``.
    also : dict
        Further evidence (e.g. the non-smooth run's end-stop force and airborne time).
    note : str
        A clause appended to the warning's sentence (e.g. what the non-smooth run shows).
    """

    design: str
    run: str
    quantity: str
    peak: float
    limit: float
    unit: str = ""
    also: Mapping[str, float] = field(default_factory=dict)
    note: str = ""


@dataclass(frozen=True)
class Decision:
    """The decision of a run (see the module docstring); :meth:`as_dict` is ``decision.json``."""

    recommended: Recommendation | None
    warnings: tuple[DecisionWarning, ...]
    rules: tuple[str, ...]

    def with_transients(self, transients: Sequence[TransientPeak]) -> "Decision":
        """This decision with the transient runs' peaks: each above its limit is a ``transient_limit``
        warning, and the warning rule says the runs are part of the decision."""
        order = {k: i for i, k in enumerate(WARNING_KINDS)}
        warnings = sorted(self.warnings + tuple(_transient(t) for t in transients if not t.peak <= t.limit),
                          key=lambda w: order[w.kind])
        rules = tuple(_warning_rule(transients) if r.startswith("Warnings:") else r for r in self.rules)
        return replace(self, warnings=tuple(warnings), rules=rules)

    def as_dict(self) -> dict[str, Any]:
        return {
            "recommended": self.recommended.as_dict() if self.recommended is not None else None,
            "warnings": [w.as_dict() for w in self.warnings],
            "rules": list(self.rules),
        }


# ----- helpers shared with the report --------------------------------------------------------------
def chosen_designs(data: Mapping[str, Any], front_F: Array, objectives: Sequence[str]) -> dict[str, int]:
    """Label → front row of the knee and the best design per objective (one label per row, joined by ``=``)."""
    if front_F.shape[0] == 0:
        return {}
    rows: dict[int, list[str]] = {}
    knee = data.get("knee") or {}
    if "index" in knee:
        rows.setdefault(int(knee["index"]), []).append("knee")
    for j, o in enumerate(objectives):
        rows.setdefault(int(np.argmin(front_F[:, j])), []).append(f"best {o}")
    return {" = ".join(names): r for r, names in rows.items()}


def gains_percent(objectives: Mapping[str, float], baselines: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """Baseline → objective → ``100·(baseline − design)/baseline`` (positive = better; NaN where a
    value does not apply: None or non-finite, or a zero baseline)."""
    out: dict[str, dict[str, float]] = {}
    for name, b in baselines.items():
        row = {}
        for o, v in objectives.items():
            raw = b.get(o)
            ref = math.nan if raw is None else float(raw)
            ok = math.isfinite(ref) and ref != 0.0 and math.isfinite(v)
            row[o] = 100.0 * (ref - v) / abs(ref) if ok else math.nan
        out[name] = row
    return out


def worst_margin(worst: Mapping[str, Any], limits: Mapping[str, float]) -> tuple[str, float] | None:
    """The smallest relative margin ``(limit − worst)/limit`` over the constraints (negative: broken),
    as (constraint, margin); None without a constraint that applies."""
    margins = {c: (lim - float(worst[c])) / lim for c, lim in limits.items()
               if worst.get(c) is not None and math.isfinite(float(worst[c])) and lim != 0}
    if not margins:
        return None
    c = min(margins, key=lambda k: margins[k])
    return c, margins[c]


def _box_text(tolerance: Mapping[str, float]) -> str:
    return ", ".join(f"±{100 * t:g} % {n}" for n, t in tolerance.items() if t > 0) or "no toleranced variable"


def _design_text(design: Mapping[str, float]) -> str:
    return ", ".join(f"{n} = {show(v, unit_of(n))}" for n, v in design.items())


# ----- the decision ---------------------------------------------------------------------------------
def _check(rb: Robustness, names: Sequence[str], x: Array, limits: Array, constraints: Sequence[str]) -> ToleranceCheck:
    Cw = rb.C_worst
    worst = {c: float(Cw[k]) for k, c in enumerate(constraints)}
    holds = bool(all(math.isnan(Cw[k]) or Cw[k] <= limits[k] for k in range(len(constraints))))
    box = {n: {"relative": float(t), "low": float(x[names.index(n)] * (1 - t)), "high": float(x[names.index(n)] * (1 + t))}
           for n, t in rb.tolerance.items() if t > 0}
    return ToleranceCheck(box, holds, worst, rb.samples)


def _holds(C: Array, limits: Array) -> bool:
    return bool(all(math.isnan(c) or c <= lim for c, lim in zip(C, limits)))


def _round(problem: Any, names: Sequence[str], x: Array, limits: Array,
           box: Callable[[Array], ToleranceCheck], found_box: ToleranceCheck) -> tuple[Array, Any, ToleranceCheck, str]:
    """The rounded design, its exact evaluation, its tolerance check and how it was rounded (rule 2):
    the first rounding that holds every constraint, and holds over its tolerance box where the
    design as found does."""
    tries = (
        ("specifiable", np.array([specifiable(n, float(v)) for n, v in zip(names, x)])),
        ("3 significant figures", np.array([significant(float(v), 3) for v in x])),
    )
    for how, xr in tries:
        ev = problem.evaluate(xr[None, :])
        if not (np.all(np.isfinite(ev.F[0])) and _holds(ev.C[0], limits)):
            continue
        chk = box(xr)
        if chk.holds or not found_box.holds:
            return xr, ev, chk, how
    x = np.asarray(x, dtype=float)
    return x, problem.evaluate(x[None, :]), found_box, "as found"


def decide(study: Study, problem: Any, front: Any, report: Mapping[str, Any],
           transients: Sequence[TransientPeak] = ()) -> Decision:
    """The decision of a run (see the module docstring).

    Parameters
    ----------
    study : Study
    problem : QuarterCarProblem or VehicleProblem
        The study's problem (robust where the study has ``[robust]``).
    front : Front
        The run's front.
    report : dict
        front.json's content (:func:`~mounttune.report.pareto.build_report`): its knee, baselines
        and, for a robust study, ``robust.pick``.
    transients : sequence of TransientPeak, optional
        Peaks of transient runs with their limits, where the caller has run them; each one above
        its limit is a ``transient_limit`` warning.

    Returns
    -------
    Decision
    """
    objectives, constraints, names = tuple(front.objectives), tuple(front.constraints), tuple(front.variables)
    limits = np.asarray(front.limits, dtype=float)
    limit_of = dict(zip(constraints, limits.tolist()))
    baselines: Mapping[str, Mapping[str, Any]] = report.get("baselines", {})
    tol = dict(study.tolerance)
    # the box at the nominal car, as the report's robustness table (a robust problem would reduce every sample over its scenarios)
    box_problem = problem_for(replace(study, robust=None)) if study.robust is not None else problem
    budget = box_budget(isinstance(problem, VehicleProblem))
    rules: list[str] = []
    warnings: list[DecisionWarning] = []
    warnings += _baseline_better(front, baselines, objectives)
    if front.empty:
        rules.append("No front design satisfies the constraints, so nothing is recommended.")
        rules.append(_warning_rule(transients))
        return Decision(None, tuple(warnings), tuple(rules))

    # rule 1: which design
    rb = report.get("robust") or {}
    pick = rb.get("pick") if study.robust is not None else None
    if pick is not None:
        index, name = int(pick["index"]), "robust pick"
        rules.append("The study has a [robust] table, so the robust pick is recommended: the knee of the front designs whose "
                     f"dense check ({rb.get('check_points')} points per toleranced axis in every load case) holds every constraint.")
    else:
        index, name = int(report["knee"]["index"]), "knee"
        why = ("no front design holds its robust dense check" if study.robust is not None else "the study has no [robust] table")
        rules.append(f"The knee of the front is recommended ({why}): the design farthest from the line through the extremes of the "
                     "normalised front (nearest the ideal point with more than two objectives).")
    x = np.asarray(front.X[index], dtype=float)

    # rules 2 and 3: round, re-evaluate exactly, check over the tolerance box
    def box(xi: Array) -> ToleranceCheck:
        return _check(robustness(box_problem, xi, tol, budget), names, xi, limits, constraints)

    chosen = chosen_designs(report, np.asarray(front.F), objectives)
    boxes = {label: box(np.asarray(front.X[r], dtype=float)) for label, r in chosen.items()}
    by_row = {chosen[label]: chk for label, chk in boxes.items()}
    found_box = by_row[index] if index in by_row else box(x)
    xr, ev, check, how = _round(problem, names, x, limits, box, found_box)
    found, design = dict(zip(names, map(float, x))), dict(zip(names, map(float, xr)))
    values = "exact H2" + (f", each the {'worst' if study.robust.mode == 'worst' else 'weighted mean square'} over the robust scenarios"
                           if study.robust is not None else "")
    rules.append(
        "The design is rounded to what can be specified — k3 and c3 to 2 significant figures (3 when the leading digit is 1), "
        f"other variables to 3 — and re-evaluated exactly ({values}): "
        + "; ".join(f"{n} {show(found[n], unit_of(n), 6)} → {show(design[n], unit_of(n))}" for n in names) + "."
        + ({"specifiable": "",
            "3 significant figures": " Rounded that far it broke a constraint (nominally or over its tolerance box), so each "
                                     "variable keeps 3 significant figures.",
            "as found": " Rounded it broke a constraint (nominally or over its tolerance box), so it is kept as found."}[how])
    )
    objective_values = {o: float(ev.F[0, j]) for j, o in enumerate(objectives)}
    constraint_values = {c: float(ev.C[0, k]) for k, c in enumerate(constraints)}

    rules.append(
        f"The rounded design is checked over the report's tolerance box ({_box_text(tol)}): {check.samples} samples on a grid that "
        "holds its corners and centre, exact H2 at each (a lower bound of the worst over the continuous box)"
        + (", at the nominal car" if study.robust is not None else "") + "."
    )
    # rule 4: gains
    gains = gains_percent(objective_values, baselines)
    rules.append("Gains are 100·(baseline − design)/baseline per objective, in percent: positive is better.")
    rec = Recommendation(name, design, objective_values, constraint_values, check, gains, index, found)

    # warnings
    boxes[f"recommended ({name}, rounded)"] = check
    units = {c.name: unit_of(c.metric) for c in study.constraints}
    for label, chk in boxes.items():
        w = _tolerance_violation(label, chk, limit_of, units, tol)
        if w is not None:
            warnings.append(w)
    warnings += _variable_bound(f"recommended ({name})", x, problem.variables)
    warnings += [_transient(t) for t in transients if not t.peak <= t.limit]
    rules.append(_warning_rule(transients))
    order = {k: i for i, k in enumerate(WARNING_KINDS)}
    return Decision(rec, tuple(sorted(warnings, key=lambda w: order[w.kind])), tuple(rules))


def _warning_rule(transients: Sequence[TransientPeak]) -> str:
    bound = f"{BOUND_TOL:g}".replace("e-0", "e-")
    return ("Warnings: a chosen design (the knee, each objective's best, the recommendation) that breaks a limit within its "
            "tolerance box; a baseline that beats every front design on an objective; a recommended design on a variable bound "
            f"(within {bound} relative); "
            + ("a transient run that breaks its limit: the recommended design over the seed's 0.1 m jump, linear (peak motor "
               "rattle against the rattle space, peak suspension travel against the travel limit), the non-smooth run's rattle, "
               "end-stop force and tyre airborne time as evidence."
               if transients else "transient runs are not part of this decision."))


def _tolerance_violation(label: str, chk: ToleranceCheck, limits: Mapping[str, float], units: Mapping[str, str],
                         tol: Mapping[str, float]) -> DecisionWarning | None:
    broken = [c for c, v in chk.worst.items() if math.isfinite(v) and not v <= limits[c]]
    if not broken:
        return None
    text = ", ".join("{} (worst {} against {})".format(c, *show_apart(chk.worst[c], limits[c], units.get(c, ""))) for c in broken)
    evidence: dict[str, float] = {}
    for c in broken:
        evidence[f"{c}_worst"] = chk.worst[c]
        evidence[f"{c}_limit"] = limits[c]
    return DecisionWarning("tolerance_violation", label,
                           f"The {label} design breaks {text} within its tolerance box ({_box_text(tol)}).", evidence)


def _baseline_better(front: Any, baselines: Mapping[str, Mapping[str, Any]], objectives: Sequence[str]) -> list[DecisionWarning]:
    if front.empty:
        return []
    out = []
    F = np.asarray(front.F, dtype=float)
    for j, o in enumerate(objectives):
        best = float(np.nanmin(F[:, j]))
        for name, b in baselines.items():
            v = b.get(o)
            if v is None or not math.isfinite(float(v)) or not float(v) < best:
                continue
            v = float(v)
            pct = 100.0 * (best - v) / abs(v) if v != 0 else math.inf
            shown_v, shown_best = show_apart(v, best, unit_of(o))
            out.append(DecisionWarning(
                "baseline_better", name,
                f"The {name} baseline's {o} ({shown_v}) is lower than every front design's (best {shown_best}, {pct:.1f} % higher).",
                {"baseline": v, "best_front": best, "difference_percent": pct}))
    return out


def _variable_bound(label: str, x: Array, variables: Sequence[Any]) -> list[DecisionWarning]:
    out = []
    for v, xi in zip(variables, x):
        for side, bound in (("lower", v.low), ("upper", v.high)):
            if abs(float(xi) - bound) <= BOUND_TOL * abs(bound):
                out.append(DecisionWarning(
                    "variable_bound", label,
                    f"The {label} design's {v.name} ({show(float(xi), unit_of(v.name))}) sits on its {side} bound "
                    f"({show(bound, unit_of(v.name))}): the best design may lie outside the searched range.",
                    {"value": float(xi), "bound": float(bound), "relative_distance": abs(float(xi) - bound) / abs(bound)}))
    return out


def _transient(t: TransientPeak) -> DecisionWarning:
    return DecisionWarning(
        "transient_limit", t.design,
        f"In the {t.run} run the {t.design} design's {t.quantity} peaks at {show(t.peak, t.unit)} against a limit of {show(t.limit, t.unit)}"
        + (f"; {t.note}." if t.note else "."),
        {"peak": float(t.peak), "limit": float(t.limit), **{k: float(v) for k, v in t.also.items()}})


def unlike_designs(designs: Mapping[str, Mapping[str, float]], rel: float = 1e-9,
                   units: Mapping[str, str] | None = None) -> list[DecisionWarning]:
    """``unlike_designs`` warnings of compared designs: one per fixed parameter whose value differs
    between them by more than ``rel`` relative (designs × parameter values in SI units; a parameter
    that only some designs have is compared among those)."""
    params: dict[str, dict[str, float]] = {}
    for name, values in designs.items():
        for p, v in values.items():
            params.setdefault(p, {})[name] = float(v)
    out = []
    for p, by in params.items():
        vals = list(by.values())
        if len(vals) < 2:
            continue
        lo, hi = min(vals), max(vals)
        if hi - lo > rel * max(abs(lo), abs(hi)):
            out.append(DecisionWarning(
                "unlike_designs", ", ".join(by),
                f"The compared designs differ in {p} ({show(lo, (units or {}).get(p, unit_of(p)))} to "
                f"{show(hi, (units or {}).get(p, unit_of(p)))}), so their differences are not the mount's alone.",
                dict(by)))
    return out
