"""Robust design: the [robust] table, scenarios as a batch axis, the dense check, robust fronts.

The reference for the robust values is independent of the package: the quarter car's matrices
written out from the seed's equations (``references.quarter_car_matrices``), the closed-loop
covariance by ``scipy.linalg.solve_continuous_lyapunov`` under white road velocity whose
single-sided PSD is written here from ISO 8608 (Gd(n0) = 256e-6 m³ for class C, n0 = 0.1
cycles/m, w = 2: G_u = (2π n0)² Gd(n0) v per Hz; a white noise of single-sided PSD G has
intensity G/2 in the Lyapunov equation), and the scenarios enumerated here by hand.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.linalg as sla
from references import quarter_car_matrices

from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study, parse_study
from mounttune.errors import InputError
from mounttune.optimizers import optimize

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "studies" / "default.toml"
ROBUST = ROOT / "studies" / "robust.toml"
G = 9.80665  # m/s², standard gravity (ISO 80000-3), as the package uses — checked below
SEED_LOW = {"m1": 30.0, "m2": 330.0, "m3": 20.0, "k1": 180000.0, "c1": 50.0, "k2": 16000.0, "c2": 1496.0}  # seed Tables I + III


def _default_table(**robust: Any) -> dict[str, Any]:
    import tomllib

    data = tomllib.loads(DEFAULT.read_text(encoding="utf-8"))
    data["robust"] = robust
    data["optimizer"]["grid"]["points"] = 60
    return data


def reference_constraints(p: dict[str, float], road_speed: float = 20.0) -> dict[str, float]:
    """The default study's four constraint values of one car, from the seed's equations."""
    m = quarter_car_matrices("suspended", p["m1"], p["m2"], p["k1"], p["c1"], p["k2"], p["c2"], p["m3"], p["k3"], p["c3"])
    M, C, K = m["M"], m["C"], m["K"]
    Mi = np.linalg.inv(M)
    # states x = [q − x0, q̇]: q̇ − ẋ0 = v − w; M v̇ = −K (x + x0) − C v + K_in x0 + C_in w, and K·1 = K_in
    A = np.block([[np.zeros((3, 3)), np.eye(3)], [-Mi @ K, -Mi @ C]])
    B = np.concatenate([-np.ones(3), Mi @ m["C_in"][:, 0]])[:, None]
    q = 0.5 * (2 * math.pi * 0.1) ** 2 * 256e-6 * road_speed  # intensity of the road velocity
    P = sla.solve_continuous_lyapunov(A, -q * B @ B.T)
    rows = {
        "contact_force": p["k1"] * np.eye(6)[0],  # k1 (x1 − x0)
        "motor_rattle": np.eye(6)[2] - np.eye(6)[0],
        "suspension_travel": np.eye(6)[1] - np.eye(6)[0],
    }
    rms = {k: math.sqrt(r @ P @ r) for k, r in rows.items()}
    static = (p["m1"] + p["m2"] + p["m3"]) * G
    return {
        "rattle_space": 3.0 * rms["motor_rattle"],
        "mount_sag": p["m3"] * G / p["k3"],
        "suspension_travel": 3.0 * rms["suspension_travel"],
        "road_holding": rms["contact_force"] / static,
    }


def robust_without_events() -> Any:
    """studies/robust.toml without its jump and the jump's constraint (the H2 part: fast)."""
    import dataclasses

    study = load_study(ROBUST)
    return dataclasses.replace(study, events=(), constraints=tuple(c for c in study.constraints if "." not in c.metric))


def test_gravity_constant_is_the_packages() -> None:
    from mounttune.models.quarter import G as package_g

    assert package_g == G


# ----- the table ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "robust, message",
    [
        ({"mode": "best"}, "robust.mode must be one of worst, mean, got 'best'"),
        ({"tolerance": {"k9": 0.1}}, "robust.tolerance key must be one of the study car's parameters"),
        ({"tolerance": {"k3": 1.0}}, "robust.tolerance.k3 must be a relative tolerance >= 0 and < 1"),
        ({"tolerance": {"k3": -0.1}}, "robust.tolerance.k3 must be a number >= 0, got -0.1"),
        ({"tolerance": {"k3": "x"}}, "robust.tolerance.k3 must be a number, got 'x'"),
        ({"samples": -1}, "robust.samples must be an integer >= 0, got -1"),
        ({"samples": 5000}, "robust.samples must be at most 4096, got 5000"),
        ({"check_points": 8}, "robust.check_points must be odd"),
        ({"cases": [{"m2": 400.0}]}, r"robust.cases\[0\].name must be given"),
        ({"cases": [{"name": "nominal", "m2": 400.0}]}, r"robust.cases\[0\].name must be a non-empty name unlike"),
        ({"cases": [{"name": "a", "m2": 400.0}, {"name": "a", "m2": 410.0}]}, r"robust.cases\[1\].name must be"),
        ({"cases": [{"name": "laden", "k3": 4e4}]}, r"robust.cases\[0\] key must not be a design variable .*, got 'k3'"),
        ({"cases": [{"name": "laden", "m2": -4.0}]}, r"robust.cases\[0\].m2 must be a finite number in"),
        ({"cases": [{"name": "laden", "m22": 4.0}]}, r"robust.cases\[0\] key must be one of name, weight, m1"),
        ({"cases": [{"name": "laden"}]}, r"robust.cases\[0\] must set at least one car parameter"),
        ({"cases": [{"name": "laden", "m2": 400.0, "weight": 0}]}, r"robust.cases\[0\].weight must be a number > 0, got 0"),
        ({"cases": {"name": "laden"}}, r"robust.cases must be an array of tables"),
        ({"typo": 1}, "robust key must be one of mode, tolerance, samples, check_points, cases, got 'typo'"),
    ],
)
def test_bad_robust_tables_are_refused_in_one_line(robust: dict[str, Any], message: str) -> None:
    with pytest.raises(InputError, match=message):
        parse_study(_default_table(**robust))


def test_bad_robust_table_through_the_command_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mounttune.cli import main

    text = DEFAULT.read_text(encoding="utf-8") + '\n[robust]\nmode = "best"\n'
    study = tmp_path / "bad.toml"
    study.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["pareto", str(study), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["mounttune: error: robust.mode must be one of worst, mean, got 'best'"]
    assert not out.exists()


# ----- scenarios ------------------------------------------------------------------------------------
def test_scenarios_are_centre_corners_and_halton_points_in_every_case() -> None:
    study = parse_study(_default_table(tolerance={"k3": 0.15, "c3": 0.2}, samples=3, cases=[{"name": "laden", "m2": 400.0}]))
    sc = study.robust.scenarios(study.seed)
    assert len(sc) == 2 * (1 + 4 + 3)
    np.testing.assert_array_equal(sc.units[0], [0.0, 0.0])  # scenario 0: the nominal design, nominal car
    assert sc.case[0] == 0 and sc.case[8] == 1
    corners = {tuple(u) for u in sc.units[1:5]}
    assert corners == set(itertools.product((-1.0, 1.0), repeat=2))
    inner = sc.units[5:8]
    assert np.all(np.abs(inner) < 1.0) and len({tuple(u) for u in inner}) == 3
    # seeded: the same study gives the same points, another seed others
    np.testing.assert_array_equal(sc.units, study.robust.scenarios(study.seed).units)
    assert not np.array_equal(sc.units, study.robust.scenarios(study.seed + 1).units)
    np.testing.assert_allclose(sc.factors("k3")[1:5], 1.0 + 0.15 * sc.units[1:5, 0])
    assert np.isclose(sc.weights.sum(), 1.0)


@pytest.mark.parametrize("design", [(32000.0, 1000.0), (19745.0, 413.56), (60000.0, 3000.0)])
def test_robust_constraints_are_the_worst_of_independently_computed_scenarios(design: tuple[float, float]) -> None:
    tol = {"k3": 0.15, "c3": 0.20}
    study = parse_study(_default_table(tolerance=tol, cases=[{"name": "laden", "m2": 400.0}, {"name": "heavy motor", "m3": 30.0}]))
    problem = QuarterCarProblem(study)
    ev = problem.evaluate(np.array([design]))
    k3, c3 = design
    worst: dict[str, float] = {}
    for case in ({}, {"m2": 400.0}, {"m3": 30.0}):
        for u in [(0.0, 0.0), *itertools.product((-1.0, 1.0), repeat=2)]:
            p = {**SEED_LOW, **case, "k3": k3 * (1 + tol["k3"] * u[0]), "c3": c3 * (1 + tol["c3"] * u[1])}
            for name, v in reference_constraints(p).items():
                worst[name] = max(worst.get(name, -np.inf), v)
    np.testing.assert_allclose(ev.C[0], [worst[c] for c in problem.constraint_names], rtol=1e-9)
    # the nominal values are the nominal car's, unchanged by the table
    nominal = reference_constraints({**SEED_LOW, "k3": k3, "c3": c3})
    np.testing.assert_allclose(problem.evaluate_nominal(np.array([design])).C[0], [nominal[c] for c in problem.constraint_names], rtol=1e-9)


def test_mean_mode_objectives_are_the_weighted_mean_square_and_constraints_still_the_worst() -> None:
    cases = [{"name": "laden", "m2": 400.0, "weight": 3.0}]
    worst = QuarterCarProblem(parse_study(_default_table(mode="worst", tolerance={"k3": 0.15}, cases=cases)))
    mean = QuarterCarProblem(parse_study(_default_table(mode="mean", tolerance={"k3": 0.15}, cases=cases)))
    X = np.array([[32000.0, 1000.0], [25000.0, 600.0]])
    sc = mean.scenarios
    F, C = mean.evaluate_scenarios(X, sc)
    # by hand: 3 box points (centre, two ends) per case; case weights 1 and 3
    w = np.array([1, 1, 1, 3, 3, 3], dtype=float) / 12.0
    np.testing.assert_allclose(mean.evaluate(X).F, np.sqrt(np.einsum("s,snm->nm", w, F**2)), rtol=1e-12)
    np.testing.assert_allclose(mean.evaluate(X).C, C.max(axis=0), rtol=1e-12)
    np.testing.assert_allclose(worst.evaluate(X).F, F.max(axis=0), rtol=1e-12)
    assert np.all(worst.evaluate(X).F >= mean.evaluate(X).F)


def test_a_bad_design_in_a_robust_batch_is_inf_for_that_design_only() -> None:
    problem = QuarterCarProblem(parse_study(_default_table(tolerance={"k3": 0.15}, cases=[{"name": "laden", "m2": 400.0}])))
    ev = problem.evaluate(np.array([[32000.0, 1000.0], [-1.0, 1000.0], [32000.0, 1000.0]]))
    assert np.all(np.isfinite(ev.F[[0, 2]])) and not np.all(np.isfinite(ev.F[1]))
    np.testing.assert_array_equal(ev.F[0], ev.F[2])


def test_robust_symbolic_pieces_are_the_numeric_scenarios() -> None:
    import casadi as ca

    problem = QuarterCarProblem(parse_study(_default_table(tolerance={"k3": 0.15, "c3": 0.2}, cases=[{"name": "laden", "m2": 400.0}])))
    x = ca.SX.sym("x", 2)
    F, C = problem.symbolic(x)
    assert all(len(f) == len(problem.scenarios) for f in F) and all(len(c) == len(problem.scenarios) for c in C)
    X = np.array([[27000.0, 700.0]])
    Fs, Cs = problem.evaluate_scenarios(X, problem.scenarios)
    for j, pieces in enumerate(C):
        val = np.array(ca.Function("c", [x], [ca.vertcat(*pieces)])(X[0])).ravel()
        np.testing.assert_allclose(val, Cs[:, 0, j], rtol=1e-10)
    for j, pieces in enumerate(F):
        val = np.array(ca.Function("f", [x], [ca.vertcat(*pieces)])(X[0])).ravel()
        np.testing.assert_allclose(val, Fs[:, 0, j], rtol=1e-10)


# ----- dense check ----------------------------------------------------------------------------------
def test_dense_check_grid_holds_centre_corners_and_finds_an_interior_worst() -> None:
    from mounttune.design.robust import dense_grid_scenarios

    study = parse_study(_default_table(tolerance={"k3": 0.15, "c3": 0.2}, cases=[{"name": "laden", "m2": 400.0}]))
    grid = dense_grid_scenarios(study.robust, 9)
    assert len(grid) == 2 * 81
    np.testing.assert_array_equal(grid.units[0], [0.0, 0.0])
    assert set(itertools.product((-1.0, 1.0), repeat=2)) <= {tuple(u) for u in grid.units}
    with pytest.raises(InputError, match="odd"):
        dense_grid_scenarios(study.robust, 8)


def test_dense_check_agrees_with_the_independent_worst_on_its_grid() -> None:
    tol = {"k3": 0.15, "c3": 0.20}
    problem = QuarterCarProblem(parse_study(_default_table(tolerance=tol, cases=[{"name": "laden", "m2": 400.0}])))
    design = (20500.0, 420.0)
    check = problem.robust_check(np.array([design]), points=5)[0]
    worst: dict[str, float] = {}
    for case in ({}, {"m2": 400.0}):
        for u in itertools.product(np.linspace(-1, 1, 5), repeat=2):
            p = {**SEED_LOW, **case, "k3": design[0] * (1 + tol["k3"] * u[0]), "c3": design[1] * (1 + tol["c3"] * u[1])}
            for name, v in reference_constraints(p).items():
                worst[name] = max(worst.get(name, -np.inf), v)
    assert check.samples == 50
    for name in problem.constraint_names:
        assert check.worst[name] == pytest.approx(worst[name], rel=1e-9)
    assert check.holds == all(worst[c] <= lim for c, lim in zip(problem.constraint_names, problem.limits))
    # the sag's worst is at the low-k3 edge, in either case (the sag does not depend on m2)
    assert check.where["mount_sag"]["k3"] == pytest.approx(-0.15)


# ----- the shipped robust study, end to end -------------------------------------------------------
@pytest.fixture(scope="module")
def robust_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], str, Path]:
    import subprocess
    import sys

    out = tmp_path_factory.mktemp("robust")
    # the shipped study on a 30² grid instead of its 40² (each design simulates the jump in 10 scenarios)
    cmd = [sys.executable, "-m", "mounttune", "pareto", str(ROBUST), "--out", str(out), "--no-report", "--points", "30"]
    text = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=True).stdout
    return json.loads((out / "front.json").read_text(encoding="utf-8")), text, out


def test_robust_front_json_has_checks_nominal_values_and_the_pick(robust_run: tuple[dict[str, Any], str, Path]) -> None:
    data, text, _ = robust_run
    study = load_study(ROBUST)
    front = data["front"]
    assert len(front) >= 3  # a 40² grid: each design simulates the jump in every scenario
    for rec in front:
        rb = rec["robust"]
        assert rb["mode"] == "worst" and rb["scenarios"] == 10 and rb["checked_samples"] == 2 * 81
        assert set(rb["worst"]) == {c.name for c in study.constraints} and isinstance(rb["holds"], bool)
        assert set(rec["nominal"]["objectives"]) == set(study.objectives)
        # worst-case objectives are never better than the nominal ones
        assert all(rec[o] >= rec["nominal"]["objectives"][o] * (1 - 1e-12) for o in study.objectives)
    block = data["robust"]
    pick = block["pick"]
    assert pick is not None and front[pick["index"]]["robust"]["holds"]
    assert block["nominal_knee"]["method"] == "grid"
    # the price of robustness is the pick's nominal objectives against the nominal knee's
    for o in study.objectives:
        assert block["price_pct"][o] == pytest.approx(100 * (pick["nominal_objectives"][o] / block["nominal_knee"]["objectives"][o] - 1))
    assert "robust pick (knee of the designs that hold)" in text and "price of robustness" in text


def test_every_robust_front_design_holds_on_a_21_point_grid_in_every_case(robust_run: tuple[dict[str, Any], str, Path]) -> None:
    """Independent of the scenario machinery: each grid point and case is a plain nominal study car
    (car values set directly), evaluated by the exact kernel checked against Lyapunov above."""
    data, _, _ = robust_run
    study = robust_without_events()  # the event constraint is checked on the 9-point grid (simulation)
    import dataclasses

    u = np.linspace(-1.0, 1.0, 21)
    k, c = np.meshgrid(u, u)
    limits = np.array([con.limit for con in study.constraints])
    X = np.array([[r["k3"], r["c3"]] for r in data["front"]])
    for case in ({}, {"m2": 400.0}):
        car = study.car.with_(**case)
        plain = QuarterCarProblem(dataclasses.replace(study, robust=None, car=car))
        for x in X:
            grid = np.column_stack([x[0] * (1 + 0.15 * k.ravel()), x[1] * (1 + 0.20 * c.ravel())])
            C = plain.evaluate(grid).C
            assert np.all(C <= limits[None, :]), (case, x, (C / limits).max(axis=0))


def test_robustness_costs_something_and_the_nominal_front_breaks_the_box() -> None:
    """Without [robust] the best-contact-force design sits on the sag limit and breaks it within the box
    (the issue's finding: 0.0168 m rattle / sag beyond 10 mm at −15 % k3); the robust front's does not."""
    nominal = QuarterCarProblem(load_study(DEFAULT))
    robust = QuarterCarProblem(robust_without_events())
    nf = optimize(nominal, "grid", {"points": 200})
    rf = optimize(robust, "grid", {"points": 200})
    best_nominal = nf.X[np.argmin(nf.F[:, 0])]
    check = robust.robust_check(best_nominal[None])[0]
    assert not check.holds and check.worst["mount_sag"] > 0.010
    assert all(c.holds for c in robust.robust_check(rf.X[[0, len(rf) // 2, -1]]))
    # robustness costs contact force at the front's best end
    assert rf.F[:, 0].min() > nf.F[:, 0].min() * 1.005


def test_a_design_that_fails_the_dense_check_is_flagged_and_not_picked() -> None:
    """The dense grid finds what the scenarios miss: a study whose box is sampled at corners and
    centre only, checked against a tighter limit than it was optimised for."""
    from mounttune.design.robust import robust_review
    from mounttune.report.pareto import robust_lines

    study = parse_study(_default_table(tolerance={"k3": 0.15, "c3": 0.2}))
    front = optimize(QuarterCarProblem(study), "grid", {"points": 60})
    tight = _default_table(tolerance={"k3": 0.15, "c3": 0.2})
    tight["constraints"]["rattle_space"]["max"] = 0.0135
    checker = QuarterCarProblem(parse_study(tight))
    block = robust_review(checker, front, None)
    holds = np.array([d["robust"]["holds"] for d in block["per_design"]])
    assert holds.any() and not holds.all()
    assert block["pick"] is None or holds[block["pick"]["index"]]
    report = {"robust": {k: v for k, v in block.items() if k != "per_design"}, "front": block["per_design"],
              "constraints": {c.name: c.as_dict() for c in checker.study.constraints}}
    lines = robust_lines(report, list(study.objectives))
    assert any(line.startswith(f"WARNING: {int((~holds).sum())} front design(s) break a constraint") for line in lines)


@pytest.mark.parametrize("method, settings", [("ipopt", {"points": 8, "coarse": 8}), ("scipy", {}), ("optuna", {"trials": 120, "batch": 40})])
def test_every_optimiser_runs_a_robust_study(method: str, settings: dict[str, Any], tmp_path: Path) -> None:
    from mounttune.optimizers.ipopt import CONVERGED

    problem = QuarterCarProblem(robust_without_events())
    grid = optimize(problem, "grid", {"points": 200})
    kwargs = {"results_dir": tmp_path, "study_name": "robust", "storage_field": "--storage"} if method == "optuna" else {}
    front = optimize(problem, method, settings, 1, None, **kwargs)
    assert len(front) >= 1
    ev = problem.evaluate(front.X)
    np.testing.assert_allclose(front.F, ev.F, rtol=1e-9)  # the front's values are the worst over the scenarios
    assert np.all(ev.C <= problem.limits[None, :] * (1 + 1e-9))
    if method == "ipopt":
        assert set(front.status) <= CONVERGED
        # not dominated by the robust grid front beyond 1e-6 (grid steps 2.3 % in k3, 3.5 % in c3)
        for f in front.F:
            assert not np.any(np.all(grid.F < f * (1 - 1e-6), axis=1)), f


def test_the_jump_bound_binds_and_the_nominal_knee_breaks_it(robust_run: tuple[dict[str, Any], str, Path]) -> None:
    """studies/robust.toml's end-stop bound in the seed's jump shapes its front: the robust pick's
    tightest constraint is the jump's, the nominal knee (the study without [robust]) breaks it in
    some scenario, and without the bound the robust front reaches lower contact force."""
    data, _, _ = robust_run
    block = data["robust"]
    assert block["pick"]["binding"] == "jump_end_stop"
    assert not block["nominal_knee"]["check"]["holds"] and block["nominal_knee"]["check"]["worst"]["jump_end_stop"] > 4000.0
    free = optimize(QuarterCarProblem(robust_without_events()), "grid", {"points": 40})
    assert free.F[:, 0].min() < min(r["contact_force"] for r in data["front"]) * (1 - 5e-3)
    for rec in data["front"]:
        assert rec["robust"]["worst"]["jump_end_stop"] <= 4000.0


def test_ipopt_refuses_a_study_with_event_metrics_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mounttune.cli import main

    out = tmp_path / "out"
    assert main(["pareto", str(ROBUST), "--optimizer", "ipopt", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--optimizer must not be used with event metrics (jump.end_stop_force)" in err[0]
    assert not out.exists()


@pytest.mark.parametrize(
    "events, message",
    [
        ([{"name": "jump", "road": "bump", "speed": 20.0}], r"events\[0\].road must be jump, pothole or a CSV profile"),
        ([{"name": "jump", "road": "jump"}], r"events\[0\].speed must be given"),
        ([{"name": "jump", "road": "jump", "speed": -1.0}], r"events\[0\].speed must be a number > 0, got -1.0"),
        ([{"name": "a.b", "road": "jump", "speed": 20.0}], r"events\[0\].name must be a name of letters"),
        ([{"name": "j", "road": "pothole", "speed": 20.0, "depth": 0.05}], r"events\[0\] must give depth and length"),
        ([{"name": "j", "road": "jump", "speed": 20.0, "height": 0.1}, {"name": "j", "road": "jump", "speed": 10.0}], r"events\[1\].name must be unlike"),
        ({"name": "j"}, r"events must be an array of tables"),
    ],
)
def test_bad_event_tables_are_refused_in_one_line(events: Any, message: str) -> None:
    data = _default_table()
    del data["robust"]
    data["events"] = events
    with pytest.raises(InputError, match=message):
        parse_study(data)


def test_an_event_metric_unknown_to_the_study_is_refused() -> None:
    data = _default_table()
    del data["robust"]
    data["constraints"]["x"] = {"metric": "jump.end_stop_force", "max": 1.0}
    with pytest.raises(InputError, match="constraints.x.metric must be one of"):
        parse_study(data)


def test_event_metrics_in_a_study_equal_the_engine_in_every_scenario() -> None:
    """The study's event constraint is sigma × the worst over the scenarios of the engine's value
    (simulate.events, checked against solve_ivp in tests/test_events.py), for designs it simulates."""
    from mounttune.simulate.events import event_metrics

    study = load_study(ROBUST)
    problem = QuarterCarProblem(study)
    X = np.array([[29390.0, 837.7], [41884.0, 1000.0]])
    F, C = problem.evaluate_scenarios(X, problem.scenarios)
    j = problem.constraint_names.index("jump_end_stop")
    for s in range(len(problem.scenarios)):
        case = problem.scenarios.spec.cases[problem.scenarios.case[s]].values
        car = study.car.with_(**case, k3=X[:, 0] * problem.scenarios.factors("k3")[s], c3=X[:, 1] * problem.scenarios.factors("c3")[s])
        ref = event_metrics(car, study.events[0], ["end_stop_force"])["end_stop_force"]
        np.testing.assert_allclose(C[s, :, j], ref, rtol=1e-12)


# ----- the robust vehicle study -------------------------------------------------------------------
VEHICLE_ROBUST = ROOT / "studies" / "vehicle-robust.toml"


def test_robust_vehicle_values_are_the_worst_of_plain_vehicles_built_per_scenario() -> None:
    """Each scenario rebuilt as a plain (non-robust) vehicle study: the case's body mass set on the
    vehicle, the mount values scaled by hand; the robust values are their worst."""
    import dataclasses

    from mounttune.design.vehicle_problem import VehicleProblem

    study = load_study(VEHICLE_ROBUST)
    problem = VehicleProblem(study)
    X = np.array([[30000.0, 570.0], [21170.0, 417.6]])
    ev = problem.evaluate(X)
    worst_C = np.full((2, len(problem.constraint_names)), -np.inf)
    worst_F = np.full((2, len(problem.objectives)), -np.inf)
    for case in ({}, {"sprung_mass": 1600.0}):
        plain = VehicleProblem(dataclasses.replace(study, robust=None, vehicle=study.vehicle.with_(**case)))
        for u in [(0.0, 0.0), *itertools.product((-1.0, 1.0), repeat=2)]:
            Xs = X * np.array([1 + 0.15 * u[0], 1 + 0.20 * u[1]])
            e = plain.evaluate(Xs)
            worst_C, worst_F = np.maximum(worst_C, e.C), np.maximum(worst_F, e.F)
    np.testing.assert_allclose(ev.C, worst_C, rtol=1e-12)
    np.testing.assert_allclose(ev.F, worst_F, rtol=1e-12)
    # the vehicle study's nominal knee (k3 21.2 kN/m, c3 418 N·s/m) breaks the rattle space and the sag in the box
    check = problem.robust_check(X[1:], points=3)[0]
    assert not check.holds and check.worst["rattle_space"] > 0.015 and check.worst["mount_sag"] > 0.010


@pytest.mark.parametrize(
    "robust, message",
    [
        ({"tolerance": {"m_motor": 0.1}}, "robust.tolerance key must be one of the study's design variables"),
        ({"cases": [{"name": "x", "k1": 2e5}]}, r"robust.cases\[0\] key must be one of name, weight, k3, c3, sprung_mass"),
    ],
)
def test_bad_robust_vehicle_tables_are_refused(robust: dict[str, Any], message: str) -> None:
    import tomllib

    data = tomllib.loads(VEHICLE_ROBUST.read_text(encoding="utf-8"))
    data["robust"] = robust
    with pytest.raises(InputError, match=message):
        parse_study(data)


def test_ipopt_refuses_a_robust_vehicle_study_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from mounttune.cli import main

    assert main(["pareto", str(VEHICLE_ROBUST), "--optimizer", "ipopt", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not be used with a robust vehicle study" in err[0]


def test_designs_times_scenarios_beyond_the_cap_are_refused_before_any_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """The cost of a robust evaluation is designs × scenarios, refused in one line above the cap."""
    import mounttune.design.robust as robust_module

    problem = QuarterCarProblem(parse_study(_default_table(tolerance={"k3": 0.15}, cases=[{"name": "laden", "m2": 400.0}])))
    assert len(problem.scenarios) == 6
    monkeypatch.setattr(robust_module, "MAX_SCENARIO_DESIGNS", 60)
    X = np.tile([[32000.0, 1000.0]], (11, 1))
    with pytest.raises(InputError, match=r"robust evaluation must be at most 6e\+01 design-scenarios.*got '11 designs × 6 scenarios = 66'"):
        problem.evaluate(X)
    assert problem.evaluate(X[:10]).F.shape == (10, 2)  # 60: at the cap, evaluated
    assert problem.robust_check(X[:6], points=5)[0].samples == 10  # 5 k3 values × 2 cases, 6 designs: 60
    with pytest.raises(InputError, match="robust check must be at most"):
        problem.robust_check(X[:7], points=5)  # 70 > 60
