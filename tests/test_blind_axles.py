"""Blind spots of issue 24 (1/3): front/rear assignment of per-axle quantities, and the road-level
ratio between a vehicle study's operating points.

Every expected value is written by hand, with its source in a comment:

* static wheel loads of a car that is symmetric left/right: heave and pitch equilibrium of the
  body alone fix the two axle loads (lever rule, F_front = m·g·lr/(lf + lr)), whatever the springs;
  each wheel then adds its own and its motor's weight (a detached motor sits above its wheel, so it
  loads that wheel by its weight as well);
* ISO 8608 road classes step by a factor 4 in Gd(n0) (A 16e-6, B 64e-6, C 256e-6 m³, ISO 8608:2016
  Table 1), and an RMS response of a linear car is proportional to the square root of the road's
  white velocity PSD S_u = (2π n0)²·Gd(n0)·v: at the same speed, class B gives half class C's RMS.

The car is deliberately asymmetric (lf ≠ lr, different front and rear wheels, tyres, suspensions
and mounts), so that a front/rear swap changes a number.
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mounttune.design.study import parse_study
from mounttune.design.vehicle_problem import VehicleProblem
from mounttune.metrics.vehicle_rms import vehicle_rms
from mounttune.metrics.vehicle_symbolic import affine_vehicle, symbolic_static_loads
from mounttune.models.nonsmooth import NonSmooth, vehicle_elements
from mounttune.models.vehicle import CORNERS, VehicleSpec
from mounttune.road.spectrum import RoadSpectrum

ROOT = Path(__file__).resolve().parents[1]
G0 = 9.80665  # standard gravity (ISO 80000-3), m/s²

# the asymmetric car: body 1200 kg, mass centre 1.0 m behind the front axle and 1.6 m ahead of the rear
BODY = dict(sprung_mass=1200.0, pitch_inertia=1900.0, roll_inertia=380.0, lf=1.0, lr=1.6, track=1.5)
FRONT = {"m_wheel": 40.0, "k1": 2.0e5, "k2": 2.0e4, "k3": 4.0e4, "c3": 800.0}
REAR = {"m_wheel": 30.0, "k1": 1.6e5, "k2": 1.4e4, "k3": 2.5e4, "c3": 1300.0}
M_MOTOR = 20.0


def asym_spec() -> VehicleSpec:
    return VehicleSpec(m_wheel=35.0, m_motor=M_MOTOR, k1=1.8e5, c1=50.0, k2=1.6e4, c2=1496.0, k3=3.2e4, c3=1000.0,
                       front=FRONT, rear=REAR, **BODY)  # type: ignore[arg-type]


# hand arithmetic (lever rule): body share per front wheel 1200·1.6/(2·2.6), per rear wheel 1200·1.0/(2·2.6)
HAND_LOADS = {
    "fl": G0 * (1200.0 * 1.6 / 5.2 + 40.0 + 20.0),  # = 4209.3 N
    "fr": G0 * (1200.0 * 1.6 / 5.2 + 40.0 + 20.0),
    "rl": G0 * (1200.0 * 1.0 / 5.2 + 30.0 + 20.0),  # = 2753.4 N
    "rr": G0 * (1200.0 * 1.0 / 5.2 + 30.0 + 20.0),
}


@pytest.mark.parametrize("motor", ["suspended", "integral", "detached"])
def test_static_wheel_loads_of_an_asymmetric_car_are_the_lever_rule(motor: str) -> None:
    loads = asym_spec().static_wheel_loads(motor)
    for c in CORNERS:
        assert float(np.asarray(loads[c])) == pytest.approx(HAND_LOADS[c], rel=1e-9), c


def test_tyre_lift_off_elements_use_their_own_wheels_static_load() -> None:
    """The lift-off switching function is h = Ft − W (models/nonsmooth.py): its constant part is −W
    of that wheel, the hand-written lever-rule load."""
    els = [e for e in vehicle_elements(asym_spec(), "suspended", NonSmooth()) if e.kind == "liftoff"]
    assert sorted(e.corner for e in els) == sorted(CORNERS)
    for e in els:
        assert float(np.asarray(e.hc)) == pytest.approx(-HAND_LOADS[e.corner], rel=1e-9), e.corner


AXLE_VARIABLES = ("k3_front", "c3_front", "k3_rear", "c3_rear")


def test_symbolic_static_loads_follow_the_axle_of_each_tyre() -> None:
    """The IPOPT problem's loads (−k1·q_w from K(x) q = f_gravity, casadi) with different front and
    rear tyres: the same hand-written lever-rule loads at any mount (the loads are statically fixed)."""
    import casadi as ca

    aff = affine_vehicle(asym_spec(), "suspended", AXLE_VARIABLES, [f"contact_force_{c}" for c in CORNERS])
    z = ca.MX.sym("x", 4)
    loads = symbolic_static_loads(aff, z)
    f = ca.Function("loads", [z], [ca.vertcat(*(loads[c] for c in CORNERS))])
    for x in ([4.0e4, 800.0, 2.5e4, 1300.0], [1.0e4, 300.0, 9.0e4, 2500.0]):
        np.testing.assert_allclose(np.array(f(x)).ravel(), [HAND_LOADS[c] for c in CORNERS], rtol=1e-9)


def _asym_problem(constraints: dict) -> VehicleProblem:
    data = {
        "name": "asym", "objectives": ["contact_force_worst", "cg_accel"],
        "car": {"model": "vehicle", "preset": "seed-low", "motor": "suspended", "tracks": "independent"},
        "road": {"class": "C", "speed": 20.0}, "constraints": constraints,
        "variables": {v: {"low": 5e3 if v.startswith("k") else 10.0, "high": 5e5 if v.startswith("k") else 1e4} for v in AXLE_VARIABLES},
    }
    study = parse_study(data)
    return VehicleProblem(dataclasses.replace(study, vehicle=asym_spec()))


def test_symbolic_per_wheel_load_ratio_and_axle_sag_of_an_asymmetric_car() -> None:
    """IPOPT's pieces: dynamic_load_ratio_worst per wheel = RMS contact force (numeric eigenbasis path,
    vehicle_rms) over the hand-written load of that wheel; mount_sag per axle = m3·g/k3 of that axle
    (hand arithmetic), at a design whose front and rear mounts differ."""
    import casadi as ca

    cons = {"load": {"metric": "dynamic_load_ratio_worst", "max": 0.5}, "sag": {"metric": "mount_sag", "max": 0.02}}
    problem = _asym_problem(cons)
    z = ca.MX.sym("x", 4)
    _, C = problem.symbolic(z)
    x0 = np.array([2.5e4, 450.0, 7.0e4, 1800.0])  # k3_front, c3_front, k3_rear, c3_rear
    load_pieces = np.array(ca.Function("p", [z], [ca.vertcat(*C[0])])(x0)).ravel()
    sag_pieces = np.array(ca.Function("s", [z], [ca.vertcat(*C[1])])(x0)).ravel()
    spec = asym_spec().with_(k3_front=x0[0], c3_front=x0[1], k3_rear=x0[2], c3_rear=x0[3])
    res = vehicle_rms(spec, "suspended", RoadSpectrum.iso("C", 20.0), [f"contact_force_{c}" for c in CORNERS], "independent")
    expected = [float(np.ravel(res.values[f"contact_force_{c}"])[0]) / HAND_LOADS[c] for c in CORNERS]
    np.testing.assert_allclose(load_pieces, expected, rtol=1e-8)
    # the two axles' sag, m3·g/k3: 20·9.80665/2.5e4 = 7.85 mm (front), 20·9.80665/7e4 = 2.80 mm (rear)
    np.testing.assert_allclose(sorted(sag_pieces), sorted([20.0 * G0 / 2.5e4, 20.0 * G0 / 7.0e4]), rtol=1e-12)
    # and the numeric problem on the same design: the worst of those (front sag, its worst wheel)
    ev = problem.evaluate(x0[None])
    assert ev.C[0, 1] == pytest.approx(20.0 * G0 / 2.5e4, rel=1e-12)
    assert ev.C[0, 0] == pytest.approx(max(expected), rel=1e-8)


def test_vehicle_numeric_load_ratio_per_wheel_uses_that_wheels_load() -> None:
    """The numeric problem's dynamic_load_ratio_<c> = RMS contact force of wheel c / its hand-written load."""
    cons = {f"l{c}": {"metric": f"dynamic_load_ratio_{c}", "max": 0.5} for c in CORNERS}
    problem = _asym_problem(cons)
    x0 = np.array([2.5e4, 450.0, 7.0e4, 1800.0])
    ev = problem.evaluate(x0[None])
    spec = asym_spec().with_(k3_front=x0[0], c3_front=x0[1], k3_rear=x0[2], c3_rear=x0[3])
    res = vehicle_rms(spec, "suspended", RoadSpectrum.iso("C", 20.0), [f"contact_force_{c}" for c in CORNERS], "independent")
    expected = [float(np.ravel(res.values[f"contact_force_{c}"])[0]) / HAND_LOADS[c] for c in CORNERS]
    np.testing.assert_allclose(ev.C[0], expected, rtol=1e-10)


# ----- the road level between a vehicle study's operating points ----------------------------------------
def _vehicle_study(points: list[dict]) -> VehicleProblem:
    data = tomllib.loads((ROOT / "studies" / "vehicle.toml").read_text())
    data["road"] = {"points": points}
    return VehicleProblem(parse_study(data))


def test_vehicle_points_at_one_speed_scale_by_the_iso_class_and_constraints_take_the_worst() -> None:
    """Points ISO B then C at 20 m/s, equal weights. By ISO 8608 (class step ×4 in Gd) every RMS at B
    is half that at C, so: each constraint (the worst point) equals the C-only study's, and each
    objective sqrt((m_B² + m_C²)/2) = m_C·sqrt(5/8). The mildest point is listed first."""
    X = np.array([[3.2e4, 1000.0, 3.2e4, 1000.0], [2.0e4, 400.0, 9.0e4, 3000.0]])
    mixed = _vehicle_study([{"class": "B", "speed": 20.0, "weight": 1.0}, {"class": "C", "speed": 20.0, "weight": 1.0}]).evaluate(X)
    only_c = _vehicle_study([{"class": "C", "speed": 20.0, "weight": 1.0}]).evaluate(X)
    only_b = _vehicle_study([{"class": "B", "speed": 20.0, "weight": 1.0}]).evaluate(X)
    np.testing.assert_allclose(only_b.F, 0.5 * only_c.F, rtol=1e-9)  # the ISO class step, hand
    np.testing.assert_allclose(mixed.F, only_c.F * np.sqrt(5.0 / 8.0), rtol=1e-9)
    # constraints: sigma·RMS metrics at C; mount_sag (static) is the same at every point
    np.testing.assert_allclose(mixed.C, only_c.C, rtol=1e-9)


def test_a_car_per_axle_value_that_is_also_a_variable_takes_a_batch() -> None:
    """Found by the tests above: VehicleSpec.with_ compared the per-axle dicts with ``!=``, which on
    an array of designs is elementwise and raised ("truth value of an array is ambiguous") when the
    car already set the same per-axle fields, e.g. [car] k3_front with variables k3_front and c3.
    Each design of a batch must equal the same design evaluated alone."""
    data = {
        "name": "axle-override", "objectives": ["contact_force_worst", "cg_accel"],
        "car": {"model": "vehicle", "motor": "suspended", "k3_front": 4.0e4},
        "road": {"class": "C", "speed": 20.0}, "constraints": {"sag": {"metric": "mount_sag", "max": 0.02}},
        "variables": {"k3_front": {"low": 5e3, "high": 5e5}, "c3": {"low": 10.0, "high": 1e4}},
    }
    problem = VehicleProblem(parse_study(data))
    X = np.array([[3.0e4, 500.0], [6.0e4, 900.0]])
    ev = problem.evaluate(X)
    for i in range(2):
        one = problem.evaluate(X[i : i + 1])
        np.testing.assert_allclose(ev.F[i], one.F[0], rtol=1e-12)
    # the sag constraint is the softer axle's: front k3 from the design, rear the preset's 32 kN/m
    np.testing.assert_allclose(ev.C[:, 0], [20.0 * G0 / 3.0e4, 20.0 * G0 / 3.2e4], rtol=1e-12)


def test_vehicle_road_holding_worst_wheel_is_the_largest_lift_off_probability() -> None:
    """Per wheel Φ(−W/σ) = ½·erfc(W/(σ√2)) with the hand-written load W of that wheel, and the vehicle's
    lift-off probability the worst (largest) of the four, not their mean; a rough road (ISO E at
    20 m/s) so that the probabilities are not negligible."""
    import math

    res = vehicle_rms(asym_spec(), "suspended", RoadSpectrum.iso("E", 20.0), [f"contact_force_{c}" for c in CORNERS], "independent")
    rh = res.road_holding()
    per = {c: 0.5 * math.erfc(HAND_LOADS[c] / (float(res.values[f"contact_force_{c}"]) * math.sqrt(2.0))) for c in CORNERS}
    for c in CORNERS:
        assert float(rh[f"lift_off_probability_{c}"]) == pytest.approx(per[c], rel=1e-9)
        assert float(rh[f"dynamic_load_ratio_{c}"]) == pytest.approx(float(res.values[f"contact_force_{c}"]) / HAND_LOADS[c], rel=1e-9)
    assert max(per.values()) > 1.5 * min(per.values())  # the wheels differ: max and mean tell apart
    assert float(rh["lift_off_probability"]) == pytest.approx(max(per.values()), rel=1e-9)
