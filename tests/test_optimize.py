"""Optimisers against analytic anchors and against each other.

Analytic anchor: the H2-optimal tuned-mass damper on an undamped primary under white-noise *force*
excitation, minimising the RMS *displacement* of the primary mass (Warburton, "Optimum absorber
parameters for various combinations of response and excitation parameters", Earthquake Eng.
Struct. Dyn. 10 (1982) 381–401, Table I, random force / displacement case):

    f_opt = sqrt(1 + μ/2) / (1 + μ),    ζ_opt = sqrt( μ (1 + 3μ/4) / (4 (1 + μ)(1 + μ/2)) ).

The network can only be driven through the road, so the white force is applied through a damper c0
from the road to the primary (force c0·ẋ0, white when the road velocity is white). That damper
also damps the primary, by ζ0 = c0 / (2√(k1 m1)) = 1e-7, which moves the optimum by O(ζ0)
(Warburton & Ayorinde 1980: the shift is first order in the primary damping) — far below the
tolerances used here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest

from mounttune.network import Network, Output, Term
from mounttune.objectives import Evaluation
from mounttune.optimize import optimize
from mounttune.optimize.ipopt import h2_integral_casadi, transfer_with_flags
from mounttune.polynomials import h2_integral
from mounttune.study import Variable, load_study
from mounttune.objectives import QuarterCarProblem
from pathlib import Path

MU = 0.05
F_OPT = math.sqrt(1 + MU / 2) / (1 + MU)
Z_OPT = math.sqrt(MU * (1 + 3 * MU / 4) / (4 * (1 + MU) * (1 + MU / 2)))
ZETA0 = 1e-7
DEFAULT = Path(__file__).resolve().parents[1] / "studies" / "default.toml"


def tmd_network(f: Any, zeta: Any) -> tuple[Network, list[Output]]:
    """Primary m1 = 1 kg, k1 = 1 N/m (ω1 = 1 rad/s) to fixed ground; absorber m2 = μ·m1."""
    m1, k1, m2 = 1.0, 1.0, MU
    k2 = m2 * f * f
    c2 = 2.0 * zeta * m2 * f
    net = Network()
    net.coordinate("x1", m1).coordinate("x2", m2)
    net.spring("primary", "x1", {}, k1)  # {} is the fixed ground
    net.damper("drive", "x1", "road", 2 * ZETA0 * math.sqrt(k1 * m1))
    net.spring("absorber_spring", "x1", "x2", k2)
    net.damper("absorber_damper", "x1", "x2", c2)
    return net, [Output("x1", "m", (Term({"x1": 1.0}, 0),))]


@dataclass
class TMDProblem:
    """RMS primary displacement (arbitrary scale) over tuning ratio f and absorber damping ratio ζ."""

    variables: tuple[Variable, ...] = (Variable("f", 0.85, 1.05, "linear"), Variable("zeta", 0.03, 0.4, "log"))
    objectives: tuple[str, ...] = ("x1",)
    constraint_names: tuple[str, ...] = ()
    limits: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def evaluate(self, X: np.ndarray) -> Evaluation:
        X = np.atleast_2d(X)
        net, outs = tmd_network(X[:, 0], X[:, 1])
        tr = net.transfer(outs)
        var = h2_integral(tr.velocity_numerator("x1").dense(), tr.den.dense())
        return Evaluation(np.sqrt(var)[:, None], np.zeros((X.shape[0], 0)))

    def symbolic(self, x: Any) -> tuple[list[Any], list[Any]]:
        net, outs = tmd_network(x[0], x[1])
        tr = transfer_with_flags(net, outs, {"x1": True})
        num = tr.velocity_numerator("x1")
        return [h2_integral_casadi(list(num.c), list(tr.den.c)) ** 0.5], []


def test_tmd_grid_recovers_warburton() -> None:
    front = optimize(TMDProblem(), "grid", {"points": 801})
    f, z = front.X[0]
    # grid spacing: 0.2/800 = 2.5e-4 in f (2.6e-4 relative); ζ log step (ln 13.3)/800 = 0.32 %
    assert f == pytest.approx(F_OPT, abs=2.5e-4)
    assert z == pytest.approx(Z_OPT, rel=3.3e-3)


def test_tmd_ipopt_recovers_warburton() -> None:
    front = optimize(TMDProblem(), "ipopt", {"points": 2, "coarse": 10})
    f, z = front.X[0]
    assert front.status == ("Solve_Succeeded",)
    # exact derivatives, tol 1e-10: the optimum to ~1e-6 (square root of the objective's flatness);
    # the ζ0 = 1e-7 drive damping shifts it by O(1e-7)
    assert f == pytest.approx(F_OPT, rel=2e-6)
    assert z == pytest.approx(Z_OPT, rel=2e-5)


def test_casadi_h2_equals_numpy_h2_on_the_quarter_car() -> None:
    """The symbolic objectives agree with the numeric ones (same recursion; rounding only)."""
    import casadi as ca

    p = QuarterCarProblem(load_study(DEFAULT))
    x = ca.SX.sym("x", 2)
    F, C = p.symbolic(x)
    fun = ca.Function("f", [x], [ca.vertcat(*F, *C)])
    X = np.array([[1e4, 50.0], [32000.0, 1000.0], [4e5, 8000.0]])
    ev = p.evaluate(X)
    for i in range(3):
        np.testing.assert_allclose(np.array(fun(X[i])).ravel(), np.r_[ev.F[i], ev.C[i]], rtol=1e-11)


@pytest.fixture(scope="module")
def default_fronts() -> dict[str, Any]:
    p = QuarterCarProblem(load_study(DEFAULT))
    return {"grid": optimize(p, "grid", {"points": 500}), "ipopt": optimize(p, "ipopt", {"points": 30}), "problem": p}


def test_ipopt_points_lie_on_the_grid_front(default_fronts: dict[str, Any]) -> None:
    grid, ip = default_fronts["grid"], default_fronts["ipopt"]
    assert len(ip) == 30 and set(ip.status) == {"Solve_Succeeded"}
    G = grid.F
    for f1, f2 in ip.F:
        # no grid design beats an IPOPT point by more than rounding (1e-9 relative) in both objectives
        assert not np.any((G[:, 0] < f1 * (1 - 1e-9)) & (G[:, 1] < f2 * (1 - 1e-9)))
        # and the grid front's staircase at f1 is within 0.2 % of f2: the grid's spacing in k3 and
        # c3 (log steps of 0.9 % and 1.4 %) moves an objective by at most ~0.1 % near the front
        left = G[G[:, 0] <= f1 * (1 + 2e-3), 1]
        assert left.size and left.min() <= f2 * (1 + 2e-3)


def test_ipopt_front_feasible_and_spans_grid_front(default_fronts: dict[str, Any]) -> None:
    grid, ip, p = default_fronts["grid"], default_fronts["ipopt"], default_fronts["problem"]
    assert np.all(ip.C <= p.limits)
    # the anchors are the exact single-objective optima: at least as good as the grid's
    assert ip.F[0, 0] <= grid.F[:, 0].min() * (1 + 1e-9)
    assert ip.F[-1, 1] <= grid.F[:, 1].min() * (1 + 1e-9)


def test_grid_same_seed_same_front() -> None:
    p = QuarterCarProblem(load_study(DEFAULT))
    a = optimize(p, "grid", {"points": 50}, seed=3)
    b = optimize(p, "grid", {"points": 50}, seed=3)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F)
