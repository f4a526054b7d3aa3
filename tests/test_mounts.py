"""Mount networks (Kelvin–Voigt, generalised Maxwell, inerter layouts), the mount fit and ``fit-mount``.

References are independent of the code under test:

* dynamic stiffnesses written out by hand from the layouts' element laws (springs k·x, dampers c·ẋ,
  inerters b·ẍ; elements in series add compliances);
* hand-written M, C, K of the quarter car with an inerter, states relative to the road, and
  scipy's Lyapunov solver for the variance under white road velocity;
* frequency-domain quadrature of ∫|H(f)|² S_u df with the quarter car's 3×3 complex dynamic
  stiffness matrix solved per frequency and the mount's K*(f) taken from a function (analytic, or
  the measured table interpolated by np.interp), not from the fitted network;
* the road level S_u = (2π n0)² Gd(n0) v, ISO 8608 class C (Gd(n0) = 256e-6 m³, n0 = 0.1 cycles/m)
  at 20 m/s, written here from the standard.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from mounttune.errors import InputError
from mounttune.metrics.exact import exact_variance, symbolic_variances
from mounttune.metrics.rms import rms
from mounttune.models.mounts import (
    GeneralisedMaxwell,
    InerterParallel,
    InerterSeries,
    KelvinVoigt,
    mount_from_table,
    mount_to_toml,
)
from mounttune.models.network import Network, Output, Term
from mounttune.models.quarter import preset
from mounttune.road.spectrum import RoadSpectrum

SPECTRUM = RoadSpectrum.iso("C", 20.0)
S_U = (2 * math.pi * 0.1) ** 2 * 256e-6 * 20.0  # single-sided road-velocity PSD, m²/s²/Hz
# seed-low suspended car (seed Table I, III, §IV): written out, not read from the presets
M1, M2, M3, K1, C1, K2, C2 = 30.0, 330.0, 20.0, 180000.0, 50.0, 16000.0, 1496.0
GM = GeneralisedMaxwell(30000.0, ((20000.0, 200.0), (12000.0, 30.0), (5000.0, 2.0)), c0=150.0)


def gm_by_hand(f: np.ndarray) -> np.ndarray:
    """K*(j2πf) of GM: spring ∥ dashpot ∥ three spring–damper series pairs (compliances add)."""
    s = 2j * np.pi * f
    out = 30000.0 + 150.0 * s
    for k, c in ((20000.0, 200.0), (12000.0, 30.0), (5000.0, 2.0)):
        out = out + 1.0 / (1.0 / k + 1.0 / (c * s))
    return out


# ----- the network realisations ------------------------------------------------------------------
def test_spec_constants_match_preset() -> None:
    car = preset("seed-low", "suspended")
    assert (car.m1, car.m2, car.m3, car.k1, car.c1, car.k2, car.c2) == (M1, M2, M3, K1, C1, K2, C2)
    assert SPECTRUM.white_velocity_psd == pytest.approx(S_U, rel=1e-14)


def test_default_mount_is_bit_for_bit_the_old_car() -> None:
    """mount=None and an explicit Kelvin–Voigt build the same matrices; the repr is unchanged."""
    car = preset("seed-low", "suspended")
    kv = car.with_(mount=KelvinVoigt())
    assert "mount" not in repr(car) and "KelvinVoigt" in repr(kv)
    a, b = car.network().matrices(), kv.network().matrices()
    for key in a:
        assert np.array_equal(a[key], b[key])
    va = exact_variance(car, SPECTRUM, car.output_names())
    vb = exact_variance(kv, SPECTRUM, car.output_names())
    assert all(np.array_equal(va[n], vb[n]) for n in va)


def _probe(mount, k3, c3):  # type: ignore[no-untyped-def]
    """A hub on a spring to the road and a motor, with the mount between; outputs F and x1 − x3."""
    net = Network()
    net.coordinate("x1", 10.0).coordinate("x3", 20.0)
    net.spring("ground", "x1", "road", 1.0e5)
    terms = mount.add_to(net, "x1", "x3", k3, c3)
    outs = [Output("force", "N", terms), Output("gap", "m", (Term({"x1": 1.0, "x3": -1.0}, 0),))]
    return net, outs


@pytest.mark.parametrize(
    "mount, k3, c3, by_hand",
    [
        (GM, 30000.0, 382.0, gm_by_hand),
        # the same shape scaled, stiffnesses × 2 and dampings × 1/2: every term of K* doubles at
        # a quarter of the frequency (k0 → 2k0; c0 s → 2·c0(s/4); 1/(1/2k + 2/cs) = 2/(1/k + 4/cs))
        (GM, 60000.0, 191.0, lambda f: 2.0 * gm_by_hand(f / 4.0)),
        (InerterParallel(4.0), 30000.0, 500.0, lambda f: 30000.0 + 500.0 * (2j * np.pi * f) + 4.0 * (2j * np.pi * f) ** 2),
        (InerterSeries(4.0), 30000.0, 500.0, lambda f: 30000.0 + 1.0 / (1.0 / (500.0 * 2j * np.pi * f) + 1.0 / (4.0 * (2j * np.pi * f) ** 2))),
    ],
)
def test_realisation_matches_dynamic_stiffness(mount, k3, c3, by_hand) -> None:  # type: ignore[no-untyped-def]
    """Transfer polynomials, state space and ``stiffness`` all give the hand-written K*(s)."""
    f = np.geomspace(1e-2, 1e3, 60)
    s = 2j * np.pi * f
    net, outs = _probe(mount, k3, c3)
    tr = net.transfer(outs, stationary={"force": True, "gap": True})
    k_tf = tr.num["force"](s) / tr.num["gap"](s)
    ss = net.state_space(outs)
    h = ss.frequency_response(f)[..., 0]
    k_ss = h[:, 0] / h[:, 1]
    ref = by_hand(f)
    np.testing.assert_allclose(k_tf, ref, rtol=1e-9)
    np.testing.assert_allclose(k_ss, ref, rtol=1e-9)
    np.testing.assert_allclose(mount.stiffness(f, k3, c3), ref, rtol=1e-12)


def test_massless_nodes_are_first_order_states() -> None:
    """Three Maxwell nodes add three states (positions only), not six; no fictitious mass."""
    net, outs = _probe(GM, 30000.0, 382.0)
    assert net.massless() == ["mount_node1", "mount_node2", "mount_node3"]
    ss = net.state_space(outs)
    assert ss.A.shape == (2 * 2 + 3, 2 * 2 + 3)
    assert [s for s in ss.states if "mount_node" in s] == ["mount_node1-static", "mount_node2-static", "mount_node3-static"]
    # the polynomial denominator has degree 2·2 + 3 = 7: one per first-order node
    assert net.transfer(outs, stationary={"force": True, "gap": True}).den.degree == 7


def _lyapunov_variance(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    p = scipy.linalg.solve_continuous_lyapunov(a, -b @ b.T)
    return 0.5 * S_U * np.diag(c @ p @ c.T)


def _inerter_parallel_state_space(k3: float, c3: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """A, B of the hand-written inerter-parallel quarter car (see the test below), states (y, v)."""
    mm = np.array([[M1 + b, 0, -b], [0, M2, 0], [-b, 0, M3 + b]])
    kk = np.array([[K1 + K2 + k3, -K2, -k3], [-K2, K2, 0], [-k3, 0, k3]])
    cc = np.array([[C1 + C2 + c3, -C2, -c3], [-C2, C2, 0], [-c3, 0, c3]])
    minv = np.linalg.inv(mm)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ kk, -minv @ cc]])
    bb = np.concatenate([-np.ones(3), minv @ np.array([C1, 0, 0])])[:, None]
    return a, bb


def test_inerter_parallel_exact_rms_matches_lyapunov() -> None:
    """Hand-written quarter car with an inerter b between hub and motor, states relative to the road.

    M = [[m1+b, 0, −b], [0, m2, 0], [−b, 0, m3+b]] (the inerter's b·(ẍ1 − ẍ3) on both), y = x − x0,
    v = ẋ: ẏ = v − u, M v̇ = −K y − C v + [c1, 0, 0]ᵀ u (C v includes c1 ẋ1).
    """
    k3, c3, b = 40000.0, 800.0, 6.0
    a, bb = _inerter_parallel_state_space(k3, c3, b)
    outputs = {
        "contact_force": [K1, 0, 0, 0, 0, 0],
        "suspension_travel": [-1, 1, 0, 0, 0, 0],
        "motor_rattle": [-1, 0, 1, 0, 0, 0],
        "body_accel": (a[4]).tolist(),  # ẍ2 has no road-velocity feedthrough (bb[4] = 0)
    }
    assert bb[4, 0] == 0.0
    ref = _lyapunov_variance(a, bb, np.array(list(outputs.values())))
    car = preset("seed-low", "suspended", k3=k3, c3=c3).with_(mount=InerterParallel(b))
    res = rms(car, SPECTRUM, list(outputs))
    for name, v in zip(outputs, ref):
        assert res.values[name] ** 2 == pytest.approx(v, rel=1e-10), name
    # the inerter passes wheel acceleration (with c1 > 0 it has a road-velocity feedthrough) to the motor
    assert rms(car, SPECTRUM, ["motor_accel"]).values["motor_accel"] == math.inf


def test_inerter_series_exact_rms_matches_lyapunov() -> None:
    """Damper c3 hub→node, inerter b node→motor, spring k3 hub→motor; the node has no spring.

    States: y1, y2, y3 (relative to the road) and v1, v2, v3, vn. M = diag(m1, m2) ⊕ [[m3+b, −b],
    [−b, b]] on (x3, node); the damper couples x1 and the node. Mount force on the motor
    k3(x1 − x3) + c3(ẋ1 − ẋn) (the damper's force is the inerter's: the node has no mass).
    """
    k3, c3, b = 40000.0, 800.0, 6.0
    mm = np.array([[M1, 0, 0, 0], [0, M2, 0, 0], [0, 0, M3 + b, -b], [0, 0, -b, b]])
    ky = np.array([[K1 + K2 + k3, -K2, -k3], [-K2, K2, 0], [-k3, 0, k3], [0, 0, 0]])  # 4 rows × y
    cc = np.array([[C1 + C2 + c3, -C2, 0, -c3], [-C2, C2, 0, 0], [0, 0, 0, 0], [-c3, 0, 0, c3]])
    minv = np.linalg.inv(mm)
    a = np.zeros((7, 7))
    a[:3, 3:6] = np.eye(3)
    a[3:, :3] = -minv @ ky
    a[3:, 3:] = -minv @ cc
    bb = np.concatenate([-np.ones(3), minv @ np.array([C1, 0, 0, 0])])[:, None]
    outputs = {
        "contact_force": [K1, 0, 0, 0, 0, 0, 0],
        "motor_rattle": [-1, 0, 1, 0, 0, 0, 0],
        "mount_force": [k3, 0, -k3, c3, 0, 0, -c3],
        "body_accel": a[4].tolist(),
    }
    ref = _lyapunov_variance(a, bb, np.array(list(outputs.values())))
    car = preset("seed-low", "suspended", k3=k3, c3=c3).with_(mount=InerterSeries(b))
    res = rms(car, SPECTRUM, list(outputs))
    for name, v in zip(outputs, ref):
        assert res.values[name] ** 2 == pytest.approx(v, rel=1e-10), name


# ----- b3 (kg) as a car parameter: per-design arrays ----------------------------------------------
def _inerter_parallel_by_hand(k3: float, c3: float, b: float) -> np.ndarray:
    """Variances of contact_force, suspension_travel, motor_rattle, body_accel of the hand-written
    inerter-parallel car (the matrices of test_inerter_parallel_exact_rms_matches_lyapunov), scipy Lyapunov."""
    a, bb = _inerter_parallel_state_space(k3, c3, b)
    c = np.array([[K1, 0, 0, 0, 0, 0], [-1, 1, 0, 0, 0, 0], [-1, 0, 1, 0, 0, 0], a[4]])
    return _lyapunov_variance(a, bb, c)


B3_NAMES = ["contact_force", "suspension_travel", "motor_rattle", "body_accel"]


def test_inerter_parallel_per_design_b3_matches_lyapunov() -> None:
    """A batch over b3 (with k3, c3 varying too) equals the hand-written matrices design by design."""
    b3 = np.array([0.0, 0.5, 6.0, 40.0, 300.0])
    k3 = np.array([40000.0, 25000.0, 60000.0, 32000.0, 90000.0])
    c3 = np.array([800.0, 300.0, 1500.0, 1000.0, 50.0])
    car = preset("seed-low", "suspended", k3=k3, c3=c3).with_(mount=InerterParallel(), b3=b3)
    var = exact_variance(car, SPECTRUM, B3_NAMES)
    for i in range(b3.size):
        ref = _inerter_parallel_by_hand(k3[i], c3[i], b3[i])
        for name, v in zip(B3_NAMES, ref):
            assert var[name][i] == pytest.approx(v, rel=1e-10), (name, b3[i])
    # b3 = 0 is the Kelvin–Voigt mount (another code path: no inerter link at all)
    kv = exact_variance(preset("seed-low", "suspended", k3=k3[0], c3=c3[0]), SPECTRUM, B3_NAMES)
    for name in B3_NAMES:
        assert var[name][0] == pytest.approx(float(kv[name]), rel=1e-12), name


@pytest.mark.parametrize("layout", [InerterParallel, InerterSeries])
def test_b3_batch_equals_the_designs_one_by_one_with_a_scalar_mount(layout) -> None:  # type: ignore[no-untyped-def]
    """car.b3 = array gives, design by design, what the mount's own scalar b3 gives (1e-12);
    a bad design of the batch (series b3 = 0, NaN, negative) is NaN/inf for itself only."""
    b3 = np.array([1.0, 7.5, 20.0, 100.0, 0.0, np.nan, -5.0])
    k3 = np.array([20000.0, 32000.0, 45000.0, 60000.0, 32000.0, 32000.0, 32000.0])
    c3 = np.array([400.0, 1000.0, 600.0, 2000.0, 1000.0, 1000.0, 1000.0])
    names = ["contact_force", "body_accel", "motor_rattle", "suspension_travel", "body_accel_wk"]
    base = preset("seed-low", "suspended", k3=k3, c3=c3).with_(mount=layout(3.0), b3=b3)
    with np.errstate(all="ignore"):
        batch = exact_variance(base, SPECTRUM, names)
    for i in range(4):
        one = preset("seed-low", "suspended", k3=k3[i], c3=c3[i]).with_(mount=layout(float(b3[i])))
        single = exact_variance(one, SPECTRUM, names)
        for n in names:
            np.testing.assert_allclose(batch[n][i], single[n], rtol=1e-12, err_msg=n)
    for n in names:
        assert np.isnan(batch[n][5]), n  # NaN inertance
        if layout is InerterSeries:
            assert np.isnan(batch[n][4]) and batch[n][6] == math.inf, n  # b3 = 0: no joint inertia; b3 < 0: unstable
    # the mount's own b3 is used when the car sets none, and the car's wins when it does
    own = exact_variance(preset("seed-low", "suspended").with_(mount=layout(7.5)), SPECTRUM, ["contact_force"])
    car = exact_variance(preset("seed-low", "suspended").with_(mount=layout(99.0), b3=7.5), SPECTRUM, ["contact_force"])
    assert float(own["contact_force"]) == float(car["contact_force"])


def test_scalar_b3_rules() -> None:
    car = preset("seed-low", "suspended")
    with pytest.raises(InputError, match=r"^b3 must be > 0 kg for the inerter-series mount .*, got 0.0$"):
        car.with_(mount=InerterSeries(), b3=0.0).validated()
    with pytest.raises(InputError, match=r"^b3 must be a finite number in \[0, 10000\] kg, got 20000.0$"):
        car.with_(mount=InerterParallel(), b3=2e4).validated()
    with pytest.raises(InputError, match=r"^mount.b3 must be a finite number in \[0, 10000\] kg, got 50000.0$"):
        car.with_(mount=InerterSeries(5e4)).validated()
    with pytest.raises(InputError, match=r"^b3 must be given only for a suspended motor on an inerter mount layout"):
        car.with_(b3=5.0).validated()
    assert car.with_(mount=InerterParallel(), b3=0.0).validated().inertance == 0.0
    assert car.with_(mount=InerterSeries(4.0)).inertance == 4.0
    assert "b3" in car.with_(mount=InerterSeries(4.0)).parameter_names() and "b3" not in car.parameter_names()
    car.with_(mount=InerterSeries(), b3=np.array([0.0, 5.0])).validated()  # a batch: not rejected for one design
    # the repr (problem fingerprints) shows b3 only when the car sets it
    assert repr(car.with_(mount=InerterSeries(4.0))).endswith("mount=InerterSeries(b3=4.0))")
    assert repr(car.with_(mount=InerterSeries(4.0), b3=5.0)).endswith("mount=InerterSeries(b3=4.0), b3=5.0)")


@pytest.mark.parametrize("layout", [InerterParallel, InerterSeries])
def test_symbolic_derivative_wrt_b3_equals_central_difference(layout) -> None:  # type: ignore[no-untyped-def]
    """casadi's exact d(variance)/d(b3) (what IPOPT uses) against a central difference of the numeric H2."""
    import casadi as ca

    k3, c3, b = 36000.0, 600.0, 12.0
    car = preset("seed-low", "suspended", k3=k3, c3=c3).with_(mount=layout(20.0))
    names = ["contact_force", "body_accel", "motor_rattle", "suspension_travel"]
    x = ca.SX.sym("x", 3)
    sym = symbolic_variances(car.with_(k3=x[0], c3=x[1], b3=x[2]), car, SPECTRUM, names)
    expr = ca.vertcat(*[sym[n] for n in names])
    jac = ca.Function("j", [x], [expr, ca.jacobian(expr, x)])
    value, grad = (m.full() for m in jac([k3, c3, b]))
    h = 1e-5 * b  # truncation ~ (h/b)²·O(1e2) relative and rounding ~ 1e-16·var/h: both below 1e-8 here
    up = exact_variance(car.with_(b3=b + h), SPECTRUM, names)
    dn = exact_variance(car.with_(b3=b - h), SPECTRUM, names)
    num = exact_variance(car.with_(b3=b), SPECTRUM, names)
    for i, n in enumerate(names):
        assert value[i, 0] == pytest.approx(float(num[n]), rel=1e-12), n
        fd = (float(up[n]) - float(dn[n])) / (2 * h)
        assert abs(fd) * b > 1e-3 * float(num[n]), n  # a real dependence on b3, not a zero derivative
        assert grad[i, 2] == pytest.approx(fd, rel=1e-7), n


def quadrature_variance_by_hand(kstar, k3_outputs=("contact_force", "body_accel", "motor_rattle"), fmin=1e-4, fmax=1e7, points=600001):  # type: ignore[no-untyped-def]
    """∫ |H_v(f)|² S_u df over [fmin, fmax] with the mount's K*(f) from the function ``kstar``.

    Z(f) X = F X0 with Z = −ω²M + jωC + K of wheel and body plus the mount K*(f) between wheel and
    motor; F = [k1 + jωc1, 0, 0]; H_v = H_x/(jω) (road velocity input). Trapezoid rule in log f.
    """
    f = np.geomspace(fmin, fmax, points)
    w = 2 * np.pi * f
    jw = 1j * w
    km = kstar(f)
    z = np.zeros((f.size, 3, 3), dtype=complex)
    z[:, 0, 0] = -(w**2) * M1 + jw * (C1 + C2) + K1 + K2 + km
    z[:, 0, 1] = z[:, 1, 0] = -(jw * C2 + K2)
    z[:, 0, 2] = z[:, 2, 0] = -km
    z[:, 1, 1] = -(w**2) * M2 + jw * C2 + K2
    z[:, 2, 2] = -(w**2) * M3 + km
    rhs = np.zeros((f.size, 3), dtype=complex)
    rhs[:, 0] = K1 + jw * C1
    x = np.linalg.solve(z, rhs[..., None])[..., 0]
    h = {
        "contact_force": K1 * (x[:, 0] - 1.0),
        "body_accel": -(w**2) * x[:, 1],
        "motor_rattle": x[:, 2] - x[:, 0],
    }
    out = {}
    for name in k3_outputs:
        g = np.abs(h[name] / jw) ** 2 * S_U * f  # d f = f d(ln f)
        out[name] = float(np.trapezoid(g, np.log(f)))
    return out


def test_gm_mount_exact_rms_matches_quadrature_with_its_stiffness() -> None:
    """The massless-node network inside the quarter car against quadrature with the hand K*(f)."""
    car = preset("seed-low", "suspended").with_mount(GM)
    assert (car.k3, car.c3) == (30000.0, 382.0)
    ref = quadrature_variance_by_hand(gm_by_hand)
    res = rms(car, SPECTRUM, list(ref))
    for name, v in ref.items():
        # trapezoid on 6e5 log points over 1e-4..1e7 Hz: ~1e-8 relative; the slowest tail, contact
        # force ~ k1²·S_u/(2πf)², leaves 4e-7 beyond 1e7 Hz
        assert res.values[name] ** 2 == pytest.approx(v, rel=1e-6), name


def test_gm_mount_casadi_batch_and_simulation_work_unchanged() -> None:
    """IPOPT's symbolic variances, a batch over k3 and an exact time simulation with a GM mount."""
    import casadi as ca

    from mounttune.simulate.engine import simulate_network

    car = preset("seed-low", "suspended").with_mount(GM)
    names = ["contact_force", "body_accel", "motor_rattle", "body_accel_wk"]
    x = ca.SX.sym("x", 2)
    sym = symbolic_variances(car.with_(k3=x[0], c3=x[1]), car, SPECTRUM, names)
    fun = ca.Function("f", [x], [ca.vertcat(*[sym[n] for n in names])])
    num = exact_variance(car, SPECTRUM, names)
    np.testing.assert_allclose(fun([30000.0, 382.0]).full().ravel(), [num[n] for n in names], rtol=1e-12)
    k3 = np.array([20000.0, 30000.0, 60000.0])
    batch = exact_variance(car.with_(k3=k3), SPECTRUM, ["contact_force"])["contact_force"]
    single = [exact_variance(car.with_(k3=k), SPECTRUM, ["contact_force"])["contact_force"] for k in k3]
    np.testing.assert_allclose(batch, np.ravel(single), rtol=1e-13)
    # a 10 mm road step: the static motor rattle returns to zero and the mount holds the motor
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in ("motor_rattle", "tyre_deflection")]
    t = np.arange(0.0, 20.0, 2e-3)
    sim = simulate_network(net, outs, t, np.where(t > 0.1, 0.01, 0.0)[None])
    assert bool(sim.stable)
    assert abs(sim.trace("motor_rattle")[-1]) < 1e-6
    assert np.max(np.abs(sim.trace("motor_rattle"))) > 1e-4


def test_mount_validation_and_tables() -> None:
    with pytest.raises(InputError, match=r"mount.k0 must be a finite number > 0 N/m, got -1.0"):
        GeneralisedMaxwell(-1.0, ((1.0, 1.0),)).validated()
    with pytest.raises(InputError, match=r"mount.b3 must be a finite number > 0 kg, got 0.0"):
        InerterSeries(0.0).validated()
    with pytest.raises(InputError, match=r"mount must have damping"):
        GeneralisedMaxwell(1.0).validated()
    with pytest.raises(InputError, match=r"mount.layout must be one of kelvin-voigt, generalised-maxwell"):
        mount_from_table({"layout": "hydraulic"})
    with pytest.raises(InputError, match=r"mount.b3 must not be given for layout 'generalised-maxwell'"):
        mount_from_table({"layout": "generalised-maxwell", "k0": 1.0, "b3": 1.0})
    import tomllib

    back = mount_from_table(tomllib.loads(mount_to_toml(GM, ["a header"], {"max_rel_error": 0.01})))
    assert back == GM
    assert mount_from_table({"layout": "inerter-series", "b3": 2}) == InerterSeries(2.0)


# ----- the fit ----------------------------------------------------------------------------------
from mounttune.models.mount_fit import (  # noqa: E402
    MountData,
    fit_generalised_maxwell,
    read_mount_csv,
)

F_DATA = np.geomspace(0.1, 1000.0, 81)


def test_known_generalised_maxwell_recovered_from_noisy_data() -> None:
    """Three Maxwell elements relaxing at 1, 10, 100 Hz (grid points), 1 % noise on K' and K''.

    Tolerances: k0 and the element stiffnesses within 5 %, the relaxation frequencies exact (they
    are on the grid), K* within 2 % at every frequency. The noise is seeded (rng 7): 1 %
    Gaussian, so |ΔK*|/|K*| of the data itself reaches ~3 % at a few points; the fit averages it out.
    """
    truth = [(8000.0, 1.0), (12000.0, 10.0), (16000.0, 100.0)]  # (k_i N/m, relaxation Hz)
    s = 2j * np.pi * F_DATA
    exact = 20000.0 + sum(k * (s / (2 * np.pi * fr)) / (1 + s / (2 * np.pi * fr)) for k, fr in truth)
    rng = np.random.default_rng(7)
    noisy = exact.real * (1 + 0.01 * rng.standard_normal(F_DATA.size)) + 1j * exact.imag * (1 + 0.01 * rng.standard_normal(F_DATA.size))
    fit = fit_generalised_maxwell(MountData.checked(F_DATA, noisy.real, noisy.imag), terms=3, per_decade=4, parallel_damper=False)
    assert fit.terms == 3 and fit.passive
    assert fit.mount.k0 == pytest.approx(20000.0, rel=0.05)
    np.testing.assert_allclose(fit.relaxation_hz, [1.0, 10.0, 100.0], rtol=1e-12)
    np.testing.assert_allclose([k for k, _ in fit.mount.elements], [k for k, _ in truth], rtol=0.05)
    np.testing.assert_allclose([c for _, c in fit.mount.elements], [k / (2 * np.pi * fr) for k, fr in truth], rtol=0.05)
    fitted = fit.mount
    assert np.max(np.abs(fitted.stiffness(F_DATA, *fitted.nominal().values()) - exact) / np.abs(exact)) < 0.02


def test_fit_is_passive_at_every_frequency() -> None:
    """Non-negative coefficients: K''(f) ≥ 0 on a grid far wider than the data, as well as at it."""
    k = 30000.0 + 1j * 6000.0 * (F_DATA / 10.0) ** 0.3  # a power-law loss, no exact GM form
    fit = fit_generalised_maxwell(MountData.checked(F_DATA, k.real, k.imag), terms=6)
    assert fit.passive
    m = fit.mount
    assert m.k0 >= 0 and m.c0 >= 0 and all(kk > 0 and cc > 0 for kk, cc in m.elements)
    wide = np.geomspace(1e-6, 1e8, 2000)
    assert np.all(m.stiffness(wide, *m.nominal().values()).imag >= 0)


def test_kelvin_voigt_fitted_from_its_own_stiffness_comes_back() -> None:
    k = 30000.0 + 2j * np.pi * F_DATA * 500.0
    fit = fit_generalised_maxwell(MountData.checked(F_DATA, k.real, k.imag), terms=6)
    assert fit.terms == 0
    assert fit.mount.k0 == pytest.approx(30000.0, rel=1e-9)
    assert fit.mount.c0 == pytest.approx(500.0, rel=1e-9)
    assert fit.max_rel_error < 1e-9


RUBBER = Path(__file__).resolve().parents[1] / "studies" / "data" / "rubber-mount.csv"


def _fractional_zener(f: np.ndarray) -> np.ndarray:
    """The data set's model, from its header: k0 32 kN/m, k∞ 96 kN/m, τ = 1/(2π·50 Hz), α = 0.45."""
    x = (2j * np.pi * f / (2 * np.pi * 50.0)) ** 0.45
    return (32000.0 + 96000.0 * x) / (1 + x)


def test_rubber_data_set_is_the_stated_model() -> None:
    data = read_mount_csv(RUBBER)
    assert data.freqs_hz[0] == 0.5 and data.freqs_hz[-1] == 500.0 and data.freqs_hz.size == 61
    np.testing.assert_allclose(data.kstar, _fractional_zener(data.freqs_hz), rtol=1e-9)


def test_fitted_rubber_mount_in_the_car_matches_quadrature_with_the_measured_table() -> None:
    """Exact H2 RMS of the car with the fitted 6-term mount against quadrature with K*(f) taken
    from the measured table itself (K' and K'' interpolated linearly in log f by np.interp, held
    at the end values outside 0.5–500 Hz): no fitted network in the reference.

    Tolerance 0.2 % (a run gives 0.03–0.06 %): the fit is within 0.3 % of the table, and the hold
    outside the band departs from the rubber's own K* mainly below 0.5 Hz, where the motor moves
    with the hub and the mount hardly matters.
    """
    data = read_mount_csv(RUBBER)
    fit = fit_generalised_maxwell(data, terms=6)
    assert fit.max_rel_error < 0.02 and fit.terms <= 6
    lf = np.log(data.freqs_hz)

    def measured(f: np.ndarray) -> np.ndarray:
        x = np.log(f)
        return np.interp(x, lf, data.storage) + 1j * np.interp(x, lf, data.loss)

    ref = quadrature_variance_by_hand(measured)
    car = preset("seed-low", "suspended").with_mount(fit.mount)
    res = rms(car, SPECTRUM, list(ref))
    assert all(res.method[n] == "exact H2" for n in ref)
    for name, v in ref.items():
        assert res.values[name] == pytest.approx(math.sqrt(v), rel=2e-3), name


# ----- the command ------------------------------------------------------------------------------
def test_fit_mount_command_json_and_mount_file(cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "rubber.toml"
    res = cli("fit-mount", str(RUBBER), "--json", "--out", str(out))
    assert res.returncode == 0, res.stderr
    doc = res.json()
    assert doc["passive"] is True and doc["terms"] <= 6 and doc["max_rel_error"] < 0.02
    assert {"k0", "elements", "max_rel_error", "passive", "terms"} <= set(doc)
    from mounttune.models.mounts import load_mount

    mount = load_mount(out)
    assert isinstance(mount, GeneralisedMaxwell) and mount.k0 == doc["k0"]
    assert [{"k": k, "c": c} for k, c in mount.elements] == [{"k": e["k"], "c": e["c"]} for e in doc["elements"]]


def test_fit_mount_command_imports_only_what_it_needs() -> None:
    """The fit-mount command loads no optimiser, study, report template, casadi, optuna or matplotlib
    (cvxpy itself brings scipy.stats and jinja2: see benchmarks/bench_fit_mount.py)."""
    import subprocess
    import sys

    code = (
        "import sys, io, contextlib\n"
        "from mounttune.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main(['fit-mount', {str(RUBBER)!r}, '--json']) == 0\n"
        "print(' '.join(sorted(sys.modules)))\n"
    )
    mods = set(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout.split())
    assert "cvxpy" in mods and "mounttune.models.mount_fit" in mods
    for unwanted in ("matplotlib", "optuna", "casadi", "mounttune.design.study", "mounttune.optimizers", "mounttune.metrics.exact", "mounttune.report.html"):
        assert unwanted not in mods, unwanted


def test_fitted_coefficients_are_the_bounded_least_squares_optimum_on_their_support() -> None:
    """The cvxpy fit (with its polishing) against scipy's bounded least squares (lsq_linear, BVLS: an
    active-set method of its own) on the same relaxation frequencies, the basis written here from the
    element laws: K* = k0 + c0 s + Σ g_i (s/ω_i)/(1 + s/ω_i), weighted by 1/|K*| (relative error)."""
    import scipy.optimize

    data = read_mount_csv(RUBBER)
    fit = fit_generalised_maxwell(data, 6)
    s = 2j * np.pi * data.freqs_hz
    rates = [k / c for k, c in fit.mount.elements]  # ω_i = k_i / c_i (rad/s)
    basis = np.stack([np.ones_like(s), s] + [(s / w) / (1 + s / w) for w in rates], axis=1)
    weight = np.abs(data.kstar)
    a = np.concatenate([basis.real, basis.imag]) / np.concatenate([weight, weight])[:, None]
    b = np.concatenate([data.kstar.real, data.kstar.imag]) / np.concatenate([weight, weight])
    colscale = np.max(np.abs(a), axis=0)  # columns of similar size for BVLS
    ref = scipy.optimize.lsq_linear(a / colscale, b, bounds=(0, np.inf), method="bvls", tol=1e-14).x / colscale
    got = np.array([fit.mount.k0, fit.mount.c0] + [k for k, _ in fit.mount.elements])
    np.testing.assert_allclose(got, ref, rtol=1e-6)


def _csv(tmp_path: Path, text: str) -> str:
    p = tmp_path / "data.csv"
    p.write_text(text, encoding="utf-8")
    return str(p)


GOOD = "frequency_hz,storage_n_per_m,loss_n_per_m\n" + "".join(f"{f:g},{30000 + f:g},{100 * f:g}\n" for f in (1, 2, 5, 10, 20, 50, 100))


@pytest.mark.parametrize(
    "text, args, message",
    [
        ("", (), r"DATA.csv must have a header line and data rows \(the file is empty\)"),
        ("frequency_hz,storage_n_per_m\n1,2\n", (), r"DATA.csv columns must include .* \(missing loss_n_per_m\)"),
        (GOOD.replace("\n5,", "\n2,", 1), (), r"frequency_hz \(row 3\) must increase strictly \(no repeats\), after 2 Hz, got 2.0"),
        (GOOD.replace("\n10,", "\n1,", 1), (), r"frequency_hz \(row 4\) must increase strictly"),
        (GOOD.replace(",30005,", ",-5,"), (), r"storage_n_per_m \(row 3\) must be a finite number > 0 N/m, got -5.0"),
        (GOOD.replace(",500\n", ",nan\n"), (), r"loss_n_per_m \(row 3\) must be a finite number >= 0 N/m .*got nan"),
        (GOOD.replace(",500\n", ",abc\n"), (), r"loss_n_per_m \(row 3\) must be a number, got 'abc'"),
        (GOOD, ("--terms", "6"), r"data must have at least 8 points for 6 terms .*got '7 points in 1-100 Hz'"),
        (GOOD, ("--fmin", "200"), r"--fmax must be a finite number > fmin \(200 Hz\)"),
    ],
)
def test_fit_mount_bad_data_exits_2_with_one_line(cli, tmp_path: Path, text: str, args: tuple[str, ...], message: str) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "m.toml"
    res = cli("fit-mount", _csv(tmp_path, text), "--out", str(out), *args)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mounttune: error: "), res.stderr
    assert __import__("re").search(message, lines[0]), lines[0]
    assert not out.exists()


def test_fit_mount_that_misses_the_accuracy_writes_nothing(cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    out = tmp_path / "m.toml"
    res = cli("fit-mount", str(RUBBER), "--terms", "1", "--out", str(out), "--plot", str(tmp_path / "p.png"))
    assert res.returncode == 2
    assert "fit must reach a max relative error <= 2 % with at most 1 terms" in res.stderr
    assert not out.exists() and not (tmp_path / "p.png").exists()
    assert list(tmp_path.iterdir()) == []


def test_fit_mount_says_k0_is_extrapolated_and_holds_a_measured_static_stiffness(cli) -> None:
    """studies/data/rubber-mount.csv is a fractional Zener with k0 = 32 000 N/m (its header; data
    0.5–500 Hz): the free fit's K*(0) lies outside the band and the note says so; with the measured
    static stiffness given, k0 is exactly it and the fit stays within its 2 % tolerance."""
    free = cli("fit-mount", str(RUBBER), "--json")
    assert free.returncode == 0, free.stderr
    f = free.json()
    assert not f["static_stiffness"]["measured"] and "extrapolation below the data's lowest frequency (0.5 Hz" in f["static_stiffness"]["note"]
    assert f["k0"] > 1.05 * 32000.0  # the extrapolation is 8 % high on this data (the finding)
    held = cli("fit-mount", str(RUBBER), "--json", "--static-stiffness", "32000")
    assert held.returncode == 0, held.stderr
    h = held.json()
    assert h["k0"] == 32000.0 and h["car"]["k3"] == 32000.0 and h["static_stiffness"]["measured"]
    assert h["max_rel_error"] <= 0.02 and h["passive"]
    text = cli("fit-mount", str(RUBBER))
    assert "note: k0 = K*(0) = " in text.stdout
    bad = cli("fit-mount", str(RUBBER), "--static-stiffness", "-5")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--static-stiffness" in bad.stderr


@pytest.mark.parametrize("flag", ["--out", "--plot"])
def test_fit_mount_refuses_to_overwrite_its_measured_data(cli, tmp_path: Path, flag: str) -> None:
    """Found by the hostile-input audit: `fit-mount DATA.csv --out DATA.csv` replaced the measurement."""
    data = tmp_path / "data.csv"
    data.write_bytes(RUBBER.read_bytes())
    res = cli("fit-mount", str(data), flag, str(data))
    assert res.returncode == 2 and res.stderr.count("\n") == 1
    assert f"{flag} must not be the measured data file" in res.stderr
    assert data.read_bytes() == RUBBER.read_bytes()
