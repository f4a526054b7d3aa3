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

from mounttune.optimizers.ipopt import CONVERGED
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.errors import InputError
from mounttune.metrics.exact import h2_integral, h2_integral_casadi
from mounttune.models.network import Network, Output, Term
from mounttune.optimizers import optimize
from mounttune.optimizers.constraints import normalised_constraints
from mounttune.optimizers.contract import (
    Evaluation,
    Variable,
    optimizer_names,
)
from mounttune.optimizers.front import violation
from mounttune.optimizers.grid import GridSettings
from mounttune.optimizers.ipopt import IpoptSettings
from mounttune.optimizers.optuna import OptunaSettings
from mounttune.optimizers.scipy import ScipySettings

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
    assert len(front.status) == 1 and set(front.status) <= CONVERGED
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
    assert len(ip) == 30 and set(ip.status) <= CONVERGED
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


# ----- optuna --------------------------------------------------------------------------------------
OPTUNA = {"trials": 120, "sampler": "nsga2", "population": 20, "batch": 20}


def test_optuna_interrupted_and_rerun_keeps_earlier_trials(tmp_path: Path) -> None:
    p = QuarterCarProblem(load_study(DEFAULT))
    first = optimize(p, "optuna", OPTUNA, seed=5, results_dir=tmp_path, study_name="t", stop_after=60)  # "interrupted"
    assert len(first.candidates) == 60 and (tmp_path / "optuna.journal").is_file()
    second = optimize(p, "optuna", OPTUNA, seed=5, results_dir=tmp_path, study_name="t")
    assert len(second.candidates) == 120  # only the missing 60 were run
    assert np.array_equal(second.candidates.X[:60], first.candidates.X)  # earlier trials kept as they were
    assert np.array_equal(second.candidates.F[:60], first.candidates.F)
    assert "60 completed trials found" in second.provenance.notes
    third = optimize(p, "optuna", OPTUNA, seed=5, results_dir=tmp_path, study_name="t")
    assert len(third.candidates) == 120  # complete: nothing re-run
    # constraint values round-trip through optuna's normalised storage (rounding only)
    ev = p.evaluate(second.candidates.X)
    np.testing.assert_allclose(second.candidates.C, ev.C, rtol=1e-12)
    np.testing.assert_allclose(second.candidates.F, ev.F, rtol=1e-15)


def test_optuna_same_seed_same_trials_other_seed_other_trials(tmp_path: Path) -> None:
    """Determinism where the randomness is: NSGA-II's sampling. Same seed, fresh storage → every
    trial identical (not only the front); another seed → other trials, still feasible fronts."""
    p = QuarterCarProblem(load_study(DEFAULT))
    a = optimize(p, "optuna", OPTUNA, seed=2, results_dir=tmp_path / "a", study_name="s")
    b = optimize(p, "optuna", OPTUNA, seed=2, results_dir=tmp_path / "b", study_name="s")
    c = optimize(p, "optuna", OPTUNA, seed=3, results_dir=tmp_path / "c", study_name="s")
    assert np.array_equal(a.candidates.X, b.candidates.X) and np.array_equal(a.candidates.F, b.candidates.F)
    assert np.array_equal(a.X, b.X) and np.array_equal(a.F, b.F) and len(a) > 0
    assert len(c.candidates) == len(a.candidates)
    assert not np.any(np.all(np.isclose(c.candidates.X[:, None, :], a.candidates.X[None, :, :], rtol=0, atol=0), axis=2))
    assert np.all(a.C <= p.limits) and np.all(c.C <= p.limits)


def test_optuna_front_close_to_grid(tmp_path: Path, default_fronts: dict[str, Any]) -> None:
    """500 NSGA-II trials reach ≥ 95 % of the grid front's hypervolume (measured 97–98 %)."""
    from mounttune.optimizers.pareto import default_reference_point, hypervolume

    p = default_fronts["problem"]
    grid = default_fronts["grid"]
    o = optimize(p, "optuna", {"trials": 500, "population": 25, "batch": 25}, seed=1, results_dir=tmp_path, study_name="h")
    ref = default_reference_point(grid.F)
    assert hypervolume(o.F, ref) >= 0.95 * hypervolume(grid.F, ref)


def test_optuna_postgres_storage_continues(postgres_url: str) -> None:
    p = QuarterCarProblem(load_study(DEFAULT))
    settings = {"trials": 40, "population": 10, "batch": 10, "storage": postgres_url}
    first = optimize(p, "optuna", settings, seed=1, study_name="pg", stop_after=20)
    second = optimize(p, "optuna", settings, seed=1, study_name="pg")
    assert len(first.candidates) == 20 and len(second.candidates) == 40
    assert np.array_equal(second.candidates.X[:20], first.candidates.X)
    assert second.provenance.settings["storage"].startswith("postgresql")


def test_optuna_bad_storage_is_a_user_error_naming_it(tmp_path: Path) -> None:
    p = QuarterCarProblem(load_study(DEFAULT))
    with pytest.raises(InputError, match=r"optimizer.optuna.storage must be a reachable optuna storage .*got 'nosuchdb://x'"):
        optimize(p, "optuna", {"trials": 2, "storage": "nosuchdb://x"})
    # a journal that cannot be created: the error names the journal file, not "None"
    blocker = tmp_path / "results"
    blocker.write_text("a file where the results folder should be")
    with pytest.raises(InputError, match=r"optuna journal must be a reachable optuna storage \(FileExistsError.*results/optuna.journal'"):
        optimize(p, "optuna", {"trials": 2}, results_dir=blocker)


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


def test_scipy_differential_evolution_same_seed_same_result() -> None:
    """DE is the scipy method with randomness: the same seed repeats every evaluation; another seed
    evaluates other designs (and, converged to tol, reaches the same optimum to 1e-8)."""
    p = QuarterCarProblem(load_study(DEFAULT))
    s = {"method": "differential_evolution", "objective": "contact_force", "maxiter": 60}
    a, b, c = (optimize(p, "scipy", s, seed=k) for k in (4, 4, 5))
    assert np.array_equal(a.candidates.X, b.candidates.X) and np.array_equal(a.X, b.X)
    n = min(len(a.candidates), len(c.candidates))
    assert not np.array_equal(a.candidates.X[:n], c.candidates.X[:n])
    assert c.F[0, 0] == pytest.approx(a.F[0, 0], rel=1e-8)


def test_scipy_reports_progress() -> None:
    p = QuarterCarProblem(load_study(DEFAULT))
    calls: list[tuple[int, int]] = []
    f = optimize(p, "scipy", {"objective": "contact_force", "maxiter": 20}, seed=1, progress=lambda d, t: calls.append((d, t)))
    done = [d for d, _ in calls]
    assert len(calls) > 2 and done == sorted(done) and all(d <= t for d, t in calls)
    assert calls[-1] == (f.provenance.evaluations, f.provenance.evaluations)


# ----- the contract ------------------------------------------------------------------------------
def test_registry_lists_the_four_optimisers_and_rejects_others() -> None:
    assert optimizer_names() == ("grid", "ipopt", "optuna", "scipy")
    with pytest.raises(InputError, match=r"^optimizer must be one of grid, ipopt, optuna, scipy, got 'anneal'$"):
        optimize(TMDProblem(), "anneal", {})


def test_settings_defaults() -> None:
    assert GridSettings().points == 400
    assert IpoptSettings().as_dict() == {"points": 50, "tol": 1e-10, "max_iter": 300, "coarse": 40}
    assert (OptunaSettings().trials, OptunaSettings().sampler, OptunaSettings().population) == (2000, "nsga2", 50)
    assert ScipySettings().method == "differential_evolution"


BAD_SETTINGS = [
    (GridSettings, {"points": 1}, r"optimizer.grid.points must be an integer >= 2, got 1"),
    (GridSettings, {"points": 10.0}, r"optimizer.grid.points must be an integer, got 10.0"),
    (GridSettings, {"pts": 10}, r"optimizer.grid key must be one of points, got 'pts'"),
    (IpoptSettings, {"tol": -1e-8}, r"optimizer.ipopt.tol must be a number > 0, got -1e-08"),
    (IpoptSettings, {"max_iter": 0}, r"optimizer.ipopt.max_iter must be an integer >= 1, got 0"),
    (IpoptSettings, {"coarse": True}, r"optimizer.ipopt.coarse must be an integer, got True"),
    (OptunaSettings, {"sampler": "cmaes"}, r"optimizer.optuna.sampler must be one of nsga2, tpe, gp, got 'cmaes'"),
    (OptunaSettings, {"population": 1}, r"optimizer.optuna.population must be an integer >= 2, got 1"),
    (OptunaSettings, {"trials": 0}, r"optimizer.optuna.trials must be an integer >= 1, got 0"),
    (OptunaSettings, {"storage": 5}, r"optimizer.optuna.storage must be a string, got 5"),
    (ScipySettings, {"method": "BFGS"}, r"optimizer.scipy.method must be one of differential_evolution, .*got 'BFGS'"),
    (ScipySettings, {"weights": {"body_accel": -1.0}}, r"optimizer.scipy.weights.body_accel must be a number >= 0, got -1.0"),
    (ScipySettings, {"weights": [1.0]}, r"optimizer.scipy.weights must be a table"),
    (ScipySettings, {"objective": "body_accel", "weights": {"body_accel": 1.0}}, r"optimizer.scipy must give one of objective or weights"),
]


@pytest.mark.parametrize("cls,table,match", BAD_SETTINGS, ids=[f"{c.__name__}-{t}" for c, t, _ in BAD_SETTINGS])
def test_settings_reject_bad_values_naming_the_field(cls: type, table: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        cls.from_mapping(table)


def test_settings_validated_however_built() -> None:
    with pytest.raises(InputError, match=r"optimizer.grid.points must be an integer >= 2, got 1"):
        GridSettings(points=1)  # in code
    with pytest.raises(InputError, match=r"^--points must be an integer >= 2, got 1$"):
        GridSettings().replace({"points": "--points"}, points=1)  # an override, named as typed
    assert GridSettings().replace(points=7) == GridSettings(points=7)
    assert IpoptSettings.from_mapping({"tol": 1}).tol == 1.0 and isinstance(IpoptSettings.from_mapping({"tol": 1}).tol, float)
    with pytest.raises(InputError, match=r"optimizer.scipy.objective must be one of the study's objectives: contact_force, body_accel"):
        ScipySettings(objective="mount_force").check_objectives(("contact_force", "body_accel"))
    p = QuarterCarProblem(load_study(DEFAULT))
    with pytest.raises(InputError, match=r"optimizer.scipy.weights key must be one of the study's objectives"):
        optimize(p, "scipy", {"weights": {"mount_force": 1.0}})  # checked against the problem before running


def test_normalised_constraints_values() -> None:
    """G = (C − limit)/|limit|, by hand; a zero limit is scaled by 1; NaN (not applicable) → 0; ±inf kept."""
    C = np.array([[0.02, 0.5, np.nan, np.inf, -np.inf, 0.005, -2.0]])
    limits = np.array([0.01, 0.0, 1.0, 1.0, 1.0, 0.01, -1.0])
    G = normalised_constraints(C, limits)
    np.testing.assert_array_equal(G, [[1.0, 0.5, 0.0, np.inf, -np.inf, -0.5, -1.0]])
    # the same map term by term on a list (the casadi path IPOPT uses)
    assert normalised_constraints([0.02, 0.5, float("nan")], limits[:3]) == [1.0, 0.5, 0.0]
    # total violation sums the positive parts: 1 + 0.5 + inf
    assert violation(C, limits)[0] == np.inf
    assert violation(C[:, [0, 1, 2, 5]], limits[[0, 1, 2, 5]])[0] == 1.5


def test_normalised_constraint_written_once() -> None:
    """Only constraints.py states the zero-limit rule of the normalisation; the optimisers call it."""
    import mounttune.optimizers.contract as contract

    folder = Path(contract.__file__).parent
    for f in folder.rglob("*.py"):  # the optimisers' modules and packages (optuna/)
        text = f.read_text(encoding="utf-8")
        if f != folder / "constraints.py":
            assert "limits != 0" not in text and "np.abs(limits)" not in text, f.name

    def source(name: str) -> str:  # a module, or every module of a package
        files = [folder / f"{name}.py"] if (folder / f"{name}.py").exists() else sorted((folder / name).glob("*.py"))
        assert files, name
        return "".join(f.read_text(encoding="utf-8") for f in files)

    for name in ("front", "ipopt", "optuna", "scipy"):
        assert "normalised_constraints(" in source(name), name


def test_front_index_limits_which_candidates_may_enter() -> None:
    """Row 1 dominates row 0 and row 2 breaks its limit: the default front is row 1 alone; with
    front_index=[0] it is row 0 (dominated, but the only one allowed); with [2] it is empty."""
    from mounttune.optimizers.front import Candidates, Front, Provenance

    cand = Candidates(np.zeros((3, 1)), np.array([[2.0, 2.0], [1.0, 1.0], [0.5, 0.5]]), np.array([[0.5], [0.5], [2.0]]))
    prov = Provenance("test", {}, None, 3, 0.0)
    make = lambda idx: Front.from_candidates(["x"], ["a", "b"], ["c"], [1.0], cand, prov, front_index=idx)
    assert list(make(None).candidate_index) == [1]
    assert list(make([0]).candidate_index) == [0]
    assert make([2]).empty


def test_optuna_reads_constraints_by_name_and_from_older_journals() -> None:
    """Trials written by this version carry constraints by name; journals written before, in
    optuna's list format ("0", "1", ...); a trial with neither gives NaN."""
    from types import SimpleNamespace

    from mounttune.optimizers.optuna import _constraints

    names = ("rattle", "sag")
    assert _constraints(SimpleNamespace(constraints={"sag": 2.0, "rattle": 1.0}), names) == [1.0, 2.0]
    assert _constraints(SimpleNamespace(constraints={"0": 1.0, "1": 2.0}), names) == [1.0, 2.0]
    assert np.isnan(_constraints(SimpleNamespace(constraints={}), names)).all()


def _toy_trials(sampler: Any, n: int) -> list[tuple[float, float]]:
    """``n`` ask/tell trials of a two-objective toy problem with one constraint, in memory."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
    out = []
    for _ in range(n):
        t = study.ask()
        x, y = t.suggest_float("x", 1e-3, 1.0, log=True), t.suggest_float("a", -1.0, 2.0)
        t.set_constraint("c", x + y - 1.5)
        study.tell(t, [x**2 + y, (x - 1) ** 2 - y])
        out.append((x, y))
    return out


def test_nsga2_with_the_problems_space_draws_the_trials_optuna_infers() -> None:
    """The NSGA-II wrapper that is given the search space (instead of inferring it from the
    storage) draws exactly the trials of optuna's own NSGA-II with the same seed, over four
    generations (population 10): the reference is optuna inferring the space itself."""
    import optuna
    from optuna.distributions import FloatDistribution

    from mounttune.optimizers.optuna import _fixed_space

    make = lambda: optuna.samplers.NSGAIISampler(population_size=10, seed=3)
    space = {"a": FloatDistribution(-1.0, 2.0), "x": FloatDistribution(1e-3, 1.0, log=True)}  # sorted, as optuna's
    reference = _toy_trials(make(), 40)
    assert _toy_trials(_fixed_space(make(), space), 40) == reference
    # and the check can fail: a space that misses a variable draws other children
    assert _toy_trials(_fixed_space(make(), {"x": space["x"]}), 40) != reference


def test_constraints_written_to_the_storage_read_back_as_set_constraint_writes_them() -> None:
    """The constraints mounttune writes straight to the storage (``_constraint_attrs``) are the
    system attributes optuna's own ``Trial.set_constraint`` stores, and read back by name."""
    import optuna

    from mounttune.optimizers.optuna import _constraint_attrs

    storage = optuna.storages.InMemoryStorage()
    study = optuna.create_study(directions=["minimize"], storage=storage)
    own, ref = study.ask(), study.ask()
    study_id = storage.get_study_id_from_name(study.study_name)
    for key, value in _constraint_attrs(("sag", "rattle"), np.array([0.25, -1.5])).items():
        storage.set_trial_system_attr(storage.get_trial_id_from_study_id_trial_number(study_id, own.number), key, value)
    ref.set_constraint("sag", 0.25)
    ref.set_constraint("rattle", -1.5)
    study.tell(own, 1.0)
    study.tell(ref, 1.0)
    a, b = study.trials
    assert a.system_attrs == b.system_attrs
    assert a.constraints == {"sag": 0.25, "rattle": -1.5}


@dataclass
class KinkProblem:
    """min max(x, 4/x) s.t. max(x/y, y) ≤ 1.2 over x, y ∈ [0.1, 10] (log scale), as smooth pieces.

    By hand: the constraint gives y ≤ 1.2 and x ≤ 1.2·y ≤ 1.44; max(x, 4/x) falls for x < 2, so the
    optimum is x = 1.44, y = 1.2 with value 4/1.44 — at the kink of the constraint (x/y = y) and away
    from the objective's kink at x = 2, which is the unconstrained optimum.
    """

    variables: tuple[Variable, ...] = (Variable("x", 0.1, 10.0), Variable("y", 0.1, 10.0))
    objectives: tuple[str, ...] = ("f",)
    constraint_names: tuple[str, ...] = ("g",)
    limits: np.ndarray = field(default_factory=lambda: np.array([1.2]))
    symbolic_type: str = "MX"

    def evaluate(self, X: np.ndarray) -> Evaluation:
        x, y = np.atleast_2d(X).T
        return Evaluation(np.maximum(x, 4 / x)[:, None], np.maximum(x / y, y)[:, None])

    def symbolic(self, x: Any) -> tuple[list[Any], list[Any]]:
        return [[x[0], 4 / x[0]]], [[x[0] / x[1], x[1]]]


@pytest.mark.parametrize("limit, x_opt, f_opt", [(1.2, 1.44, 4 / 1.44), (2.0, 2.0, 2.0)])
def test_ipopt_epigraph_of_pieces_reaches_the_kinked_optimum(limit: float, x_opt: float, f_opt: float) -> None:
    # limit 2.0: constraint inactive (x ≤ 4), the optimum is the objective's kink x = 2, value 2
    problem = KinkProblem(limits=np.array([limit]))
    front = optimize(problem, "ipopt", {"points": 2, "coarse": 5})
    assert len(front.status) == 1 and set(front.status) <= CONVERGED
    assert front.X[0, 0] == pytest.approx(x_opt, rel=1e-7)
    assert front.F[0, 0] == pytest.approx(f_opt, rel=1e-7)
