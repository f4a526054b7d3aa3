"""Whole-vehicle studies: per-axle mounts, the vehicle metrics, VehicleProblem and the commands on them.

References are independent of the code under test: the uniform VehicleSpec's own ``vehicle_rms``
(the per-axle path must reproduce it when front = rear), the quarter car's exact H2 variance
(:func:`mounttune.metrics.exact.exact_variance`, Åström's recursion on transfer polynomials: a
different code path from the vehicle's Gramian) for the decoupled body, and hand arithmetic.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mounttune.optimizers.ipopt import CONVERGED
from mounttune.design.study import load_study, parse_study
from mounttune.design.vehicle_problem import VehicleProblem, problem_for
from mounttune.errors import InputError
from mounttune.metrics.exact import exact_variance
from mounttune.metrics.vehicle_metrics import metric_value
from mounttune.metrics.vehicle_rms import vehicle_rms
from mounttune.models.quarter import G, preset
from mounttune.models.vehicle import CORNERS, DRIVER_SEAT, Seat, vehicle_preset
from mounttune.optimizers import optimize
from mounttune.optimizers.contract import symbolic_pieces
from mounttune.optimizers.front import violation
from mounttune.road.spectrum import RoadSpectrum

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = ROOT / "studies" / "vehicle.toml"
AXLE_VARS = {
    "k3_front": {"low": 5e3, "high": 5e5}, "c3_front": {"low": 10.0, "high": 1e4},
    "k3_rear": {"low": 5e3, "high": 5e5}, "c3_rear": {"low": 10.0, "high": 1e4},
}
PER_WHEEL = [f"contact_force_{c}" for c in CORNERS]


def _study(**changes):
    data = {"car": {"model": "vehicle", "vehicle": "small-ev", "motor": "suspended"}, "variables": AXLE_VARS,
            "objectives": ["contact_force_worst", "cg_accel"]}
    for key, value in changes.items():
        if key == "car":
            data["car"] = {**data["car"], **value}
        else:
            data[key] = value
    return parse_study(data)


# ----- the model: per-axle corner values ---------------------------------------------------------
def test_per_axle_values_equal_to_the_shared_value_give_the_same_matrices_bit_for_bit():
    spec = vehicle_preset("small-ev", "seed-low", "suspended")
    k, c = np.array([2e4, 9e4]), np.array([300.0, 3000.0])
    shared = spec.with_(k3=k, c3=c).state_space("suspended")[2]
    axles = spec.with_(k3_front=k, k3_rear=k, c3_front=c, c3_rear=c).state_space("suspended")[2]
    for name in ("A", "B", "C"):
        assert np.array_equal(getattr(shared, name), getattr(axles, name), equal_nan=True), name
    # setting the shared value again drops the per-axle ones: both axles then have it
    back = spec.with_(k3_front=1e5).with_(k3=4e4)
    assert back.front == {} and back.corner_value("k3", "fl") == 4e4 == back.corner_value("k3", "rr")


def test_per_axle_value_reaches_only_its_axle():
    spec = vehicle_preset("small-ev", "seed-low", "suspended").with_(k3_rear=8e4, c2_front=2000.0)
    assert [spec.corner_value("k3", c) for c in CORNERS] == [32000.0, 32000.0, 8e4, 8e4]
    assert [spec.corner_value("c2", c) for c in CORNERS] == [2000.0, 2000.0, 1496.0, 1496.0]
    with pytest.raises(InputError, match="k3_rear must be a finite number in"):
        spec.with_(k3_rear=-1.0)
    with pytest.raises(InputError, match="front axle field must be one of"):
        spec.with_(front={"m_motor": 30.0})


# ----- the problem against independent references -----------------------------------------------
def test_front_equal_rear_study_gives_the_uniform_vehicles_rms():
    study = _study(objectives=["contact_force_worst", "contact_force_mean", "cg_accel", "pitch_accel"])
    problem = VehicleProblem(study)
    k, c = np.array([2e4, 3.2e4, 1.5e5]), np.array([200.0, 1000.0, 5000.0])
    F = problem.evaluate(np.stack([k, c, k, c], axis=1)).F
    ref = vehicle_rms(vehicle_preset("small-ev", "seed-low", "suspended", k3=k, c3=c), "suspended",
                      RoadSpectrum.iso("C", 20.0), PER_WHEEL + ["cg_accel", "pitch_accel"], "independent").values
    wheels = np.stack([ref[o] for o in PER_WHEEL])
    np.testing.assert_array_equal(F[:, 0], wheels.max(axis=0))
    np.testing.assert_allclose(F[:, 1], wheels.mean(axis=0), rtol=1e-15)
    np.testing.assert_array_equal(F[:, 2], ref["cg_accel"])
    np.testing.assert_array_equal(F[:, 3], ref["pitch_accel"])


def test_decoupled_vehicle_with_different_mounts_is_four_quarter_cars():
    """Each wheel of the decoupled body responds as the quarter car of its own corner.

    Correlated tracks: the road then has no warp (fl = fr, rl = rr), which a rigid body could not
    follow at four independent corners; the front and rear corners differ, the delay does not
    matter (the decoupled axles do not interact).
    """
    objectives = PER_WHEEL + ["dynamic_load_ratio_fl", "dynamic_load_ratio_rr", "motor_rattle_rl"]
    study = _study(car={"vehicle": "decoupled", "tracks": "correlated"}, objectives=objectives)
    x = np.array([[2.5e4, 400.0, 9e4, 2500.0]])
    F = VehicleProblem(study).evaluate(x).F[0]
    spectrum = RoadSpectrum.iso("C", 20.0)
    for j, (k3, c3) in enumerate([(2.5e4, 400.0), (2.5e4, 400.0), (9e4, 2500.0), (9e4, 2500.0)]):
        car = preset("seed-low", "suspended", k3=k3, c3=c3)
        q = exact_variance(car, spectrum, ["contact_force", "motor_rattle"])
        np.testing.assert_allclose(F[j], np.sqrt(q["contact_force"]), rtol=1e-9)
        if j == 0:
            np.testing.assert_allclose(F[4], np.sqrt(q["contact_force"]) / float(car.static_load), rtol=1e-9)
        if j == 2:
            np.testing.assert_allclose(F[6], np.sqrt(q["motor_rattle"]), rtol=1e-9)
        if j == 3:
            np.testing.assert_allclose(F[5], np.sqrt(q["contact_force"]) / float(car.static_load), rtol=1e-9)


def test_worst_and_mean_aggregates_by_hand():
    rms = {f"contact_force_{c}": np.array([v, 1.0]) for c, v in zip(CORNERS, (1.0, 4.0, 2.0, 3.0))}
    loads = dict(zip(CORNERS, (2.0, 8.0, 1.0, 4.0)))
    assert metric_value("contact_force_worst", rms, loads, None, "suspended", np).tolist() == [4.0, 1.0]
    assert metric_value("contact_force_mean", rms, loads, None, "suspended", np).tolist() == [2.5, 1.0]
    # load ratios 1/2, 4/8, 2/1, 3/4: worst 2 (the rear left), mean 3.75/4
    assert metric_value("dynamic_load_ratio_worst", rms, loads, None, "suspended", np)[0] == 2.0
    assert metric_value("dynamic_load_ratio_mean", rms, loads, None, "suspended", np)[0] == 0.9375
    rms["contact_force_rl"] = np.array([np.nan, 1.0])  # a NaN wheel makes the worst NaN, not the others'
    assert np.isnan(metric_value("contact_force_worst", rms, loads, None, "suspended", np)[0])
    spec = vehicle_preset("small-ev", "seed-low", "suspended").with_(k3_front=4e4, k3_rear=2e4)
    assert metric_value("mount_sag", {}, {}, spec, "suspended", np) == pytest.approx(20.0 * G / 2e4, rel=1e-15)


def test_operating_points_at_two_speeds_use_their_own_delay():
    road = {"points": [{"class": "C", "speed": 20.0, "weight": 1.0}, {"class": "D", "speed": 10.0, "weight": 3.0}]}
    cons = {"travel": {"metric": "suspension_travel_worst", "sigma": 3.0, "max": 1.0}}
    study = _study(road=road, objectives=["cg_accel"], constraints=cons)
    x = np.array([[3e4, 500.0, 6e4, 900.0]])
    ev = VehicleProblem(study).evaluate(x)
    spec = vehicle_preset("small-ev", "seed-low", "suspended").with_(k3_front=3e4, c3_front=500.0, k3_rear=6e4, c3_rear=900.0)
    ms, travel = 0.0, 0.0
    for cls, speed, w in (("C", 20.0, 0.25), ("D", 10.0, 0.75)):
        r = vehicle_rms(spec, "suspended", RoadSpectrum.iso(cls, speed), ["cg_accel"] + [f"suspension_travel_{c}" for c in CORNERS])
        ms += w * float(r.values["cg_accel"]) ** 2
        travel = max(travel, 3.0 * max(float(r.values[f"suspension_travel_{c}"]) for c in CORNERS))
    np.testing.assert_allclose(ev.F[0, 0], np.sqrt(ms), rtol=1e-12)
    np.testing.assert_allclose(ev.C[0, 0], travel, rtol=1e-12)


def test_a_bad_design_in_a_batch_is_inf_for_that_design_only():
    problem = VehicleProblem(_study())
    good = np.array([3.2e4, 1000.0, 5e4, 800.0])
    X = np.stack([good, [np.nan, 1000.0, 5e4, 800.0], [3.2e4, -5e3, 5e4, 800.0], good * 1.1])
    F = problem.evaluate(X).F
    assert np.all(np.isinf(F[1])) and np.all(np.isinf(F[2]))  # NaN parameter; negative damping: unstable
    np.testing.assert_array_equal(F[0], problem.evaluate(good[None]).F[0])
    np.testing.assert_array_equal(F[3], problem.evaluate(good[None] * 1.1).F[0])
    assert np.all(np.isfinite(F[[0, 3]]))


def test_baselines_are_evaluated_on_the_same_vehicle():
    study = _study(baselines={"include": ["integral", "detached", "nominal"]})
    base = VehicleProblem(study).evaluate_baselines()
    spectrum = RoadSpectrum.iso("C", 20.0)
    spec = vehicle_preset("small-ev", "seed-low", "suspended")
    for name, motor in (("integral", "integral"), ("detached", "detached"), ("nominal", "suspended")):
        r = vehicle_rms(spec, motor, spectrum, PER_WHEEL + ["cg_accel"])
        assert base[name].F[0, 0] == max(float(r.values[o]) for o in PER_WHEEL)
        assert base[name].F[0, 1] == float(r.values["cg_accel"])


# ----- study files -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    "changes, message",
    [
        ({"variables": {"m3": {"low": 10.0, "high": 40.0}}}, "variables key must be one of k3, k3_front, k3_rear, c3.* for a vehicle study"),
        ({"variables": {"k3": {"low": 1e4, "high": 1e5}, "k3_rear": {"low": 1e4, "high": 1e5}}}, "not be given together with k3"),
        ({"objectives": ["contact_force_total_worst"]}, "objectives must be finite under the study's road"),
        ({"objectives": ["roll"]}, "RMS of roll is infinite"),
        ({"objectives": ["contact_force"]}, "objectives must be one of"),
        ({"car": {"vehicle": "bus"}}, "car.vehicle must be small-ev, decoupled or a vehicle file"),
        ({"car": {"tracks": "coherent"}}, "car.tracks must be one of correlated, independent"),
        ({"car": {"mount": "x.toml"}}, "car key must be one of model, vehicle"),
    ],
)
def test_bad_vehicle_study_input_names_the_field(changes, message):
    with pytest.raises(InputError, match=message):
        _study(**changes)


def test_roll_is_a_metric_on_correlated_tracks():
    study = _study(car={"tracks": "correlated"}, objectives=["roll_accel", "cg_accel"])
    assert isinstance(problem_for(study), VehicleProblem)


def test_shipped_vehicle_study():
    study = load_study(VEHICLE)
    assert study.model == "vehicle" and study.tracks == "independent"
    assert study.variable_names == ("k3_front", "c3_front", "k3_rear", "c3_rear")
    assert study.tolerance == {"k3_front": 0.15, "c3_front": 0.2, "k3_rear": 0.15, "c3_rear": 0.2}


def _cli(*args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    return subprocess.run([sys.executable, "-m", "mounttune.cli", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=1200)  # a hang guard, not a timing check: IPOPT on the vehicle takes minutes on a loaded 2-core machine


def test_cli_vehicle_pareto_end_to_end_with_report(tmp_path):
    out = tmp_path / "res"
    r = _cli("pareto", str(VEHICLE), "--optimizer", "grid", "--points", "3", "--out", str(out), "--no-plot", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads((out / "front.json").read_text())
    assert data["model"] == "vehicle" and data["front"]
    assert set(data["baselines"]) == {"integral", "detached", "nominal"}
    html = (out / "report.html").read_text()
    assert 'id="vehicle-absent"' in html and "k3_rear" in html
    # the study section lists the seat; the designs table shows the seat's a_v and its ISO 2631-1 label
    # (the study optimises a_v at its one operating point: the a_v column would repeat the objective's)
    assert "seat driver (our choice: 75 kg" in html and ">seat_mass<" in html and "ISO 2631-1 comfort (of seat_comfort_av)" in html
    designs = html[html.index('<section id="designs">'):]  # the designs table (the decision section above names baselines too)
    assert 'data-quantity="aw"' not in designs and "a_v at the seat (m/s²)" not in designs
    for name, motor in (("detached", "detached"), ("integral", "integral")):
        row = re.search(rf'data-design="{name}">(.*?)</tr>', designs, re.S).group(1)
        value = re.search(r'data-metric="seat_comfort_av" data-value="([^"]+)">', row).group(1)
        label = re.search(r'</td><td>([^<]*)</td>\s*<td class="num" data-quantity="lift_off"', row).group(1)
        ref = float(vehicle_rms(_seat_spec("suspended", DRIVER_SEAT), motor, RoadSpectrum.iso("C", 20.0), ["seat_comfort_av"]).values["seat_comfort_av"])
        assert float(value) == pytest.approx(ref, rel=1e-12), name
        # ISO 2631-1 Annex C: 0.315–0.63 m/s² a little uncomfortable, 0.5–1 m/s² fairly uncomfortable
        assert label == ("a little uncomfortable" if ref < 0.5 else "a little uncomfortable / fairly uncomfortable"), (name, ref)
        assert 0.315 < ref < 0.63, (name, ref)  # the labels above assume this range
    # ipopt on the shipped study (a_v objective, ISO 2631-1 filters in the symbolic variances): its
    # front is the numeric exact RMS (vehicle_rms through problem.evaluate) at the returned designs
    r = _cli("pareto", str(VEHICLE), "--optimizer", "ipopt", "--points", "2", "--out", str(tmp_path / "x"),
             "--no-report", "--no-plot", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    front = json.loads((tmp_path / "x" / "front.json").read_text())
    problem = VehicleProblem(load_study(VEHICLE))
    names, objectives = [v.name for v in problem.variables], list(problem.objectives)
    assert front["provenance"]["optimizer"] == "ipopt" and objectives[1] == "seat_comfort_av" and front["front"]
    X = np.array([[d[v] for v in names] for d in front["front"]])
    np.testing.assert_allclose(np.array([[d[o] for o in objectives] for d in front["front"]]), problem.evaluate(X).F, rtol=1e-9)
    # ipopt runs on the shipped study with an unweighted comfort objective (the cg acceleration)
    cg = tmp_path / "vehicle-cg.toml"
    text = VEHICLE.read_text(encoding="utf-8")
    assert '"seat_comfort_av"]' in text
    cg.write_text(text.replace("seat_comfort_av", "cg_accel"), encoding="utf-8")
    r = _cli("pareto", str(cg), "--optimizer", "ipopt", "--points", "2", "--out", str(tmp_path / "ip"),
             "--no-report", "--no-plot", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    ip = json.loads((tmp_path / "ip" / "front.json").read_text())
    assert ip["provenance"]["optimizer"] == "ipopt" and ip["front"]


def test_cli_limits_refuses_and_study_commands_run_on_a_vehicle_study(tmp_path):
    r = _cli("limits", str(VEHICLE), cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "be a quarter-car study for the limit front" in r.stderr
    study = tmp_path / "v.toml"
    study.write_text(VEHICLE.read_text().replace("trials = 1000", "trials = 60"))
    for action in ("create", "work", "status"):
        r = _cli("study", action, str(study), cwd=tmp_path)
        assert r.returncode == 0, (action, r.stderr)
    r = _cli("study", "export", str(study), "--out", str(tmp_path / "exp"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    data = json.loads((tmp_path / "exp" / "front.json").read_text())
    assert data["model"] == "vehicle" and (tmp_path / "exp" / "report.html").is_file()


# ----- symbolic (casadi) variances ------------------------------------------------------------------
def test_taylor_matrix_exponential_equals_scipy_expm():
    import scipy.linalg

    from mounttune.metrics.vehicle_symbolic import expm_taylor, squarings_for

    spec = vehicle_preset("small-ev", "seed-low", "suspended").with_(k3_front=3e5, c3_rear=8e3)
    a = spec.state_space("suspended")[2].A * (spec.wheelbase / 20.0)  # the vehicle's e^{Aτ}, ‖Aτ‖₁ ≈ 1e3
    ref = scipy.linalg.expm(a)
    got = expm_taylor(a, squarings_for(np.linalg.norm(a, 1)))
    # measured 1.2e-12: rounding of the 11 squarings (both methods square), far below the 1e-10
    # to which the symbolic variances must match the numeric ones
    assert np.max(np.abs(got - ref)) <= 1e-11 * np.max(np.abs(ref))
    assert squarings_for(0.4) == 0 and squarings_for(1.0) == 1 and squarings_for(1.01) == 2


def _assert_symbolic_equals_numeric(problem: VehicleProblem, designs: list[list[float]], rtol: float) -> None:
    """The symbolic objectives and constraints (casadi) at each design equal problem.evaluate (the
    numeric vehicle_rms) to ``rtol``, and their Jacobian equals central differences of evaluate
    (step 1e-4 relative, rtol 1e-5)."""
    import casadi as ca

    z = ca.MX.sym("x", len(problem.variables))
    F, C = problem.symbolic(z)
    # each entry is a list of smooth pieces whose maximum is the value (the contract's epigraph form)
    expr = ca.vertcat(*(ca.mmax(ca.vertcat(*symbolic_pieces(e))) for e in [*F, *C]))
    f = ca.Function("f", [z], [expr, ca.jacobian(expr, z)])
    for design in designs:
        x0 = np.array(design)
        value, jac = (np.array(v) for v in f(x0))
        ev = problem.evaluate(x0[None])
        np.testing.assert_allclose(value.ravel(), np.concatenate([ev.F[0], ev.C[0]]), rtol=rtol)
        for j in range(x0.size):
            h = 1e-4 * x0[j]
            up, down = x0.copy(), x0.copy()
            up[j] += h
            down[j] -= h
            eu, ed = problem.evaluate(up[None]), problem.evaluate(down[None])
            fd = (np.concatenate([eu.F[0], eu.C[0]]) - np.concatenate([ed.F[0], ed.C[0]])) / (2 * h)
            scale = np.abs(value.ravel()) / x0[j]  # derivative scale of each quantity
            np.testing.assert_allclose(jac[:, j], fd, rtol=1e-5, atol=1e-7 * scale.max())


def test_symbolic_objectives_and_gradient_equal_numeric_values_and_a_finite_difference():
    road = {"points": [{"class": "C", "speed": 20.0, "weight": 1.0}, {"class": "B", "speed": 12.0, "weight": 2.0}]}
    cons = {"sag": {"metric": "mount_sag", "max": 0.01}, "load": {"metric": "dynamic_load_ratio_worst", "max": 0.33},
            "rattle": {"metric": "motor_rattle_mean", "sigma": 3.0, "max": 0.015}}
    study = _study(road=road, objectives=["contact_force_worst", "pitch_accel", "pitch"], constraints=cons)
    _assert_symbolic_equals_numeric(VehicleProblem(study), [[2.5e4, 450.0, 7e4, 1800.0]], rtol=1e-10)


def test_symbolic_seat_comfort_objectives_equal_numeric_values_and_a_finite_difference():
    """The shipped study (driver seat, a_v objective): the symbolic objectives and constraints (ISO
    2631-1 filters appended in casadi) against problem.evaluate (the numeric vehicle_rms) and their
    Jacobian against central differences of it, at three designs across the box."""
    problem = VehicleProblem(load_study(VEHICLE))
    assert problem.objectives == ("contact_force_worst", "seat_comfort_av")
    designs = [[3.2e4, 1000.0, 3.2e4, 1000.0], [2.5e4, 450.0, 7e4, 1800.0], [4e5, 50.0, 8e3, 9e3]]
    _assert_symbolic_equals_numeric(problem, designs, rtol=1e-9)


def test_weighted_norm_bound_bounds_the_augmented_state_matrix_over_the_box():
    """weighted_norm_bound sets the squarings of e^{A_aug τ}: it must be ≥ ‖A_aug‖₁ (the numeric
    vehicle_rms augmented system) at every design in the box; sampled designs and the box corners."""
    import itertools

    from mounttune.metrics.vehicle_rms import WEIGHTED_OUTPUTS, weighted_system
    from mounttune.metrics.vehicle_symbolic import affine_vehicle, weighted_norm_bound

    problem = VehicleProblem(load_study(VEHICLE))
    low, high = ([getattr(v, k) for v in problem.variables] for k in ("low", "high"))
    aff = affine_vehicle(problem.vehicle, problem.motor, [v.name for v in problem.variables], ["seat_accel", "pitch_accel", "roll_accel"])
    X = np.vstack([np.random.default_rng(3).uniform(low, high, (40, 4)), np.array(list(itertools.product(*zip(low, high))))])
    spec = problem.vehicle_for(X)
    net = spec.network(problem.motor)
    ss = net.state_space([])
    for w, (src, weighting) in WEIGHTED_OUTPUTS.items():
        c, d, _ = net.output_matrices([o for o in spec.outputs(problem.motor, net) if o.name == src], ss.A, ss.B)
        assert np.all(d == 0.0)  # no direct road term: B_aug = [B; 0]
        big_a = weighted_system(ss.A, ss.B, c[..., 0, :], d[..., 0, :], weighting)[0]
        norms = np.linalg.norm(big_a, 1, axis=(-2, -1))
        bound = weighted_norm_bound(aff, src, weighting, high)
        assert np.all(norms <= bound) and bound < 3.0 * norms.max(), w  # valid, and not uselessly loose


# ----- the seat: comfort objectives of vehicle studies ---------------------------------------------
# A seat written here (not a preset), front and rear mounts different: the study must give exactly
# vehicle_rms of this vehicle built by hand (the weighted outputs themselves are checked against a
# hand-assembled model and quadrature in tests/test_vehicle_seat.py).
SEAT_TABLE = {"k": 5.2e4, "c": 950.0, "mass": 82.0, "x": 0.35, "y": -0.36}
SEAT_OBJECTIVES = ["seat_comfort_av", "seat_accel_wk", "pitch_accel_we", "roll_accel_we", "seat_accel"]


def _seat_spec(motor="suspended", seat=None, **values):
    return vehicle_preset("small-ev", "seed-low", motor).with_(seat=seat or Seat(**SEAT_TABLE), **values)


def test_seat_study_gives_exactly_the_seat_outputs_of_the_hand_built_vehicle():
    cons = {"cushion": {"metric": "seat_travel", "sigma": 3.0, "max": 0.02}}
    study = _study(car={"seat": dict(SEAT_TABLE)}, objectives=SEAT_OBJECTIVES, constraints=cons)
    X = np.array([[2.5e4, 400.0, 9e4, 2500.0], [6e4, 1500.0, 1.5e4, 200.0]])
    ev = VehicleProblem(study).evaluate(X)
    spec = _seat_spec(k3_front=X[:, 0], c3_front=X[:, 1], k3_rear=X[:, 2], c3_rear=X[:, 3])
    ref = vehicle_rms(spec, "suspended", RoadSpectrum.iso("C", 20.0), SEAT_OBJECTIVES + ["seat_travel"], "independent").values
    for j, o in enumerate(SEAT_OBJECTIVES):
        np.testing.assert_array_equal(ev.F[:, j], ref[o], err_msg=o)
    np.testing.assert_array_equal(ev.C[:, 0], 3.0 * ref["seat_travel"])
    # ISO 2631-1 §8.2.3 (Table 1 of the standard): seat-surface factors 1 (z), 0.63 (rx = roll), 0.40 (ry = pitch)
    av2 = ev.F[:, 1] ** 2 + 0.63**2 * ev.F[:, 3] ** 2 + 0.40**2 * ev.F[:, 2] ** 2
    np.testing.assert_allclose(ev.F[:, 0], np.sqrt(av2), rtol=1e-12)
    assert np.all(ev.F[:, 3] != ev.F[:, 2])  # roll and pitch differ: a swapped factor pair would fail above


def test_seat_preset_reaches_the_problem_and_every_baseline():
    study = _study(car={"seat": "driver"}, objectives=["contact_force_worst", "seat_comfort_av"],
                   baselines={"include": ["integral", "detached", "nominal"]})
    assert study.vehicle.seat == DRIVER_SEAT
    base = VehicleProblem(study).evaluate_baselines()
    for name, motor in (("integral", "integral"), ("detached", "detached"), ("nominal", "suspended")):
        r = vehicle_rms(_seat_spec("suspended", DRIVER_SEAT), motor, RoadSpectrum.iso("C", 20.0), PER_WHEEL + ["seat_comfort_av"])
        assert base[name].F[0, 0] == max(float(r.values[o]) for o in PER_WHEEL), name
        assert base[name].F[0, 1] == float(r.values["seat_comfort_av"]), name
    # the seat's reaction on the body changes the wheel loads: without it the baselines differ
    bare = VehicleProblem(_study(baselines={"include": ["integral"]})).evaluate_baselines()
    assert bare["integral"].F[0, 0] != base["integral"].F[0, 0]


def test_seat_is_part_of_the_study_definition_and_fingerprint():
    from mounttune.commands.study import definition

    plain, driver = _study(), _study(car={"seat": "driver"})
    other = _study(car={"seat": {"preset": "driver", "mass": 95.0}})
    prints = {VehicleProblem(s).fingerprint() for s in (plain, driver, other)}
    assert len(prints) == 3
    assert definition(driver)["car"]["seat_mass"] == 75.0 and definition(other)["car"]["seat_mass"] == 95.0
    assert "seat_mass" not in definition(plain)["car"]
    assert "seat driver" in driver.car_label and "occupant 95 kg" in other.car_label


@pytest.mark.parametrize("metric", ["seat_comfort_av", "seat_accel_wk", "pitch_accel_we", "roll_accel_we", "seat_accel", "seat_travel"])
def test_seat_metric_without_a_seat_says_to_add_one(metric):
    with pytest.raises(InputError, match=f'objectives must name a metric of the vehicle: seat metrics need a seat, add seat = "driver".*got \'{metric}\''):
        _study(objectives=["contact_force_worst", metric])
    cons = {"c": {"metric": metric, "max": 1.0}}
    with pytest.raises(InputError, match="constraints.c.metric must name a metric of the vehicle: seat metrics need a seat"):
        _study(constraints=cons)


@pytest.mark.parametrize(
    "seat, message",
    [
        ("passenger", "car.seat must be a seat preset (driver) or a [car.seat] table"),
        (3.0, "car.seat must be a table (preset, k, c, mass, x, y), got 3.0"),
        ({"k": 5e4, "c": 900.0, "mass": 80.0, "z": 0.5}, "car.seat field must be one of preset, k, c, mass, x, y, got 'z'"),
        ({"k": -5e4, "c": 900.0, "mass": 80.0}, "car.seat.k must be a finite number in [1, 1e10] N/m, got -50000.0"),
        ({"k": 5e4, "c": "soft", "mass": 80.0}, "car.seat.c must be a number (SI units), got 'soft'"),
        ({"k": 5e4, "mass": 80.0}, "car.seat must give k, c and mass or a seat preset (missing c)"),
        ({"preset": "rear-bench"}, "car.seat.preset must be one of driver"),
        ({"preset": "driver", "y": 5e3}, "car.seat.y must be a finite number in [-1000, 1000] m, got 5000.0"),
    ],
)
def test_bad_car_seat_names_the_field(seat, message):
    with pytest.raises(InputError, match=re.escape(message)) as info:
        _study(car={"seat": seat})
    assert "\n" not in str(info.value)


def test_seat_in_a_quarter_car_study_and_bad_seat_on_the_command_line_exit_2(tmp_path):
    with pytest.raises(InputError, match=r'car.seat must be given only for a vehicle study \(\[car\] model = "vehicle"\)'):
        parse_study({"car": {"seat": "driver"}, "variables": {"k3": {"low": 1e4, "high": 1e5}}})
    study = tmp_path / "v.toml"
    study.write_text(VEHICLE.read_text().replace('seat = "driver"', 'seat = { k = 5e4, c = 900.0, mass = -80.0 }'))
    r = _cli("pareto", str(study), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "car.seat.mass must be" in r.stderr and "-80.0" in r.stderr
    assert not (tmp_path / "out").exists()


def test_report_comfort_cell_is_the_seats_a_v_or_na_without_a_seat():
    from mounttune.metrics.comfort import comfort_reaction
    from mounttune.review.designs import vehicle_road_holding as _vehicle_road_holding

    study = _study()
    bare = _vehicle_road_holding(study.vehicle, "suspended", study)
    assert bare["comfort_value"] is None and bare["comfort"].startswith("n/a (no seat")
    seated = _vehicle_road_holding(_seat_spec(), "suspended", study)
    ref = float(vehicle_rms(_seat_spec(), "suspended", RoadSpectrum.iso("C", 20.0), ["seat_comfort_av"]).values["seat_comfort_av"])
    assert seated["comfort_value"] == ref and seated["comfort"] == comfort_reaction(ref)


# ----- IPOPT on a vehicle study: worst-wheel metrics as an epigraph --------------------------------
def test_worst_wheel_pieces_are_the_wheels_and_their_max_is_the_numeric_value():
    import casadi as ca

    cons = {"load": {"metric": "dynamic_load_ratio_worst", "max": 0.33}, "sag": {"metric": "mount_sag", "max": 0.01}}
    problem = VehicleProblem(_study(constraints=cons))
    z = ca.MX.sym("x", 4)
    F, C = problem.symbolic(z)
    # one piece per wheel (contact_force_worst, dynamic_load_ratio_worst), one per axle (mount_sag),
    # one for cg_accel; an asymmetric design so that no two wheels are equal
    assert [len(symbolic_pieces(e)) for e in [*F, *C]] == [4, 1, 4, 2]
    x0 = np.array([2.5e4, 450.0, 7e4, 1800.0])
    pieces = [np.array(ca.Function("p", [z], [ca.vertcat(*symbolic_pieces(e))])(x0)).ravel() for e in [*F, *C]]
    # the per-wheel pieces against the numeric per-wheel RMS (vehicle_rms, eigenbasis path)
    res = vehicle_rms(problem.vehicle_for(x0[None]), "suspended", problem._spectra[20.0], PER_WHEEL, "independent")
    np.testing.assert_allclose(pieces[0], [float(np.asarray(res.values[w]).ravel()[0]) for w in PER_WHEEL], rtol=1e-10)
    ev = problem.evaluate(x0[None])
    np.testing.assert_allclose([p.max() for p in pieces], np.concatenate([ev.F[0], ev.C[0]]), rtol=1e-10)


def _shared_mount_study():
    """Shared k3, c3 on all four corners (2 variables), the shipped study's objectives and constraints."""
    shipped = load_study(VEHICLE)
    variables = {"k3": {"low": 5e3, "high": 5e5}, "c3": {"low": 10.0, "high": 1e4}}
    cons = {c.name: {"metric": c.metric, "sigma": c.sigma, "max": c.limit} for c in shipped.constraints}
    return _study(variables=variables, constraints=cons, road={"class": "C", "speed": 20.0})


def test_ipopt_vehicle_front_is_exact_feasible_and_not_dominated_by_a_fine_grid():
    problem = VehicleProblem(_shared_mount_study())
    front = optimize(problem, "ipopt", {"points": 4, "coarse": 8})
    # converged by value: the status of a near-degenerate last point (full tolerance or its acceptable
    # level) depends on the BLAS; optimality and feasibility are asserted below
    assert len(front.status) == 4 and set(front.status) <= CONVERGED
    # the front's objectives are the numeric exact RMS at the returned designs
    ev = problem.evaluate(front.X)
    np.testing.assert_allclose(front.F, ev.F, rtol=1e-9)
    assert np.all(violation(ev.C, problem.limits) == 0)
    # independent reference: a 120 x 120 geometric grid of the same box (brute force, no derivatives);
    # grid step 4.0 % in k3 and 6.0 % in c3, so a grid design may beat an optimum by discretisation only
    # if it is worse elsewhere: no feasible grid design is better than a front design in both
    # objectives by more than 1e-6 relative
    k3, c3 = np.meshgrid(np.geomspace(5e3, 5e5, 120), np.geomspace(10.0, 1e4, 120))
    grid = problem.evaluate(np.column_stack([k3.ravel(), c3.ravel()]))
    ok = violation(grid.C, problem.limits) == 0
    G = grid.F[ok]
    for f in front.F:
        assert not np.any(np.all(G < f * (1 - 1e-6), axis=1)), f
    # the worst-wheel anchor reaches the grid's best worst-wheel force (the epigraph removes the kink)
    assert front.F[:, 0].min() <= G[:, 0].min() * (1 + 1e-9)


# ----- IPOPT's objective pieces over operating points ----------------------------------------------
VEHICLE_STUDY = Path(__file__).resolve().parents[1] / "studies" / "vehicle.toml"


def _vehicle_study_with_points(tmp_path: Path, points: int, objectives: str | None = None) -> Path:
    """studies/vehicle.toml with ``points`` operating points (ISO B/C, 10, 13, … m/s, equal weights)."""
    rows = ",\n".join(f'  {{ class = "{"BC"[i % 2]}", speed = {10.0 + 3 * i}, weight = 1.0 }}' for i in range(points))
    text = VEHICLE_STUDY.read_text(encoding="utf-8").replace('[road]\nclass = "C"\nspeed = 20.0', f"[road]\npoints = [\n{rows}\n]")
    assert "points = [" in text
    if objectives is not None:
        text = re.sub(r"^objectives = .*$", f"objectives = {objectives}", text, count=1, flags=re.M)
    path = tmp_path / f"vehicle-{points}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def test_objective_pieces_count_what_symbolic_builds(tmp_path: Path) -> None:
    """The count made without casadi equals the pieces symbolic() returns: a worst-wheel objective
    over 3 operating points is one choice of wheel per point, 4·4·4 = 64; a_v at the seat is one."""
    import casadi as ca

    problem = VehicleProblem(load_study(_vehicle_study_with_points(tmp_path, 3, '["contact_force_worst", "seat_comfort_av", "motor_rattle_mean"]')))
    assert problem.objective_pieces() == {"contact_force_worst": 64, "seat_comfort_av": 1, "motor_rattle_mean": 1}
    F, _ = problem.symbolic(ca.MX.sym("x", len(problem.variables)))
    assert [len(symbolic_pieces(f)) for f in F] == [64, 1, 1]


def test_ipopt_refuses_too_many_objective_pieces_before_any_work(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    """7 operating points: 4^7 = 16384 pieces of the worst-wheel objective > 4096, one line naming
    road.points, exit 2, before the coarse grid is evaluated or a casadi expression is built, nothing
    written; 6 points (4^6 = 4096) pass the check."""
    from mounttune.cli import main
    from mounttune.optimizers.ipopt import MAX_PIECES

    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("work started")

    monkeypatch.setattr(VehicleProblem, "evaluate", never)
    monkeypatch.setattr(VehicleProblem, "symbolic", never)
    study = _vehicle_study_with_points(tmp_path, 7)
    out = tmp_path / "out"
    assert main(["pareto", str(study), "--optimizer", "ipopt", "--out", str(out), "--no-plot"]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mounttune: error: road.points must ") and lines[0].endswith("got 7")
    assert "4^7 = 16384" in lines[0] and "at most 4096" in lines[0] and "ipopt" in lines[0]
    assert captured.out == "" and not out.exists()
    VehicleProblem(load_study(_vehicle_study_with_points(tmp_path, 6))).check_pieces(MAX_PIECES, "ipopt")
    with pytest.raises(InputError, match="road.points"):
        VehicleProblem(load_study(_vehicle_study_with_points(tmp_path, 7))).check_pieces(MAX_PIECES, "ipopt")
