"""Exact RMS cross-checked three independent ways, closed forms from the literature, limits, batches."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as la
import scipy.signal as sg
from scipy.integrate import quad
from scipy.optimize import minimize_scalar
from scipy.stats import norm

from mounttune.metrics.exact import exact_variance
from mounttune.metrics.quadrature import quadrature_variance
from mounttune.metrics.response import frequency_response
from mounttune.metrics.rms import rms
from mounttune.models.quarter import CarSpec, QuarterCar, preset
from mounttune.road.spectrum import RoadSpectrum

ROAD = RoadSpectrum.iso("C", 20.0)
H2_OUTPUTS = ["contact_force", "body_accel", "body_accel_wk", "body_force", "suspension_travel", "tyre_deflection"]


def _lyapunov_variance(car: QuarterCar, names: list[str], level: float) -> dict[str, float]:
    """Reference: state space + scipy Bartels–Stewart Lyapunov solve (independent of the polynomials)."""
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in names]
    ss = net.state_space(outs)
    p = la.solve_continuous_lyapunov(ss.A, -ss.B @ ss.B.T)
    return {o.name: level * float(ss.C[i] @ p @ ss.C[i]) for i, o in enumerate(outs)}


@pytest.mark.parametrize("motor", ["integral", "detached", "suspended"])
@pytest.mark.parametrize("car_name", ["seed-high", "seed-low"])
def test_exact_rms_matches_lyapunov(car_name: str, motor: str) -> None:
    car = preset(car_name, motor)
    names = [n for n in car.output_names() if n not in ("contact_force_total", "wheel_accel")]
    if motor == "integral":
        names.remove("motor_accel")  # the motor is the wheel: c1 feeds it straight through
    ref = _lyapunov_variance(car, names, 0.5 * ROAD.white_velocity_psd)
    got = exact_variance(car, ROAD, names)
    for n in names:
        assert float(got[n]) == pytest.approx(ref[n], rel=1e-10), n


def test_exact_rms_matches_quadrature() -> None:
    """Second method: Gauss–Legendre quadrature of |H|²·Gq over frequency, with its own error bound."""
    car = preset("seed-low", "suspended")
    names = H2_OUTPUTS + ["motor_rattle"]
    exact = exact_variance(car, ROAD, names)
    approx, bound = quadrature_variance(car, ROAD, names, 1e-10)
    for n in names:
        rel = abs(float(approx[n]) / float(exact[n]) - 1.0)
        assert rel <= max(bound[n], 1e-12), (n, rel, bound[n])
        assert rel <= 1e-5, n  # and the quadrature is genuinely close, not just honestly bounded


def test_exact_rms_matches_seeded_random_road_simulation() -> None:
    """Third method: a seeded time simulation of a random road, compared within a stated tolerance.

    The road velocity is simulated as i.i.d. Gaussian values held over Δt (variance S_u/(2Δt), the
    two-sided white level), applied to the exact zero-order-hold discretisation. Held noise has the
    PSD of white noise times sinc²(πfΔt); for the outputs tested here (|H_u|² falling at least as
    f⁻⁴ above the wheel hop) that biases the variance by < 1e-4 at Δt = 0.5 ms. The statistical
    error is estimated from 80 independent 20 s batches: we require |mean − exact| < 4 standard errors
    (false-alarm probability ≈ 6e-5 for a Gaussian batch mean) plus the 1e-4 bias.
    """
    car = preset("seed-low", "suspended")
    names = ["body_accel", "suspension_travel", "motor_rattle", "body_force"]
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in names]
    ss = net.state_space(outs)
    dt, batches, per_batch = 5e-4, 80, 40_000  # 80 × 20 s
    rng = np.random.default_rng(20261213)
    skip = 20_000  # 10 s of start-up transient
    u = rng.normal(0.0, math.sqrt(ROAD.white_velocity_psd / (2 * dt)), batches * per_batch + skip)
    exact = exact_variance(car, ROAD, names)
    ad, bd, cd, dd, _ = sg.cont2discrete((ss.A, ss.B, ss.C, ss.D), dt, "zoh")
    # run the exact discrete recursion in modal coordinates: one complex first-order filter per mode
    lam, vec = np.linalg.eig(ad)
    drive = np.linalg.solve(vec, bd)[:, 0]
    modal = np.array([sg.lfilter([0.0, drive[j]], [1.0, -lam[j]], u) for j in range(lam.size)])
    ys = np.real(cd @ vec @ modal) + dd @ u[None, :]
    for i, o in enumerate(outs):
        y = ys[i, skip:]
        var = (y.reshape(batches, per_batch) ** 2).mean(axis=1)
        se = var.std(ddof=1) / math.sqrt(batches)
        ref = float(exact[o.name])
        assert abs(var.mean() - ref) < 4 * se + 1e-4 * ref, (o.name, var.mean(), ref, se)
        assert se < 0.04 * ref  # the simulation is long enough to mean something


def test_two_dof_closed_forms_gobbi_mastinu() -> None:
    """Closed forms for the 2-DOF quarter car without tyre damping under white road velocity.

    Gobbi & Mastinu (2001), J. Sound Vib. 245(3):457–481, give for white road velocity input (their
    leading constant carries their spectrum convention; here per unit two-sided density, so that
    σ² = (S_u/2)·‖H‖²):
      ‖H‖² travel     = (m1+m2)/(2 c2)
      ‖H‖² body acc.  = [k1 c2² + k2² (m1+m2)] / (2 c2 m2²)
      ‖H‖² tyre load  = [k1 c2² (m1+m2)² + k2² (m1+m2)³ − 2 k1 k2 m1 m2 (m1+m2) + k1² m1 m2²] / (2 c2 m2²)
    (re-derived symbolically for this test as a check of the transcription).
    """
    m1, m2, k1, k2, c2 = 45.0, 310.0, 2.1e5, 1.9e4, 1300.0
    car = QuarterCar("integral", m1, m2, k1, 0.0, k2, c2)
    level = 0.5 * ROAD.white_velocity_psd
    got = exact_variance(car, ROAD, ["suspension_travel", "body_accel", "contact_force"])
    mt = m1 + m2
    assert float(got["suspension_travel"]) == pytest.approx(level * mt / (2 * c2), rel=1e-12)
    assert float(got["body_accel"]) == pytest.approx(level * (k1 * c2**2 + k2**2 * mt) / (2 * c2 * m2**2), rel=1e-12)
    tyre = (k1 * c2**2 * mt**2 + k2**2 * mt**3 - 2 * k1 * k2 * m1 * m2 * mt + k1**2 * m1 * m2**2) / (2 * c2 * m2**2)
    assert float(got["contact_force"]) == pytest.approx(level * tyre, rel=1e-12)


def test_suspended_motor_tends_to_integral_as_k3_grows() -> None:
    """k3 → ∞ welds the motor to the wheel: the 3-DOF model tends to the 2-DOF integral one.

    The residual is first order in 1/k3 (≈ 2e4/k3 relative for body acceleration here). The tyre
    damper is set to zero for the RMS limit: with c1 > 0 white road velocity is a white force on
    the wheel, which keeps exciting the (ever stiffer, ever less damped) motor–wheel mode, so the
    white-noise RMS of body acceleration keeps a ~4e-5 offset — physics, not a limit failure.
    The frequency responses (no white input) converge with c1 > 0 too, with a residual of order
    m3·ω²/k3 ≈ 9e-6 at 30 Hz for k3 = 1e11 N/m.
    """
    names = ["contact_force", "body_accel", "body_accel_wk", "suspension_travel"]

    def residual(k3: float) -> dict[str, float]:
        spec = CarSpec(30.0, 25.0, 330.0, 180000.0, 0.0, 16000.0, 1496.0, k3=k3, c3=1000.0)
        a, b = rms(spec.quarter("suspended"), ROAD, names), rms(spec.quarter("integral"), ROAD, names)
        return {n: abs(float(a.values[n]) / float(b.values[n]) - 1.0) for n in names}

    r9, r10 = residual(1e9), residual(1e10)
    for n in names:
        assert r10[n] < 1e-5, n
    assert 5.0 < r9["body_accel"] / r10["body_accel"] < 20.0  # first-order convergence in 1/k3
    spec = CarSpec(30.0, 25.0, 330.0, 180000.0, 50.0, 16000.0, 1496.0, k3=1e11, c3=1000.0)
    fa = frequency_response(spec.quarter("suspended"), outputs=names[:2])
    fb = frequency_response(spec.quarter("integral"), outputs=names[:2])
    for n in names[:2]:
        np.testing.assert_allclose(fa.amplitude[n], fb.amplitude[n], rtol=2e-5)


def test_batch_matches_single_designs_and_isolates_bad_ones() -> None:
    rng = np.random.default_rng(3)
    k3 = rng.uniform(5e3, 1e5, 9)
    c3 = rng.uniform(100.0, 3000.0, 9)
    c3[4] = -5000.0  # negative damping: unstable
    k3[6] = np.nan
    car = preset("seed-low", "suspended", k3=k3, c3=c3)
    batch = rms(car, ROAD, ["contact_force", "body_accel"], chunk=4)  # chunking exercised too
    for i in (0, 3, 8):
        one = rms(preset("seed-low", "suspended", k3=k3[i], c3=c3[i]), ROAD, ["contact_force", "body_accel"])
        assert batch.values["contact_force"][i] == pytest.approx(float(one.values["contact_force"]), rel=1e-13)
    assert np.isinf(batch.values["body_accel"][4]) and np.isnan(batch.values["body_accel"][6])
    assert np.isfinite(np.delete(batch.values["body_accel"], [4, 6])).all()


def test_tyre_damper_makes_total_force_infinite_under_white_road() -> None:
    """c1 > 0 feeds white road velocity into Ft: its RMS is inf, never a truncated number; the
    band-limited value is finite and slightly above the spring part (the damper's share)."""
    car = preset("seed-low", "detached")
    white = rms(car, ROAD, ["contact_force", "contact_force_total"])
    assert np.isinf(white.values["contact_force_total"]) and np.isfinite(white.values["contact_force"])
    band = rms(car, RoadSpectrum.iso("C", 20.0, band=(0.011, 2.83)), ["contact_force", "contact_force_total"])
    assert band.method["contact_force_total"] == "quadrature"
    ratio = float(band.values["contact_force_total"] / band.values["contact_force"])
    assert 1.0 < ratio < 1.01


def test_band_limited_quadrature_against_scipy_quad() -> None:
    """Band-limited, w ≠ 2: our quadrature vs adaptive QUADPACK on the state-space response."""
    car = preset("seed-high", "suspended")
    road = RoadSpectrum.iso("D", 15.0, waviness=2.5, band=(0.011, 2.83))
    res = rms(car, road, ["body_accel", "contact_force_total"])
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in ("body_accel", "contact_force_total")]
    ss = net.state_space(outs)
    lo, hi = road.frequency_band
    for i, o in enumerate(outs):
        def g(f: float) -> float:
            h = ss.frequency_response([f])[0, i, 0]  # from road velocity
            return float(abs(h) ** 2 * road.velocity_psd(f))
        ref, _ = quad(g, lo, hi, limit=400, epsrel=1e-11, points=[1.0, 6.4, 19.0])
        assert float(res.values[o.name]) == pytest.approx(math.sqrt(ref), rel=1e-8)
        assert res.rel_error[o.name] < 1e-8


def test_lift_off_probability_is_gaussian_tail() -> None:
    car = preset("seed-high", "integral")
    res = rms(car, RoadSpectrum.iso("E", 30.0))
    rh = res.road_holding()
    sigma = float(res.values["contact_force"])
    static = (60.0 + 330.0) * 9.80665
    assert float(rh["dynamic_load_ratio"]) == pytest.approx(sigma / static, rel=1e-14)
    assert float(rh["lift_off_probability"]) == pytest.approx(norm.sf(static / sigma), rel=1e-10)


def test_lift_off_probability_is_the_same_gaussian_tail_for_small_and_large_batches() -> None:
    """Small batches use the C library's erfc, large ones scipy's: both against scipy.stats' normal tail.

    Reference: ``norm.sf(F/σ)`` (scipy.stats, another implementation than either erfc path), over
    F/σ from 0 to 37 (Φ down to ~1e-300), for a batch of 2001 (small path) and of 20 001 (large).
    """
    from mounttune.metrics.derived import lift_off_probability

    for n in (2001, 20_001):
        z = np.linspace(0.0, 37.0, n)
        p = lift_off_probability(np.ones(n), z)
        assert np.allclose(p, norm.sf(z), rtol=1e-12, atol=0.0)
    assert lift_off_probability(0.0, 3.0) == 0.0 and lift_off_probability(np.inf, 3.0) == 0.5
    assert np.isnan(lift_off_probability(np.nan, 3.0)) and np.isnan(lift_off_probability(np.full(3, np.nan), 3.0)).all()


def test_peak_refinement_against_scalar_optimiser() -> None:
    """Peak value and frequency vs a bounded scalar maximisation of the state-space response."""
    car = preset("seed-low", "integral")
    fr = frequency_response(car, outputs=["contact_force", "body_accel"])
    peaks = fr.peaks()
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in ("contact_force", "body_accel")]
    ss = net.state_space(outs)
    for i, o in enumerate(outs):
        def neg(f: float) -> float:
            return -abs(ss.frequency_response([f])[0, i, 0]) * 2 * math.pi * f * 0.005
        f0 = float(peaks[o.name].frequency_hz)
        best = minimize_scalar(neg, bounds=(0.9 * f0, 1.1 * f0), method="bounded", options={"xatol": 1e-9})
        assert float(peaks[o.name].value) == pytest.approx(-best.fun, rel=1e-10)
        assert f0 == pytest.approx(best.x, rel=1e-5)


def test_stepped_sine_simulation_matches_frequency_response() -> None:
    """The seed's method (Simulink, stepped sine of 5 mm) against our exact steady-state gains.

    A time simulation (scipy lsim, linear interpolation of the road velocity at 20 kHz) of each
    step for 8 s; the amplitude over the last second is compared. The slowest mode (1.1 Hz,
    ζ = 0.29) decays by e^-14 over 7 s, and the sampling error at 20 kHz is < 1e-4.
    """
    car = preset("seed-low", "suspended")
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in ("contact_force", "body_accel", "motor_rattle")]
    ss = net.state_space(outs)
    sys_ = sg.StateSpace(ss.A, ss.B, ss.C, ss.D)
    t = np.arange(0.0, 8.0, 5e-5)
    for f in (3.0, 10.0, 15.0):
        u = 0.005 * 2 * np.pi * f * np.cos(2 * np.pi * f * t)  # road velocity of x0 = 5 mm·sin(2πft)
        _, y, _ = sg.lsim(sys_, u, t)  # starts at rest on a flat road
        ref = frequency_response(car, [f], outputs=[o.name for o in outs])
        for i, o in enumerate(outs):
            amp = np.max(np.abs(y[t > 7.0, i]))
            assert amp == pytest.approx(float(ref.amplitude[o.name][0]), rel=2e-4), (f, o.name)
