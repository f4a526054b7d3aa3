"""``ipopt``: an epsilon-constraint sweep with casadi + IPOPT on exact derivatives of the exact RMS.

The transfer polynomials of the network are formed with casadi symbols as coefficients (the same
:meth:`Network.transfer <mounttune.models.network.Network.transfer>` cofactor code, whose stationarity test
is taken from a numeric nominal design) and the H2 integral is the same Åström recursion as
:func:`mounttune.metrics.exact.h2_integral`, written with casadi operations. IPOPT therefore sees the
exact RMS and its exact first and second derivatives (casadi's algorithmic differentiation).

With two objectives f1, f2 the sweep is

1. anchors from a coarse grid (``coarse`` points per variable, vectorised numeric evaluation):
   the feasible designs best in f1 and in f2 start ``min f1`` and ``min f2``;
2. ``points`` − 2 interior points: ``min log f1  s.t.  log f2 ≤ ε``, ε uniform between the anchors'
   log f2, each warm-started from the previous solution (the front is traced from the f1 end).

Variables are scaled to [0, 1] (geometric for log-scale variables), objectives enter as logarithms
and constraints as (value − limit)/|limit| ≤ 0, so that every quantity IPOPT sees is of order one.
Every point keeps IPOPT's return status; the reported objectives are re-evaluated numerically.

Worst-of-wheels and worst-of-operating-points metrics (an entry of ``problem.symbolic`` given as a
list of smooth pieces, :mod:`mounttune.optimizers.contract`) enter as an epigraph, never as a
maximum with its kink: each piece of a constraint is a constraint; an objective with several pieces
is minimised as a free extra variable t with every ``log f_i ≤ t``; the ε-constraint bounds every
piece of ``log f2``. A problem with ``symbolic_type = "MX"`` (the whole vehicle: Kronecker
Lyapunov solve and matrix exponential, :mod:`mounttune.metrics.vehicle_symbolic`) is built on
casadi's matrix graph with exact first derivatives and a limited-memory (L-BFGS) Hessian; the
quarter car's scalar SX graph keeps IPOPT's exact Hessian.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..errors import InputError
from .constraints import normalised_constraints
from .contract import (
    Optimizer,
    Problem,
    Progress,
    Settings,
    symbolic_pieces,
    symbolic_type,
)
from .front import Candidates, Front, Provenance, violation
from .grid import check_grid_size, grid_designs, require_finite

__all__ = ["BACKOFF", "CONVERGED", "IpoptSettings", "MAX_PIECES", "MAX_POINTS", "OPTIMIZER", "run"]

BACKOFF = 1e-9  # normalised constraint back-off, (value − limit)/|limit|
# IPOPT's statuses of a converged solve: the full tolerance, or its acceptable level (tolerances met
# to acceptable_tol over several iterations); which of the two a near-degenerate point ends with can
# depend on the BLAS's last bits, so callers and tests judge a point by its values and feasibility
CONVERGED = frozenset({"Solve_Succeeded", "Solved_To_Acceptable_Level"})
MAX_POINTS = 1000  # one IPOPT solve per front point (up to max_iter iterations each): bounds the sweep
# Pieces of one objective (epigraph constraints). A worst-wheel objective over P operating points
# has 4^P; building the vehicle's casadi expressions and one solver took 12 s for 4096 pieces
# (6 points: 8.2 s expressions, 3.8 s nlpsol) and 41 s for 16384 (7 points), ~2.5-3 ms a piece,
# x4 per added point (2-core machine shared with a test run; the sweep builds two solvers). 4096 keeps the setup within the cost of a few
# IPOPT iterations (~1.5-2.5 s each on the vehicle) and stops the 4^P growth before it costs minutes.
MAX_PIECES = 4096


@dataclass(frozen=True)
class IpoptSettings(Settings):
    """``points`` on the front (≥ 2; one with a single objective), IPOPT's ``tol`` and ``max_iter``
    per solve, ``coarse`` grid points per variable for the anchors' starting points."""

    optimizer: ClassVar[str] = "ipopt"
    points: int = field(default=50, metadata={"minimum": 2})
    tol: float = 1e-10
    max_iter: int = 300
    coarse: int = 40

    def check_size(self, n_variables: int, names: Mapping[str, str] | None = None) -> int:
        """Designs of the coarse anchor grid (``coarse**v``); :class:`InputError` if it is too large or
        ``points`` exceeds :data:`MAX_POINTS`, naming the field by ``names`` (default ``optimizer.ipopt.<field>``)."""
        names = names or {}
        if self.points > MAX_POINTS:
            field_ = names.get("points", "optimizer.ipopt.points")
            raise InputError(field_, self.points, f"be at most {MAX_POINTS} (one IPOPT solve per front point)")
        return check_grid_size(self.coarse, n_variables, names.get("coarse", "optimizer.ipopt.coarse"))


# ----- the sweep -----------------------------------------------------------------------------------
def run(problem: Problem, settings: IpoptSettings, seed: int | None = None, progress: Progress | None = None) -> Front:
    """Epsilon-constraint front with IPOPT; ``progress(point, points)`` per front point; see the module docstring."""
    t0 = time.perf_counter()
    m = len(problem.objectives)
    if m > 2:
        raise InputError("optimizer", "ipopt", f"be used with one or two objectives (the study has {m}); use grid or optuna")
    settings.check_size(len(problem.variables))
    check_pieces = getattr(problem, "check_pieces", None)  # the vehicle's 4^P objective pieces, before any work
    if check_pieces is not None:
        check_pieces(MAX_PIECES, "ipopt")
    import casadi as ca

    points = settings.points if m == 2 else 1
    tol, max_iter, coarse = settings.tol, settings.max_iter, settings.coarse
    v = len(problem.variables)

    # coarse grid for the anchors' starting points, evaluated before any solver is built
    limits = np.asarray(problem.limits, dtype=float)
    Xc = grid_designs(problem, coarse, "optimizer.ipopt.coarse")
    ev = problem.evaluate(Xc)
    require_finite(problem, ev.F, f"the coarse {coarse}**{v} anchor grid")  # IPOPT would fail on every point
    evaluations = Xc.shape[0]
    feas = np.all(np.isfinite(ev.F), axis=1) & (violation(ev.C, limits) == 0)
    pool = np.flatnonzero(feas) if feas.any() else np.argsort(violation(ev.C, limits))[:1]
    Zc = np.stack([var.to_unit(Xc[:, j]) for j, var in enumerate(problem.variables)], axis=1)

    kind = symbolic_type(problem)
    sym: Any = ca.MX if kind == "MX" else ca.SX
    z: Any = sym.sym("z", v)
    xs = []
    for j, var in enumerate(problem.variables):
        if var.log:
            xs.append(ca.exp(math.log(var.low) + z[j] * math.log(var.high / var.low)))
        else:
            xs.append(var.low + (var.high - var.low) * z[j])
    F, C = problem.symbolic(ca.vertcat(*xs))
    # epigraph of the pieces (contract): every piece of a constraint ≤ its limit
    cons_pieces = [symbolic_pieces(c) for c in C]
    gcons = [g for ps, lim in zip(cons_pieces, limits) for g in normalised_constraints(ps, [lim] * len(ps))]
    logf = [[ca.log(f) for f in symbolic_pieces(fk)] for fk in F]
    opts: dict[str, Any] = {
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.tol": tol,
        "ipopt.max_iter": max_iter,
        "ipopt.acceptable_tol": 1e-8,
        # IPOPT relaxes bounds by 1e-8 by default: a front point would then break a constraint by
        # ~1e-8 relative and be reported infeasible. No relaxation, and a 1e-9 back-off instead.
        "ipopt.bound_relax_factor": 0.0,
        "ipopt.constr_viol_tol": 1e-10,
    }
    if kind == "MX":
        # exact second derivatives through the matrix graph's linear solves cost more than the
        # iterations they save: a limited-memory (L-BFGS) Hessian on exact gradients
        opts["ipopt.hessian_approximation"] = "limited-memory"
    eps_cons = logf[1] if m == 2 else []  # ε-constraint on f2: every piece of log f2 ≤ ε

    def nlp(k: int) -> tuple[Any, int]:
        """Solver of ``min log f_k`` (epigraph variable t when f_k has several pieces) and its extra variables."""
        if len(logf[k]) == 1:
            return ca.nlpsol(f"front{k}", "ipopt", {"x": z, "f": logf[k][0], "g": ca.vertcat(*gcons, *eps_cons)}, opts), 0
        t: Any = sym.sym("t")
        epi = [lf - t for lf in logf[k]]  # log f_k,i ≤ t
        g = ca.vertcat(*gcons, *eps_cons, *epi)
        return ca.nlpsol(f"front{k}", "ipopt", {"x": ca.vertcat(z, t), "f": t, "g": g}, opts), 1

    solvers = [nlp(k) for k in range(m)]
    ncons = len(gcons)

    def solve(k: int, z0: np.ndarray, eps: float) -> tuple[np.ndarray, str]:
        nonlocal evaluations
        solver, extra = solvers[k]
        ubg = [-BACKOFF] * ncons + ([eps] * len(eps_cons)) + [0.0] * (len(logf[k]) if extra else 0)
        x0, lbx, ubx = list(z0), [0.0] * v, [1.0] * v
        if extra:  # t starts at the largest piece of log f_k at z0 (the numeric value), is free
            x0.append(math.log(_objectives(problem, z0)[k]))
            lbx.append(-np.inf)
            ubx.append(np.inf)
        sol = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=-np.inf, ubg=ubg)
        st = solver.stats()
        evaluations += int(st.get("iter_count", 0)) + 1
        status = str(st.get("return_status", "unknown"))
        return np.clip(np.asarray(sol["x"]).ravel()[:v], 0.0, 1.0), status

    Zs: list[np.ndarray] = []
    status: list[str] = []
    za, sa = solve(0, Zc[pool[np.argmin(ev.F[pool, 0])]], np.inf)
    Zs.append(za)
    status.append(sa)
    if m == 2:
        zb, sb = solve(1, Zc[pool[np.argmin(ev.F[pool, 1])]], np.inf)
        # lexicographic end: best f1 with f2 at its minimum (avoids a weakly dominated anchor)
        fb = _objectives(problem, zb)
        zb, sb = solve(0, zb, math.log(fb[1]) + 1e-12)
        e_hi = math.log(_objectives(problem, za)[1])
        e_lo = math.log(_objectives(problem, zb)[1])
        z_prev = za
        for i, eps in enumerate(np.linspace(e_hi, e_lo, points)[1:-1]):
            z_prev, s = solve(0, z_prev, float(eps))
            Zs.append(z_prev)
            status.append(s)
            if progress is not None:
                progress(i + 2, points)
        Zs.append(zb)
        status.append(sb)
    Z = np.array(Zs)
    X = np.stack([var.from_unit(Z[:, j]) for j, var in enumerate(problem.variables)], axis=1)
    evf = problem.evaluate(X)
    evaluations += X.shape[0]
    prov = Provenance(
        "ipopt",
        {"points": points, "tol": tol, "max_iter": max_iter, "coarse": coarse},
        seed,
        evaluations,
        time.perf_counter() - t0,
        f"epsilon-constraint sweep, exact H2 derivatives (casadi {ca.__version__}); coarse grid {coarse}^{v} for anchors",  # type: ignore[attr-defined]
    )
    cand = Candidates(X, evf.F, evf.C, tuple(status))
    return Front.from_candidates([var.name for var in problem.variables], problem.objectives, problem.constraint_names, limits, cand, prov)


OPTIMIZER = Optimizer("ipopt", IpoptSettings, run)


def _objectives(problem: Problem, z: np.ndarray) -> np.ndarray:
    x = np.array([[var.from_unit(z[j]) for j, var in enumerate(problem.variables)]])
    return problem.evaluate(x).F[0]
