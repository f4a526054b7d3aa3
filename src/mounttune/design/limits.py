"""The limit front of a study: the best linear active force for the study's car, road and constraints.

:mod:`mounttune.metrics.limits` solves one constrained LQ problem exactly; this module binds it to a
:class:`~mounttune.design.study.Study`:

* **objectives**: the study's objectives (RMS outputs of the quarter car), as mean squares weighted
  over the operating points exactly as :class:`~mounttune.design.problem.QuarterCarProblem` does
  (``Σ wᵢ σᵢ²/Σ wᵢ``); the limit minimises ``Σ_j t_j σ_j²/s_j²`` for weight vectors t on the
  simplex (``s_j``: the study car's own values, for scaling only);
* **constraints**: each study constraint on an RMS output becomes a variance bound at the worst
  operating point, ``var ≤ (max/σ)²`` (``dynamic_load_ratio`` a bound on ``contact_force``); the
  static ``mount_sag`` does not apply to a force actuator and is listed as not applied;
* **actuators**: the mount actuator (motor ↔ hub) replaces the k3/c3 mount (the plant's k3 = c3 = 0,
  so its force is the whole mount force); the second limit adds a suspension actuator (wheel ↔
  body) in parallel with the passive k2/c2. Each actuator's RMS force is bounded by a budget (N, at
  every operating point) — by default the largest RMS mount force among the passive front's designs,
  so that every passive front design is a feasible point of the limit problem.

Because the set of variance vectors reachable by state feedback under variance bounds is convex
(the LMI form), every weight gives a point on the limit front, and the front between two computed
points lies between the chord (reachable) and the two tangent lines (a bound) in mean-square space.
The hypervolume of the limit is bracketed that way (two objectives), and so is the fraction of it
that the passive front covers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, MounttuneError
from ..metrics.exact import exact_variance
from ..metrics.limits import (
    FORCE_OUTPUT,
    ConstrainedLQ,
    LQPlant,
    plant,
    solve_constrained,
)
from ..optimizers.front import Front
from ..optimizers.pareto import hypervolume
from .problem import QuarterCarProblem
from .study import Study

__all__ = ["LimitFront", "limit_front", "simplex_weights", "compare_with_limit", "LimitComparison"]

Array = NDArray[np.float64]
# the smallest weight on any objective for three or more (see simplex_weights)
MIN_WEIGHT = 1e-3


def simplex_weights(m: int, points: int) -> Array:
    """Weight vectors on the simplex (k, m).

    Two objectives: ``points`` values of t, logistically spaced in (0, 1) plus 0 and 1 (dense where
    the front bends, for fronts scaled to comparable magnitudes). More objectives: the simplex
    lattice with ``points − 1`` divisions, pulled into the interior so that every weight is at
    least :data:`MIN_WEIGHT` (``t = (1 − m ε) t_lattice + ε``). A zero weight leaves an objective
    free, and where the weighted ones can be driven to an infimum that no finite gain attains
    (motor rattle alone → 0 with a rigidly held motor, both actuators within their budgets), the LQ
    problem is cheap control: its Riccati solution, and the dual ascent on it, then depend on the
    last bits of the arithmetic. Each interior weight gives a properly Pareto-optimal point.
    """
    if points < 2:
        raise InputError("weights", points, "be at least 2")
    if m == 1:
        return np.ones((1, 1))
    if m == 2:
        s = np.linspace(-7.0, 7.0, max(points - 2, 1))
        t = np.concatenate([[0.0], 1.0 / (1.0 + np.exp(-s)), [1.0]])
        return np.stack([t, 1.0 - t], axis=1)
    h = points - 1
    rows: list[list[int]] = []

    def rec(prefix: list[int], left: int, k: int) -> None:
        if k == 1:
            rows.append(prefix + [left])
            return
        for i in range(left + 1):
            rec(prefix + [i], left - i, k - 1)

    rec([], h, m)
    lattice = np.asarray(rows, dtype=float) / h
    return (1.0 - m * MIN_WEIGHT) * lattice + MIN_WEIGHT


@dataclass(frozen=True)
class LimitFront:
    """A limit front (SI units). ``F`` (k, m): the objectives (RMS, weighted over operating points)
    per weight vector ``weights`` (k, m); ``points`` the LQ solutions; ``bounds`` the variance bounds
    at the first operating point; ``not_applied`` the study constraints that do not apply."""

    objectives: tuple[str, ...]
    actuators: tuple[str, ...]
    weights: Array
    F: Array
    points: tuple[ConstrainedLQ, ...]
    bounds: dict[str, float]
    budgets: dict[str, float]
    not_applied: dict[str, str]
    scales: Array
    wmean: float
    worst: float
    method: str
    plant: LQPlant = field(repr=False)

    @property
    def ms(self) -> Array:
        """Objective mean squares (k, m)."""
        return self.F**2

    @property
    def optimal_costs(self) -> Array:
        """``J*(t) = Σ_j t_j σ_j²/s_j²`` at each weight: the supporting lines of the front."""
        return np.sum(self.weights * self.ms / self.scales**2, axis=1)

    def lower_bound_violation(self, F: Array) -> Array:
        """For designs F (n, m): the largest ``1 − (Σ t σ²/s²)/J*(t)`` over the weights.

        ≤ 0 (to rounding) for every design the limit problem admits: no such design can lie below a
        supporting line of the limit's convex front.
        """
        G = np.atleast_2d(np.asarray(F, dtype=float)) ** 2 / self.scales**2
        J = self.optimal_costs
        return np.max(1.0 - (G @ self.weights.T) / J[None, :], axis=1)

    def records(self) -> list[dict[str, float]]:
        return [{o: float(v) for o, v in zip(self.objectives, row)} for row in self.F]

    def details(self) -> list[dict[str, Any]]:
        out = []
        for t, pt in zip(self.weights, self.points):
            out.append(
                {
                    "weights": [float(x) for x in t],
                    "multipliers": pt.multipliers,
                    "kkt_residual": pt.kkt_residual,
                    "duality_gap": pt.duality_gap,
                    "method": pt.method,
                    "actuator_force_rms": {a: float(np.sqrt(self.worst * pt.variances[FORCE_OUTPUT[a]])) for a in self.actuators},
                    "constraint_rms_worst_point": {k: float(np.sqrt(self.worst * pt.variances[k])) for k in self.bounds if not k.startswith("actuator")},
                }
            )
        return out


def _objective_source(name: str, p: LQPlant) -> str:
    if name not in p.C:
        raise InputError("objective", name, "be an RMS output the LQ limit can weight (" + ", ".join(sorted(k for k in p.C if not k.startswith("actuator"))) + ")")
    return name


def limit_front(
    study: Study,
    actuators: Sequence[str] = ("mount",),
    budget: float | dict[str, float] | None = None,
    passive: Front | None = None,
    weights: int = 41,
) -> LimitFront:
    """The limit front of ``study`` for the given actuators (see the module docstring).

    Parameters
    ----------
    study : Study
        A suspended-motor study under white road velocity.
    actuators : sequence of str
        ``("mount",)`` or ``("mount", "suspension")``.
    budget : float or dict, optional
        RMS force bound per actuator (N, at every operating point); a float applies to every
        actuator. Default: the largest RMS ``mount_force`` among ``passive``'s designs.
    passive : Front, optional
        The passive front (for the default budget).
    weights : int
        Weight vectors per simplex edge (see :func:`simplex_weights`).
    """
    car = study.car
    if car.motor != "suspended":
        raise InputError("car.motor", car.motor, "be 'suspended' for the mount's limit front")
    problem = QuarterCarProblem(study)
    spectrum = problem._spectrum
    ratios, w = problem._ratios, problem._weights
    wmean, worst = float(np.sum(w * ratios)), float(np.max(ratios))
    needed = set(study.objectives)
    bounds: dict[str, float] = {}
    not_applied: dict[str, str] = {}
    for c in study.constraints:
        if c.metric == "mount_sag":
            not_applied[c.name] = "static mount deflection: does not apply to a force actuator (the limit assumes a static support of the motor's weight that adds no dynamic stiffness)"
            continue
        if c.metric == "dynamic_load_ratio":
            out, rms_max = "contact_force", c.limit * float(car.static_load) / c.sigma
        else:
            out, rms_max = c.metric, c.limit / c.sigma
        bounds[out] = min(bounds.get(out, np.inf), rms_max**2 / worst)
        needed.add(out)
    needed.add("motor_rattle")
    # the actuator replaces the whole mount, whatever its layout: the plant has no mount link (and no
    # mount-internal states) — any passive layout is one causal LTI feedback the limit bounds
    lim_car = car.kelvin_voigt().with_(k3=0.0, c3=0.0)
    p = plant(lim_car, actuators, sorted(needed))
    for o in study.objectives:
        _objective_source(o, p)
    if "motor_rattle" not in bounds:
        raise InputError("constraints", [c.name for c in study.constraints], "bound motor_rattle (the rattle space) for a mount limit")
    if budget is None:
        if passive is None or passive.empty:
            raise InputError("budget", None, "be given when there is no passive front to take it from")
        Xp = passive.X
        pc = problem.car_for(Xp)
        var = exact_variance(pc, spectrum, ["mount_force"])["mount_force"]
        budget = float(np.sqrt(worst * np.max(var)))
    budgets = {a: float(budget[a] if isinstance(budget, dict) else budget) for a in p.actuators}
    for a, b in budgets.items():
        if not b > 0 or not np.isfinite(b):
            raise InputError(f"budget for {a}", b, "be a finite RMS force > 0 N")
        bounds[FORCE_OUTPUT[a]] = b**2 / worst
    nominal = exact_variance(car, spectrum, list(study.objectives))
    scales = np.array([np.sqrt(wmean * float(np.ravel(nominal[o])[0])) for o in study.objectives])
    W = simplex_weights(len(study.objectives), weights)
    # sweep outwards from the middle weight, each solve warm-started from the multipliers of the
    # nearest weight already solved (a cold start at an extreme weight, where one objective has no
    # weight, converges poorly; with three objectives the index neighbour need not be the nearest).
    # Where Newton stalls above the tolerance, the next two nearest solved points' multipliers and a
    # cold start are tried before giving up.
    solved: dict[int, ConstrainedLQ] = {}
    mid = len(W) // 2
    for k in [*range(mid, len(W)), *range(mid - 1, -1, -1)]:
        t = W[k]
        ow = {o: float(t[j]) * wmean / scales[j] ** 2 for j, o in enumerate(study.objectives)}
        near = sorted(solved, key=lambda i: float(np.sum((W[i] - t) ** 2)))
        starts: list[Mapping[str, float] | None] = [solved[i].multipliers for i in near[:3]] + [None]
        best: ConstrainedLQ | None = None
        for start in starts:
            r = solve_constrained(p, spectrum, ow, bounds, start=start)
            if best is None or (r.converged, -r.kkt_residual) > (best.converged, -best.kkt_residual):
                best = r
            if r.converged:
                break
        assert best is not None
        if not best.converged:
            raise MounttuneError(
                f"limit front: the dual solve did not converge at weights {[float(x) for x in t]} "
                f"(KKT residual {best.kkt_residual:.2e}, duality gap {best.duality_gap:.2e}, largest bound violation "
                f"{best.max_violation:.2e} after {best.iterations} iterations, from {len(starts)} starts)"
            )
        solved[k] = best
    pts = [solved[k] for k in range(len(W))]
    F = np.array([[np.sqrt(wmean * r.variances[o]) for o in study.objectives] for r in pts])
    method = (
        "exact: LQ state feedback (Riccati) with the variance bounds by Lagrange multipliers "
        "(monotone dual Newton to |var/b − 1| ≤ 1e-10, or certified: every bound met to 1e-9 and duality gap ≤ 1e-6 "
        "of the cost; where it stalls, restarted from the multipliers of the same program solved as an SDP — "
        f"each point's method in its details); actuator RMS force bounded (budget, N): {budgets}; "
        "no force penalty"
    )
    return LimitFront(tuple(study.objectives), tuple(p.actuators), W, F, tuple(pts), bounds, budgets, not_applied, scales, wmean, worst, method, p)


# ----- comparison with a passive front --------------------------------------------------------------
@dataclass(frozen=True)
class LimitComparison:
    """Hypervolumes (product of the objectives' units) with the same reference point, and per
    passive design the distance to the limit in each objective (percent of the design's value).

    ``limit_hv`` is bracketed: ``limit_hv_reachable`` (points on chords between computed points,
    all reachable) ≤ true ≤ ``limit_hv_bound`` (the tangent lines); with more than two objectives
    only the computed points' hypervolume is known (``limit_hv_bound`` None).
    ``distance_pct[i, j]``: how much lower objective j can be on the limit with the other objectives
    no worse than design i's, bracketed by ``distance_pct_low`` (chords) and ``distance_pct_high``
    (tangents); two objectives only.
    """

    reference_point: Array
    passive_hv: float
    limit_hv_reachable: float
    limit_hv_bound: float | None
    distance_pct_low: Array | None
    distance_pct_high: Array | None

    @property
    def fraction(self) -> float:
        """Passive hypervolume / limit hypervolume (the reachable-chord value: an upper estimate)."""
        return self.passive_hv / self.limit_hv_reachable if self.limit_hv_reachable > 0 else float("nan")

    @property
    def fraction_bracket(self) -> tuple[float, float]:
        hi = self.fraction
        lo = self.passive_hv / self.limit_hv_bound if self.limit_hv_bound else float("nan")
        return lo, hi


def compare_with_limit(lim: LimitFront, passive_F: Array, reference_point: Array, samples: int = 25) -> LimitComparison:
    """Hypervolume fraction and per-design distances of a passive front against a limit front."""
    ref = np.asarray(reference_point, dtype=float)
    Fp = np.atleast_2d(np.asarray(passive_F, dtype=float))
    hv_p = hypervolume(Fp, ref) if Fp.size else 0.0
    m = len(lim.objectives)
    S = lim.ms / lim.scales**2  # scaled mean squares, sorted by weight on objective 0 (t from 0 to 1)
    if m != 2:
        return LimitComparison(ref, hv_p, hypervolume(lim.F, ref), None, None, None)
    order = np.argsort(S[:, 0])
    S = S[order]
    # chords (reachable by convexity) sampled in mean-square space
    u = np.linspace(0.0, 1.0, samples)[:, None]
    chord = np.concatenate([S[i] * (1 - u) + S[i + 1] * u for i in range(len(S) - 1)] + [S[-1:]])
    to_rms = lambda G: np.sqrt(G) * lim.scales  # noqa: E731
    hv_in = hypervolume(to_rms(chord), ref)
    # outer polygon in the sorted order: vertex between sorted neighbours = intersection of their lines
    Wt, J = lim.weights[order], lim.optimal_costs[order]
    V = []
    for k in range(len(S) - 1):
        M = np.array([Wt[k], Wt[k + 1]])
        try:
            v = np.linalg.solve(M, [J[k], J[k + 1]])
        except np.linalg.LinAlgError:
            v = np.minimum(S[k], S[k + 1])
        # the vertex lies in the box spanned by the two points; clip rounding
        v = np.clip(v, np.minimum(S[k], S[k + 1]), np.maximum(S[k], S[k + 1]))
        V.append(v)
    Varr = np.asarray(V)
    corners = []
    for k in range(len(S) - 1):
        a, v, b = S[k], Varr[k], S[k + 1]  # a: smaller s0, larger s1
        corners.append([a[0], v[1]])
        corners.append([v[0], b[1]])
    hv_out = hypervolume(to_rms(np.concatenate([S, np.asarray(corners)])), ref)
    # per-design distances: best objective j on the limit with the other no worse
    G = Fp**2 / lim.scales**2
    outer = np.empty((2 * len(S) - 1, 2))
    outer[0::2] = S
    outer[1::2] = Varr
    low = np.empty_like(Fp)
    high = np.empty_like(Fp)
    for j in range(2):
        o = 1 - j
        for poly, dest in ((chord, low), (outer, high)):
            # poly sorted by s0 ascending ⇒ s1 descending; best s_j subject to s_o ≤ G[:, o]
            ordr = np.argsort(poly[:, o])
            xo, xj = poly[ordr, o], poly[ordr, j]
            best = np.interp(G[:, o], xo, xj, left=np.nan, right=xj[-1])
            # below the limit's smallest s_o: no limit design is as good in objective o
            best = np.where(G[:, o] < xo[0], np.nan, best)
            with np.errstate(invalid="ignore"):
                dest[:, j] = 100.0 * (1.0 - np.sqrt(best) * lim.scales[j] / Fp[:, j])
    return LimitComparison(ref, hv_p, hv_in, hv_out, low, high)
