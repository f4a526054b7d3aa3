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
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.metrics.exact import h2_integral, h2_integral_casadi
from mounttune.models.network import Network, Output, Term
from mounttune.optimize import optimize
from mounttune.optimize.contract import Evaluation, Variable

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
        tr = net.transfer(outs, stationary={"x1": True})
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


# ----- optuna --------------------------------------------------------------------------------------
OPTUNA = {"trials": 120, "sampler": "nsga2", "population": 20, "batch": 20}


def test_optuna_interrupted_and_rerun_keeps_earlier_trials(tmp_path: Path) -> None:
    from mounttune.optimize.optuna import run_optuna

    p = QuarterCarProblem(load_study(DEFAULT))
    first = run_optuna(p, OPTUNA, seed=5, results_dir=tmp_path, study_name="t", stop_after=60)  # "interrupted"
    assert len(first.candidates) == 60 and (tmp_path / "optuna.journal").is_file()
    second = run_optuna(p, OPTUNA, seed=5, results_dir=tmp_path, study_name="t")
    assert len(second.candidates) == 120  # only the missing 60 were run
    assert np.array_equal(second.candidates.X[:60], first.candidates.X)  # earlier trials kept as they were
    assert np.array_equal(second.candidates.F[:60], first.candidates.F)
    assert "60 completed trials found" in second.provenance.notes
    third = run_optuna(p, OPTUNA, seed=5, results_dir=tmp_path, study_name="t")
    assert len(third.candidates) == 120  # complete: nothing re-run
    # constraint values round-trip through optuna's normalised storage (rounding only)
    ev = p.evaluate(second.candidates.X)
    np.testing.assert_allclose(second.candidates.C, ev.C, rtol=1e-12)
    np.testing.assert_allclose(second.candidates.F, ev.F, rtol=1e-15)


def test_optuna_same_seed_same_front(tmp_path: Path) -> None:
    p = QuarterCarProblem(load_study(DEFAULT))
    a = optimize(p, "optuna", OPTUNA, seed=2, results_dir=tmp_path / "a", study_name="s")
    b = optimize(p, "optuna", OPTUNA, seed=2, results_dir=tmp_path / "b", study_name="s")
    c = optimize(p, "optuna", OPTUNA, seed=3, results_dir=tmp_path / "c", study_name="s")
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F)
    assert not np.array_equal(a.candidates.X, c.candidates.X)
    assert np.all(a.C <= p.limits)


def test_optuna_front_close_to_grid(tmp_path: Path, default_fronts: dict[str, Any]) -> None:
    """500 NSGA-II trials reach ≥ 95 % of the grid front's hypervolume (measured 97–98 %)."""
    from mounttune.optimize.pareto import default_reference_point, hypervolume

    p = default_fronts["problem"]
    grid = default_fronts["grid"]
    o = optimize(p, "optuna", {"trials": 500, "population": 25, "batch": 25}, seed=1, results_dir=tmp_path, study_name="h")
    ref = default_reference_point(grid.F)
    assert hypervolume(o.F, ref) >= 0.95 * hypervolume(grid.F, ref)


def _pg_bin() -> Path | None:
    import glob
    import shutil

    found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if found:
        return Path(found[-1]).parent
    which = shutil.which("initdb")
    return Path(which).parent if which else None


@pytest.fixture(scope="module")
def postgres_url(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """A throwaway PostgreSQL cluster on a Unix socket (run as the postgres user when we are root)."""
    import os
    import pwd
    import shutil
    import subprocess

    bindir = _pg_bin()
    if bindir is None:
        pytest.skip("PostgreSQL server binaries (initdb, pg_ctl) are not installed")
    pytest.importorskip("psycopg2", reason="psycopg2 (test extra) is not installed")
    root = Path("/tmp") / f"mt-pg-{os.getpid()}"  # short: Unix socket paths are limited to 107 bytes
    shutil.rmtree(root, ignore_errors=True)
    data, sock = root / "data", root / "sock"
    sock.mkdir(parents=True)
    prefix: list[str] = []
    if os.geteuid() == 0:
        pw = pwd.getpwnam("postgres")
        for d in (root, sock):
            os.chown(d, pw.pw_uid, pw.pw_gid)
        prefix = ["runuser", "-u", "postgres", "--"]
    port = 20000 + os.getpid() % 20000
    subprocess.run(prefix + [str(bindir / "initdb"), "-D", str(data), "-A", "trust", "-U", "postgres"], check=True, capture_output=True)
    opts = f"-p {port} -k {sock} -c listen_addresses=''"
    subprocess.run(prefix + [str(bindir / "pg_ctl"), "-D", str(data), "-o", opts, "-w", "-l", str(root / "log"), "start"], check=True, capture_output=True)
    try:
        yield f"postgresql+psycopg2://postgres@/postgres?host={sock}&port={port}"
    finally:
        subprocess.run(prefix + [str(bindir / "pg_ctl"), "-D", str(data), "-m", "immediate", "stop"], capture_output=True)
        shutil.rmtree(root, ignore_errors=True)


def test_optuna_postgres_storage_continues(postgres_url: str) -> None:
    from mounttune.optimize.optuna import run_optuna

    p = QuarterCarProblem(load_study(DEFAULT))
    settings = {"trials": 40, "population": 10, "batch": 10}
    first = run_optuna(p, settings, seed=1, storage=postgres_url, study_name="pg", stop_after=20)
    second = run_optuna(p, settings, seed=1, storage=postgres_url, study_name="pg")
    assert len(first.candidates) == 20 and len(second.candidates) == 40
    assert np.array_equal(second.candidates.X[:20], first.candidates.X)
    assert second.provenance.settings["storage"].startswith("postgresql")


def test_optuna_bad_storage_is_a_user_error() -> None:
    from mounttune.errors import InputError

    p = QuarterCarProblem(load_study(DEFAULT))
    with pytest.raises(InputError, match="--storage must be a reachable optuna storage"):
        optimize(p, "optuna", {"trials": 2}, storage="nosuchdb://x")


# ----- scipy ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("method,rtol", [("differential_evolution", 1e-8), ("SLSQP", 1e-6), ("Nelder-Mead", 1e-5)])
def test_scipy_single_objective_matches_ipopt_anchor(default_fronts: dict[str, Any], method: str, rtol: float) -> None:
    """min RMS contact force: scipy equals IPOPT's exact anchor (DE converges to tol; local methods
    stop at their own tolerances: SLSQP ~1e-6, the penalised Nelder–Mead ~1e-5 relative in f)."""
    p, ip = default_fronts["problem"], default_fronts["ipopt"]
    f = optimize(p, "scipy", {"method": method, "objective": "contact_force"}, seed=1)
    assert len(f) == 1 and np.all(f.C <= p.limits)
    assert f.F[0, 0] == pytest.approx(ip.F[0, 0], rel=rtol)
    assert f.F[0, 0] >= ip.F[0, 0] * (1 - 1e-9)  # cannot beat the exact optimum


def test_scipy_weighted_sum_lies_on_the_front(default_fronts: dict[str, Any]) -> None:
    p, grid = default_fronts["problem"], default_fronts["grid"]
    f = optimize(p, "scipy", {"weights": {"contact_force": 0.0015, "body_accel": 1.0}}, seed=1)
    w = np.array([0.0015, 1.0])
    # the weighted-sum optimum is at least as good as every grid front point in that sum
    assert f.F[0] @ w <= (grid.F @ w).min() * (1 + 1e-9)
    assert not np.any(np.all(grid.F < f.F[0] * (1 - 1e-9), axis=1))
    again = optimize(p, "scipy", {"weights": {"contact_force": 0.0015, "body_accel": 1.0}}, seed=1)
    assert np.array_equal(again.X, f.X)  # same seed, same result
