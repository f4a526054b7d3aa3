"""The limit front: exact LQ state feedback under variance bounds (mounttune.metrics.limits,
mounttune.design.limits), checked against independent computations.

References used here, none of them the package's own LQ path:

* the plant written out from the seed's equations (``references.quarter_car_matrices``), scipy's
  ``solve_continuous_are`` and ``solve_continuous_lyapunov`` (the package uses its own Schur
  Riccati solver);
* the exact H2 variances of the passive car by Åström's recursion on transfer polynomials
  (``metrics.exact``), for the Kelvin–Voigt mount written as a state-feedback gain;
* an SDP (cvxpy, CLARABEL) of the same constrained problem, for the absence of a duality gap;
* a closed form derived here for the 1-DOF active suspension (body on a force actuator over a rigid
  wheel, cost E[a²] + ρE[(x2 − x1)²] under white road velocity of two-sided density W): the
  double-integrator LQR gives a = −√ρ·(x2 − x1) − √2·ρ^¼·ẋ2 (closed-loop ζ = 1/√2, ω = ρ^¼) and the
  optimal cost W·√2·ρ^¾. The 2-DOF car must approach it as the tyre becomes rigid;
* the invariant point of the 2-DOF quarter car with a force between wheel and body and no tyre
  damping (Hedrick & Butsuen 1990, "Invariant properties of automotive suspensions", Proc. IMechE
  Part D 204: the body acceleration at the wheel-hop frequency √(k1/m1) is k1/m2 times the road
  displacement, whatever the control law).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from references import quarter_car_matrices

from mounttune.design.limits import compare_with_limit, limit_front
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
from mounttune.metrics.exact import exact_variance
from mounttune.metrics.limits import (
    FORCE_OUTPUT,
    care,
    closed_loop_variances,
    lmi_limit,
    lq_gain,
    passive_mount_gain,
    plant,
    solve_constrained,
)
from mounttune.models.quarter import QuarterCar, preset
from mounttune.optimizers import optimize
from mounttune.optimizers.front import Front
from mounttune.road.spectrum import RoadSpectrum

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "studies" / "default.toml"
SPECTRUM = RoadSpectrum.iso("C", 20.0)
LEVEL = 0.5 * SPECTRUM.white_velocity_psd  # two-sided density of the road velocity, m²/s²·s


@pytest.fixture(scope="module")
def default_study():
    return load_study(DEFAULT)


@pytest.fixture(scope="module")
def passive_front(default_study):
    problem = QuarterCarProblem(default_study)
    return optimize(problem, "grid", default_study.optimizer_settings("grid"), 1, None)


@pytest.fixture(scope="module")
def mount_limit(default_study, passive_front):
    return limit_front(default_study, ("mount",), passive=passive_front, weights=21)


def _reference_plant(car: QuarterCar):
    """A, Bw, Bu (mount actuator: + on the motor, − on the wheel) and output rows, from the seed's
    equations with k3 = c3 = 0; states [x1 − x0, x2 − x0, x3 − x0, ẋ1, ẋ2, ẋ3]."""
    m = quarter_car_matrices("suspended", *(float(getattr(car, k)) for k in ("m1", "m2", "k1", "c1", "k2", "c2", "m3")), 0.0, 0.0)
    M, C, K = m["M"], m["C"], m["K"]
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ C]])
    Bw = np.concatenate([-np.ones(3), Mi @ m["C_in"][:, 0]])[:, None]
    Bu = np.concatenate([np.zeros(3), Mi @ np.array([-1.0, 0.0, 1.0])])[:, None]
    k1 = float(car.k1)
    rows = {
        "contact_force": (np.array([k1, 0, 0, 0, 0, 0.0]), 0.0),
        "body_accel": (A[4], Bu[4, 0]),
        "motor_rattle": (np.array([-1.0, 0, 1.0, 0, 0, 0]), 0.0),
        "suspension_travel": (np.array([-1.0, 1.0, 0, 0, 0, 0]), 0.0),
        "actuator_force_mount": (np.zeros(6), 1.0),
    }
    return A, Bw, Bu, rows


# ----- the Riccati limit against an independent Riccati + Lyapunov solve ---------------------------
def test_limit_point_equals_independent_riccati_and_lyapunov(default_study, mount_limit):
    car = default_study.car
    A, Bw, Bu, rows = _reference_plant(car)
    s = mount_limit.scales
    checked = 0
    for t, pt in zip(mount_limit.weights[::5], mount_limit.points[::5]):
        w = {o: t[j] * mount_limit.wmean / s[j] ** 2 for j, o in enumerate(mount_limit.objectives)}
        for name, lam in pt.multipliers.items():
            w[name] = w.get(name, 0.0) + lam / pt.bounds[name]
        Q = sum(v * np.outer(rows[k][0], rows[k][0]) for k, v in w.items())
        N = sum(v * rows[k][0][:, None] * rows[k][1] for k, v in w.items())
        R = np.array([[sum(v * rows[k][1] ** 2 for k, v in w.items())]])
        X = sla.solve_continuous_are(A, Bu, Q, R, s=N)
        K = np.linalg.solve(R, Bu.T @ X + N.T)
        Acl = A - Bu @ K
        P = sla.solve_continuous_lyapunov(Acl, -Bw @ Bw.T)
        for name, (c, d) in rows.items():
            ck = c - d * K[0]
            var = LEVEL * ck @ P @ ck
            assert pt.variances[name] == pytest.approx(var, rel=1e-9), name
        np.testing.assert_allclose(pt.K, K, rtol=1e-8, atol=1e-9 * np.abs(K).max())
        checked += 1
    assert checked >= 4


def test_care_matches_scipy_riccati():
    car = preset("seed-low", "suspended").with_(k3=0.0, c3=0.0)
    p = plant(car, ("mount", "suspension"), ["contact_force", "body_accel_wk", "motor_rattle"])
    w = {"contact_force": 1e-6, "body_accel_wk": 1.0, "motor_rattle": 1e6, "actuator_force_mount": 1e-6, "actuator_force_suspension": 1e-6}
    Q = sum(v * np.outer(p.C[k], p.C[k]) for k, v in w.items())
    N = sum(v * np.outer(p.C[k], p.Du[k]) for k, v in w.items())
    R = sum(v * np.outer(p.Du[k], p.Du[k]) for k, v in w.items())
    X, K = care(p.A, p.Bu, Q, R, N)
    X2 = sla.solve_continuous_are(p.A, p.Bu, Q, R, s=N)
    assert np.abs(X - X2).max() <= 1e-9 * np.abs(X2).max()


def test_lyapunov_matches_scipy_on_both_of_its_paths():
    """The Kronecker solve (n ≤ 8) and scipy's path (n > 8) against scipy's Bartels–Stewart and the
    equation's own residual, on the quarter-car plant's closed loop (6 states) and random stable A."""
    from mounttune.metrics.limits import lyapunov

    car = preset("seed-low", "suspended").with_(k3=0.0, c3=0.0)
    p = plant(car, ("mount",), ["contact_force", "motor_rattle"])
    Acl = p.A - p.Bu @ passive_mount_gain(p, 32000.0, 1000.0)
    rng = np.random.default_rng(7)
    cases = [(Acl, -p.Bw @ p.Bw.T)]
    for n in (3, 8, 9, 12):
        A = rng.normal(size=(n, n)) - 3.0 * np.sqrt(n) * np.eye(n)
        M = rng.normal(size=(n, n))
        cases += [(A, -(M @ M.T)), (A, M)]  # symmetric and general right-hand sides
    for A, Q in cases:
        X = lyapunov(A, Q)
        ref = sla.solve_continuous_lyapunov(A, Q)
        assert np.abs(X - ref).max() <= 1e-11 * np.abs(ref).max(), A.shape
        assert np.abs(A @ X + X @ A.T - Q).max() <= 1e-11 * np.abs(Q).max() * max(1.0, float(np.abs(A).max()))


@pytest.mark.parametrize("objective", ["body_accel", "body_accel_wk"])  # 6 states (Kronecker path), 10 (scipy's)
def test_dual_hessian_matches_a_central_difference_of_scipy_riccati_variances(objective):
    """The exact dual Hessian (Riccati and Lyapunov sensitivities) against a central difference of
    the bounded variances, each from scipy's ``solve_continuous_are`` and ``solve_continuous_lyapunov``
    (another Riccati algorithm than the package's): two bounds, asymmetric in size, λ off the optimum."""
    from mounttune.metrics.limits import KRONECKER_MAX_STATES, dual_hessian

    car = preset("seed-low", "suspended").with_(k3=0.0, c3=0.0)
    p = plant(car, ("mount",), ["contact_force", objective, "motor_rattle"])
    assert (p.A.shape[0] <= KRONECKER_MAX_STATES) == (objective == "body_accel")
    level = 0.5 * SPECTRUM.white_velocity_psd
    base = {"contact_force": 1e-6, objective: 1.0}
    bounded, b = ["motor_rattle", "actuator_force_mount"], np.array([2.5e-5, 4.0e4])
    pen = np.zeros(1)

    def variances(lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = dict(base)
        for k, l, bk in zip(bounded, lam, b):
            w[k] = w.get(k, 0.0) + l / bk
        Q = sum(level * v * np.outer(p.C[k], p.C[k]) for k, v in w.items())
        N = sum(level * v * np.outer(p.C[k], p.Du[k]) for k, v in w.items())
        R = sum(level * v * np.outer(p.Du[k], p.Du[k]) for k, v in w.items())
        X = sla.solve_continuous_are(p.A, p.Bu, Q, R, s=N)
        K = np.linalg.solve(R, p.Bu.T @ X + N.T)
        P = sla.solve_continuous_lyapunov(p.A - p.Bu @ K, -p.Bw @ p.Bw.T)
        return K, np.array([level * (p.C[k] - p.Du[k] @ K) @ P @ (p.C[k] - p.Du[k] @ K) for k in bounded])

    lam = np.array([0.03, 0.2])
    K, _ = variances(lam)
    w = dict(base)
    for k, l, bk in zip(bounded, lam, b):
        w[k] = w.get(k, 0.0) + l / bk
    H = dual_hessian(p, K, {k: v * level for k, v in w.items()}, pen, bounded, b, level)
    ref = np.empty((2, 2))
    for j in range(2):
        h = 1e-3 * lam[j]
        up, dn = lam.copy(), lam.copy()
        up[j] += h
        dn[j] -= h
        ref[:, j] = (variances(up)[1] - variances(dn)[1]) / (2.0 * h) / b
    assert np.all(np.abs(H - ref) <= 1e-5 * np.abs(ref).max()), (H, ref)
    assert abs(H[0, 1] - ref[0, 1]) <= 1e-5 * abs(ref[0, 1]) and abs(H[1, 0] - ref[1, 0]) <= 1e-5 * abs(ref[1, 0])


# ----- a passive mount is one state feedback ------------------------------------------------------
@pytest.mark.parametrize("k3, c3", [(32000.0, 1000.0), (5.0e3, 10.0), (5.0e5, 1.0e4), (19745.0, 413.6)])
def test_kelvin_voigt_mount_as_gain_reproduces_its_exact_rms(k3, c3):
    car = preset("seed-low", "suspended").with_(k3=k3, c3=c3)
    p = plant(car.with_(k3=0.0, c3=0.0), ("mount",))
    v = closed_loop_variances(p, passive_mount_gain(p, k3, c3), SPECTRUM)
    names = [n for n in p.outputs if not n.startswith("actuator")]
    assert {"contact_force", "body_accel", "body_accel_wk", "motor_rattle", "mount_force"} <= set(names)
    ref = exact_variance(car, SPECTRUM, names)
    for n in names:
        assert v[n] == pytest.approx(float(ref[n]), rel=1e-9), n
    assert v[FORCE_OUTPUT["mount"]] == pytest.approx(float(exact_variance(car, SPECTRUM, ["mount_force"])["mount_force"]), rel=1e-9)


def test_mount_actuator_refused_without_rattle_bound():
    p = plant(preset("seed-low", "suspended").with_(k3=0.0, c3=0.0), ("mount",), ["contact_force", "motor_rattle"])
    with pytest.raises(Exception, match="motor_rattle"):
        solve_constrained(p, SPECTRUM, {"contact_force": 1.0}, {"actuator_force_mount": 200.0**2})


# ----- no duality gap: the SDP of the same problem ---------------------------------------------------
def test_multiplier_solution_matches_the_lmi(default_study, mount_limit):
    k = len(mount_limit.points) // 2
    pt, t = mount_limit.points[k], mount_limit.weights[k]
    s = mount_limit.scales
    w = {o: t[j] * mount_limit.wmean / s[j] ** 2 for j, o in enumerate(mount_limit.objectives)}
    cost, var = lmi_limit(mount_limit.plant, SPECTRUM, w, pt.bounds)
    assert cost == pytest.approx(pt.cost, rel=1e-6)  # interior-point accuracy; observed 1e-9
    for name, b in pt.bounds.items():
        assert var[name] <= b * (1 + 1e-4), name


# ----- every passive design of the default study lies on or above the limit front --------------------
def test_whole_default_grid_lies_on_or_above_the_limit(default_study, passive_front):
    problem = QuarterCarProblem(default_study)
    X = passive_front.candidates.X
    assert X.shape[0] == 400 * 400
    ev = problem.evaluate(X)
    feas = Front.feasibility(ev.F, ev.C, problem.limits)
    force = np.sqrt(exact_variance(problem.car_for(X[feas]), SPECTRUM, ["mount_force"])["mount_force"])
    budget = float(force.max())  # every feasible grid design is a feasible point of the limit problem
    lim = limit_front(default_study, ("mount",), budget=budget, weights=21)
    viol = lim.lower_bound_violation(ev.F[feas])
    assert feas.sum() > 10000
    assert viol.max() <= 1e-9
    # not vacuous: the limit is strictly below the passive front, and the rattle bound binds
    assert viol.max() < -1e-3
    assert all(pt.multipliers["motor_rattle"] > 0 for pt in lim.points)
    rattle = np.array([pt.variances["motor_rattle"] / pt.bounds["motor_rattle"] for pt in lim.points])
    np.testing.assert_allclose(rattle, 1.0, atol=1e-8)


def test_hypervolume_fraction_and_distances_are_bracketed(default_study, passive_front, mount_limit):
    problem = QuarterCarProblem(default_study)
    ref = problem.evaluate_baselines()["integral"].F[0]
    cmp = compare_with_limit(mount_limit, passive_front.F, ref)
    lo, hi = cmp.fraction_bracket
    assert 0 < lo <= hi < 1
    assert hi - lo < 0.01 * hi
    assert cmp.limit_hv_reachable <= cmp.limit_hv_bound
    assert np.all(cmp.distance_pct_low <= cmp.distance_pct_high + 1e-9)
    assert np.all(cmp.distance_pct_low > 0)
    # exact ε-constraint solves for two designs fall inside the brackets
    p, wmean, worst = mount_limit.plant, mount_limit.wmean, mount_limit.worst
    for i in (0, len(passive_front) - 1):
        f = passive_front.F[i]
        for j, o in enumerate(mount_limit.objectives):
            other = mount_limit.objectives[1 - j]
            bounds = dict(mount_limit.bounds)
            bounds[other] = min(bounds.get(other, np.inf), f[1 - j] ** 2 / wmean)
            r = solve_constrained(p, SPECTRUM, {o: wmean / mount_limit.scales[j] ** 2}, bounds)
            exact_pct = 100.0 * (1.0 - math.sqrt(wmean * r.variances[o]) / f[j])
            assert cmp.distance_pct_low[i, j] - 1e-6 <= exact_pct <= cmp.distance_pct_high[i, j] + 1e-6
    del worst


# ----- the 2-DOF active suspension: closed form and invariant point ----------------------------------
@pytest.mark.parametrize("rho", [1e2, 1e4])
def test_two_dof_active_suspension_tends_to_the_one_dof_closed_form(rho):
    m2 = 300.0
    errors = []
    for k1 in (1e6, 1e7, 1e8, 1e9):
        m1 = 1.0
        car = QuarterCar("detached", m1, m2, k1, math.sqrt(k1 * m1), 0.0, 0.0)  # tyre ζ = 0.5, no passive suspension
        p = plant(car, ("suspension",), ["body_accel", "suspension_travel"])
        K, _ = lq_gain(p, {"body_accel": LEVEL, "suspension_travel": rho * LEVEL})
        v = closed_loop_variances(p, K, SPECTRUM)
        cost = v["body_accel"] + rho * v["suspension_travel"]
        errors.append(abs(cost / (LEVEL * math.sqrt(2.0) * rho**0.75) - 1.0))
        gains = K[0] / m2  # force per body mass: acceleration gains
    assert errors[-1] < 5e-4
    assert errors[-1] < errors[0] / 10
    assert gains[1] == pytest.approx(math.sqrt(rho), rel=1e-3)  # on x2 − x0 ≈ x2 − x1
    assert gains[3] == pytest.approx(math.sqrt(2.0) * rho**0.25, rel=1e-3)  # on ẋ2


def test_two_dof_active_suspension_keeps_the_invariant_point():
    k1, m1, m2 = 180000.0, 60.0, 330.0
    car = QuarterCar("integral", m1, m2, k1, 0.0, 16000.0, 1496.0)
    p = plant(car, ("suspension",), ["body_accel", "suspension_travel", "contact_force"])
    w1 = math.sqrt(k1 / m1)
    for weights in ({"body_accel": 1.0, "suspension_travel": 1e4, "contact_force": 1e-5}, {"body_accel": 1.0, "contact_force": 1e-3, "suspension_travel": 1.0}):
        K, _ = lq_gain(p, weights)
        Acl = p.A - p.Bu @ K
        c = p.C["body_accel"] - p.Du["body_accel"] @ K
        h = c @ np.linalg.solve(1j * w1 * np.eye(4) - Acl, p.Bw[:, 0])  # per road velocity
        assert h * (1j * w1) == pytest.approx(k1 / m2, rel=1e-9)  # per road displacement
        # and the optimum really moved the response elsewhere
        h0 = c @ np.linalg.solve(2j * np.eye(4) - Acl, p.Bw[:, 0])
        assert abs(h0) > 0


def test_second_limit_with_suspension_actuator_is_no_worse(default_study, passive_front, mount_limit):
    both = limit_front(default_study, ("mount", "suspension"), budget=mount_limit.budgets["mount"], weights=21)
    # the mount-only solutions are feasible for the two-actuator problem (suspension force 0)
    assert np.all(both.optimal_costs <= mount_limit.optimal_costs * (1 + 1e-9))
    assert np.any(both.optimal_costs < 0.9 * mount_limit.optimal_costs)


# ----- the command -------------------------------------------------------------------------------
def test_limits_command_json(capsys):
    import json

    from mounttune.cli import main

    assert main(["limits", str(DEFAULT), "--json", "--weights", "11", "--points", "120", "--no-semi-active"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"passive", "semi_active", "active", "passive_hypervolume_fraction_of_active"} <= set(out)
    # the semi-active front (a simulation) is tested in tests/test_semiactive.py
    assert out["semi_active"] is None and "not computed" in out["semi_active_note"]
    front = out["active"]["front"]
    assert len(front) == 11 and set(front[0]) == {"contact_force", "body_accel"}
    assert set(out["passive"]["front"][0]) >= {"k3", "c3", "contact_force", "body_accel", "distance_to_limit_pct"}
    lo, hi = out["passive_hypervolume_fraction_of_active_bracket"]
    assert 0 < lo <= out["passive_hypervolume_fraction_of_active"] == hi < 1
    assert "mount_sag" in out["active"]["constraints_not_applied"]
    assert out["active"]["force_budget_N"]["mount"] > 0


@pytest.mark.parametrize("study, flags, vectors", [
    ("three-objectives", [], 231),  # default 21 per edge: 20 divisions of the triangle, 21·22/2
    ("three-objectives", ["--weights", "5"], 15),  # 5·6/2: the flag overrides the default
    ("default", [], 41),  # two objectives: 41 as before
    ("default", ["--weights", "7"], 7),
])
def test_limits_default_weights_depend_on_the_number_of_objectives(study, flags, vectors, capsys):
    """`limits --json` solves one LQ point per weight vector, for each limit: 21 per simplex edge
    by default for three objectives, 41 for two, ``--weights N`` when given."""
    import json

    from mounttune.cli import main

    assert main(["limits", str(DEFAULT.parent / f"{study}.toml"), "--json", *flags, "--points", "30", "--no-semi-active"]) == 0
    out = json.loads(capsys.readouterr().out)
    for block in ("active", "active_with_suspension"):
        assert len(out[block]["points"]) == vectors
        assert len({tuple(p["weights"]) for p in out[block]["points"]}) == vectors


def test_limits_command_refuses_a_study_beyond_the_mount(tmp_path, capsys):
    from mounttune.cli import main

    text = DEFAULT.read_text(encoding="utf-8") + '\n[variables.k2]\nlow = 1.0e4\nhigh = 4.0e4\nscale = "log"\n'
    study = tmp_path / "wider.toml"
    study.write_text(text, encoding="utf-8")
    assert main(["limits", str(study)]) == 2
    assert "k3 and/or c3" in capsys.readouterr().err


STUDIES = sorted((DEFAULT.parent).glob("*.toml"))
REFUSED = {  # shipped studies the limit does not bound, and the rule each one meets
    "co-design": "k3 and/or c3", "inerter-b3": "with b3 varied", "vehicle": "quarter-car study", "compare": None,
    "robust": "without [robust] or [[events]]", "vehicle-robust": "quarter-car study",
}


@pytest.mark.parametrize("study", STUDIES, ids=[s.stem for s in STUDIES])
def test_limits_on_every_shipped_study_answers_or_refuses_in_one_line(study, capsys):
    """Every study in studies/ gives a limit front or one line with exit 2 — never a traceback.

    Found at review: the rubber (generalised Maxwell) and inerter mount studies raised LinAlgError
    (the mount layout's internal states were left in the LQ plant with k3 = c3 = 0), and the
    three-objective study stopped with "the dual solve did not converge" (warm starts from the index
    neighbour, which on a simplex grid is not the nearest weight).
    """
    import json

    from mounttune.cli import main

    if study.stem == "compare":
        pytest.skip("a designs file for `mounttune compare`, not a study")
    # coarse weights for every study: the limit's convergence on every processor (the stalled and
    # the diverging dual solves of earlier sessions) is checked by tests/test_last_bits.py under
    # perturbations, and the three-objective default (231 vectors) by the default-weights test
    weights = ["--weights", "5"]
    rc = main(["limits", str(study), "--json", *weights, "--points", "60", "--no-semi-active"])
    captured = capsys.readouterr()
    if study.stem in REFUSED:
        assert rc == 2 and captured.out == ""
        assert len(captured.err.strip().splitlines()) == 1 and REFUSED[study.stem] in captured.err
        return
    assert rc == 0, captured.err
    out = json.loads(captured.out)
    lo, hi = out["passive_hypervolume_fraction_of_active_bracket"]
    assert hi == out["passive_hypervolume_fraction_of_active"] > 0
    if len(out["active"]["front"][0]) == 2:  # two objectives: a two-sided bracket below 1
        assert 0 < lo <= hi < 1
    else:  # three: the sampled limit's hypervolume is a lower bound, so the fraction only an upper one
        assert lo is None
    assert len(out["active"]["front"]) >= 5


def test_semi_active_front_on_a_rubber_mount_study_replaces_the_mount(capsys):
    """The semi-active mount (k3 ∥ controllable damper) replaces the study's fitted rubber mount."""
    import json

    from mounttune.cli import main

    rc = main(["limits", str(DEFAULT.parent / "rubber-mount.toml"), "--json", "--weights", "5", "--points", "60"])
    captured = capsys.readouterr()
    assert rc == 0, captured.err
    semi = json.loads(captured.out)["semi_active"]
    assert semi is not None and len(semi["front"]) >= 1


# ----- two bounds on one output: the study's mount_force constraint beside the force budget ---------
def _squeezed():
    """The report tests' squeezed study (k3 ∈ [32000, 32003.2] N/m, mount_force ≤ 185.69 N) with
    its passive front: the budget, the front's largest RMS mount force (185.687 N at k3 = 32003.2),
    lies 1.6e-5 below the constraint, and with k3 = c3 = 0 in the plant both bound the same output."""
    import tomllib

    from test_report import SQUEEZED

    from mounttune.design.study import parse_study

    study = parse_study(tomllib.loads(SQUEEZED))
    problem = QuarterCarProblem(study)
    return study, optimize(problem, "grid", study.optimizer_settings("grid"), study.seed, None)


def test_squeezed_study_limit_converges_and_matches_the_lmi():
    """Regression: the dual Newton on both bounds (a singular Hessian: their gradients are
    proportional) did not converge (KKT residual 1.7e2 at t = 0.5). Reference: the SDP of the same
    problem with both bounds (cvxpy, CLARABEL; it has no trouble with a redundant constraint);
    the passive designs' exact RMS (Åström's recursion) must lie on or above the limit."""
    study, front = _squeezed()
    lim = limit_front(study, ("mount",), passive=front, weights=41)
    assert max(pt.kkt_residual for pt in lim.points) <= 1e-8
    assert lim.budgets["mount"] < 185.69 and lim.budgets["mount"] == pytest.approx(185.687, abs=1e-3)
    k = len(lim.points) // 2
    pt, t = lim.points[k], lim.weights[k]
    w = {o: t[j] * lim.wmean / lim.scales[j] ** 2 for j, o in enumerate(lim.objectives)}
    cost, var = lmi_limit(lim.plant, SPECTRUM, w, pt.bounds)
    assert cost == pytest.approx(pt.cost, rel=1e-7)  # observed 2e-10
    assert var["actuator_force_mount"] == pytest.approx(pt.bounds["actuator_force_mount"], rel=1e-6)  # the budget binds
    assert pt.multipliers["mount_force"] == 0.0 and pt.multipliers["actuator_force_mount"] > 0
    assert np.max(lim.lower_bound_violation(front.F)) <= 1e-9


@pytest.mark.parametrize(
    "force_bounds",
    [
        {"mount_force": 185.69**2, "actuator_force_mount": 185.687**2},  # the budget binds
        {"mount_force": 185.69**2, "actuator_force_mount": 200.0**2},  # the constraint binds (it keeps the budget's floor)
        {"twice_mount_force": 4 * 185.0**2, "actuator_force_mount": 185.687**2},  # y = 2f: 185 N binds
    ],
)
def test_bounds_on_one_output_are_one_constraint(force_bounds):
    """Bounds on outputs with proportional rows (one variance up to α²) are one constraint: the
    tightest binds with λ > 0, the others have λ = 0, and the optimum is the SDP's with all of them."""
    import dataclasses

    study, _ = _squeezed()
    car = study.car.kelvin_voigt().with_(k3=0.0, c3=0.0)
    p = plant(car, ("mount",), ["body_accel", "contact_force", "motor_rattle", "mount_force"])
    p = dataclasses.replace(p, C=p.C | {"twice_mount_force": 2 * p.C["mount_force"]}, Du=p.Du | {"twice_mount_force": 2 * p.Du["mount_force"]})
    weights = {"body_accel": 0.43, "contact_force": 1.08e-6}
    bounds = {"motor_rattle": 0.005**2} | force_bounds
    cost, var = lmi_limit(p, SPECTRUM, weights, bounds)
    # also from zero multipliers (a warm start where the force bounds were slack): the kept bound
    # keeps the floor of the budget that keeps R regular, whichever of the two it is
    for start in (None, {k: 0.0 for k in bounds}):
        r = solve_constrained(p, SPECTRUM, weights, bounds, start=start)
        assert r.kkt_residual <= 1e-10
        assert cost == pytest.approx(r.cost, rel=1e-7)  # observed ≤ 4e-9
    tight = min(force_bounds, key=lambda k: force_bounds[k] / (4.0 if k.startswith("twice") else 1.0))
    for k in force_bounds:
        assert (r.multipliers[k] > 0) == (k == tight), (k, r.multipliers)
    assert r.variances[tight] == pytest.approx(bounds[tight], rel=1e-9)
