"""Exact discretisation: against scipy's expm and solve_ivp, the quarter car, and road spectra.

The solve_ivp references live in ``tests/references.py`` and share no code with the package: the
road velocity there is the slope of the sampled displacement profile, and the quarter-car matrices
are written out from the seed's equations.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from references import (
    integrate_second_order,
    quarter_car_matrices,
    quarter_car_outputs,
    state_space_reference,
)

import mounttune.simulate.engine as sim
from mounttune.errors import InputError
from mounttune.models.quarter import QuarterCar, preset
from mounttune.models.vehicle import CORNERS, vehicle_preset
from mounttune.road.profiles import Jump, RandomRoad, Sine
from mounttune.simulate.engine import (
    discretise,
    displacement_response,
    output_map,
    simulate,
    simulate_network,
)
from mounttune.simulate.vehicle_run import simulate_vehicle, summary


def _vehicle(motor: str = "suspended", name: str = "small-ev", **changes):
    spec = vehicle_preset(name, "seed-low", motor, **changes)
    net, outs, ss = spec.state_space(motor)
    return spec, ss, output_map(net, outs, ss)


def test_discretise_matches_expm_and_integral() -> None:
    # Φ = expm(A dt) (scipy, one design) and Γ = A⁻¹(Φ − I)B (A is invertible for a stable car):
    # the augmented-matrix exponential must agree to rounding, 1e-11 relative to the largest entry.
    _, ss, _ = _vehicle()
    dt = 1e-3
    phi, gam = discretise(ss.A, ss.B, dt)
    ref_phi = scipy.linalg.expm(ss.A * dt)
    ref_gam = np.linalg.solve(ss.A, (ref_phi - np.eye(ss.A.shape[0])) @ ss.B)
    assert np.max(np.abs(phi - ref_phi)) <= 1e-11 * np.max(np.abs(ref_phi))
    assert np.max(np.abs(gam - ref_gam)) <= 1e-11 * np.max(np.abs(ref_gam))


def _max_rel(a: np.ndarray, ref: np.ndarray, floor: float = 1e-12) -> np.ndarray:
    """Per output: max |a − ref| over time / max |ref| (outputs with |ref| ≡ 0 use ``floor``)."""
    return np.max(np.abs(a - ref), axis=-1) / np.maximum(np.max(np.abs(ref), axis=-1), floor)


@pytest.mark.parametrize("motor", ["integral", "suspended"])
def test_matches_solve_ivp(motor: str) -> None:
    # Reference: the package's A, B and output matrices integrated by RK45 at rtol 1e-8, atol 1e-12,
    # restarted at every kink of the road, with the road velocity built in tests/references.py from
    # the displacement samples (not the package's road_velocity). Its own error is ~1e-8 of each
    # trace's peak, so agreement within 1e-6 shows the exact discretisation (the target);
    # outputs that stay at rounding level (< 1e-9 of their unit) are compared absolutely.
    spec, ss, om = _vehicle(motor)
    t = np.arange(0, 8001) * 1e-3
    road = Jump(tracks="left").wheel_inputs(t, 20.0, spec.wheelbase)  # excites heave, pitch, roll, warp
    fast = simulate(ss, om, t, road).traces
    ref = state_space_reference(ss.A, ss.B, om.C, om.D, om.E, t, road)
    assert np.all(_max_rel(fast, ref, floor=1e-3) <= 1e-6)


# Seed Table I with Table III stiffness (k1 = 180000, k2 = 16000 N/m; c1 = 50, c2 = 1496 N·s/m):
# integrated motor m1 = 60, m2 = 330 kg; detached m1 = 30, m2 = 360 kg; suspended motor (§IV)
# m1 = 30, m2 = 330, m3 = 20 kg, k3 = 32000 N/m, c3 = 1000 N·s/m. Written out here, not read from
# the package's presets.
_SEED_LOW = {"k1": 180000.0, "c1": 50.0, "k2": 16000.0, "c2": 1496.0}
_SEED_MASSES = {
    "integral": {"m1": 60.0, "m2": 330.0},
    "detached": {"m1": 30.0, "m2": 360.0},
    "suspended": {"m1": 30.0, "m2": 330.0, "m3": 20.0, "k3": 32000.0, "c3": 1000.0},
}


def _own_roads() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    # "jump": the seed's jump shape (§V.C, 0.1 m, linear 50 ms ramps) moved to 0.1 s and 0.6 s so
    # that 1.5 s at 1 kHz holds it and the settling; every sample between the kinks is on a ramp
    # or a plateau. "random": an ISO 8608 class C profile at 20 m/s, sampled at 500 Hz, whose
    # velocity changes at every sample (1000 samples, the reference restarts at each).
    t_jump = np.arange(1501) * 1e-3
    jump = np.interp(t_jump, [0.1, 0.15, 0.6, 0.65], [0.0, 0.1, 0.1, 0.0])
    t_rand = np.arange(1000) * 2e-3
    rand = RandomRoad.iso("C", seed=4).wheel_inputs(t_rand, 20.0, 2.7)[0]
    return {"jump": (t_jump, jump), "random": (t_rand, rand)}


@pytest.mark.parametrize("road_name", ["jump", "random"])
@pytest.mark.parametrize("motor", ["integral", "detached", "suspended"])
def test_quarter_car_matches_independent_second_order_reference(motor: str, road_name: str) -> None:
    # Fully independent reference (tests/references.py): the seed's equations M q̈ + C q̇ + K q =
    # K_in x0 + C_in ẋ0 with hand-written matrices, absolute coordinates, x0 by np.interp of the
    # samples and ẋ0 the slope of the segment containing t; DOP853 at rtol 1e-11, atol 1e-14,
    # restarted at every kink. Its own error, measured against rtol 1e-9, is < 1e-8 of each trace's
    # peak on the jump (≈ 1e-14 on the random road, where each run is one 2 ms sample), and the
    # observed agreement is ≤ 2e-10. Tolerance 1e-8 of the peak: a one-sample lag of the road
    # velocity shifts every trace by Δt·ẏ, > 1e-3 of the peak on both roads.
    params = _SEED_LOW | _SEED_MASSES[motor]
    t, x0 = _own_roads()[road_name]
    car = QuarterCar(motor, **params)
    net = car.network()
    res = simulate_network(net, car.outputs(net), t, x0[None])
    ref = quarter_car_outputs(motor, params, integrate_second_order(quarter_car_matrices(motor, **params), t, x0))
    assert set(ref) == set(res.names)
    for name in res.names:
        err = np.max(np.abs(res.trace(name) - ref[name])) / np.max(np.abs(ref[name]))
        assert err <= 1e-8, (name, err)


def test_modal_and_real_paths_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    # Both paths evaluate the same exact recursion (modal V e^{ΛΔt} V⁻¹ vs real Φ, Γ); they may
    # differ only by rounding amplified by cond(V) (~1e3 here): 1e-9 of each trace's peak.
    spec, ss, om = _vehicle("suspended")
    t = np.arange(0, 3001) * 1e-3
    road = Jump(t_up=0.5, t_down=1.0, tracks="left").wheel_inputs(t, 20.0, spec.wheelbase)
    modal = simulate(ss, om, t, road).traces
    monkeypatch.setattr(sim, "_MODAL_COND_LIMIT", 0.0)
    real = simulate(ss, om, t, road).traces
    assert np.all(_max_rel(modal, real, floor=1e-6) <= 1e-9)


@pytest.mark.parametrize("motor", ["integral", "detached", "suspended"])
def test_decoupled_vehicle_equals_quarter_car_in_time(motor: str) -> None:
    # Decoupled body, jump on both tracks (front and rear delayed: heave + pitch, no warp): every
    # corner is exactly its quarter car driven by that axle's road. Both sides exact; 1e-9 of peak.
    spec, ss, om = _vehicle(motor, name="decoupled")
    t = np.arange(0, 9001) * 1e-3
    road = Jump().wheel_inputs(t, 20.0, spec.wheelbase)
    veh = simulate(ss, om, t, road)
    q = preset("seed-low", motor)
    qnet = q.network()
    pairs = {"contact_force": "contact_force", "contact_force_total": "contact_force_total", "body_accel": "body_accel", "wheel_accel": "wheel_accel",
             "suspension_travel": "suspension_travel"}
    if motor == "suspended":
        pairs["motor_rattle"] = "motor_rattle"
    for i, c in enumerate(CORNERS):
        quarter = simulate_network(qnet, q.outputs(qnet), t, road[i : i + 1])
        for vname, qname in pairs.items():
            a, b = veh.trace(f"{vname}_{c}"), quarter.trace(qname)
            assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b)), (c, vname)


def test_random_road_rms_matches_spectrum() -> None:
    # ISO C at 20 m/s, uncorrelated tracks, periodic profile of 60 s: simulate two periods and
    # take statistics over the second (start transient < 1e-12 after 60 s at ζω ≥ 1.9 /s).
    # Exact reference: ∫ (|H_L|² + |H_R|²) Gq df over the band, with H_L = H_fl + H_rl e^{−jωL/v}
    # from the exact displacement gains, trapezoid on 40001 points (spacing 1.4 mHz ≪ the
    # narrowest resonance, 0.6 Hz wide: quadrature error < 1e-5).
    # Statistics: the mean square over one period is Σ_k σ_k²·X_k, X_k ~ Exp(1) independent,
    # σ_k² = Σ_tracks |H(f_k)|² Gd(n_k) Δn, so its relative std is s = √Σσ_k⁴ / Σσ_k². We accept
    # |MS_sim/MS_exact − 1| ≤ 4 s + 0.01 (4 s: ≥ 99.99 % under the normal approximation;
    # 0.01 bounds the deterministic bias of the linear interpolation, ≤ 1 − sinc²(f·Δt) ≈ 1 % at
    # the band's top, 56.6 Hz, and of the grid sum versus the integral).
    spec, ss, om = _vehicle("integral")
    dt, v, period = 1e-3, 20.0, 60000
    road = RandomRoad.iso("C", seed=7, period_samples=period)
    t = np.arange(2 * period) * dt
    heights = road.wheel_inputs(t, v, spec.wheelbase)
    res = simulate(ss, om, t, heights, t_from=period * dt, keep_traces=False)
    names = ["cg_accel", "pitch", "roll", "contact_force_fl", "suspension_travel_rr", "wheel_accel_fl"]
    idx = [om.names.index(n) for n in names]
    spectrum = road.spectrum(v)
    delay = spec.wheelbase / v

    def track_power(f: np.ndarray) -> np.ndarray:
        h = displacement_response(ss, om, f)[:, idx]  # (F, outputs, 4)
        lag = np.exp(-2j * np.pi * f * delay)[:, None]
        return np.abs(h[..., 0] + h[..., 2] * lag) ** 2 + np.abs(h[..., 1] + h[..., 3] * lag) ** 2

    f = np.linspace(road.band[0] * v, road.band[1] * v, 40001)
    ms_exact = np.trapezoid(track_power(f) * spectrum.displacement_psd(f)[:, None], f, axis=0)
    comp = road.components(t.size, dt, v)
    inside = comp["n"][(comp["n"] >= road.band[0]) & (comp["n"] <= road.band[1])]
    sig2 = track_power(inside * v) * (spectrum.spatial_psd(inside) * float(comp["dn"]))[:, None]
    rel_std = np.sqrt(np.sum(sig2**2, axis=0)) / np.sum(sig2, axis=0)
    ms_sim = res.rms[idx] ** 2
    assert np.all(np.abs(ms_sim / ms_exact - 1.0) <= 4.0 * rel_std + 0.01), (ms_sim / ms_exact - 1, rel_std)
    assert np.all(rel_std < 0.3)  # the check is informative: the tolerance is not vacuous


def test_unstable_and_singular_designs_give_nan() -> None:
    # Batch of three: a normal design, one with negative suspension damping (unstable), one with
    # a NaN mount stiffness (non-finite matrices). Only the first is computed; it equals the
    # single-design run to rounding.
    base = vehicle_preset("small-ev", "seed-low", "suspended")
    spec = base.with_(c2=np.array([1496.0, -3000.0, 1496.0]), k3=np.array([32000.0, 32000.0, 32000.0]))
    object.__setattr__(spec, "k3", np.array([32000.0, 32000.0, np.nan]))  # bypass validation on purpose
    net, outs, ss = spec.state_space("suspended")
    om = output_map(net, outs, ss)
    t = np.arange(0, 2001) * 1e-3
    road = Sine(10.0).wheel_inputs(t, 20.0, spec.wheelbase)
    res = simulate(ss, om, t, road)
    assert res.stable.tolist() == [True, False, False]
    assert np.all(np.isfinite(res.peak[0])) and np.all(np.isnan(res.peak[1:]))
    one = simulate_vehicle(base, "suspended", Sine(10.0), 20.0, duration=2.0).result
    assert np.allclose(res.peak[0], one.peak, rtol=1e-10, atol=0)


def test_statistics_window_and_summary() -> None:
    run = simulate_vehicle(vehicle_preset("small-ev", "seed-low", "suspended"), "suspended", Sine(15.0), 20.0, 3.0, t_from=1.0)
    res = run.result
    i = res.index("cg_accel")
    tr = res.trace("cg_accel")[res.t >= 1.0]
    assert res.peak[i] == np.max(np.abs(tr)) and res.rms[i] == pytest.approx(math.sqrt(np.mean(tr**2)), rel=1e-12)
    s = summary(res)
    assert set(s) >= {"cg_accel", "wheel_accel", "contact_force", "motor_rattle", "per_wheel"}
    assert s["wheel_accel"]["peak"] == max(s["per_wheel"][c]["wheel_accel"]["peak"] for c in CORNERS)
    no_motor = summary(simulate_vehicle(vehicle_preset("small-ev", "seed-low", "integral"), "integral", Sine(15.0), 20.0, 0.5).result)
    assert "motor_rattle" not in no_motor


def test_bad_inputs() -> None:
    spec, ss, om = _vehicle("integral")
    t = np.arange(0, 101) * 1e-3
    with pytest.raises(InputError, match=r"road must have shape \(inputs=4, samples=101\)"):
        simulate(ss, om, t, np.zeros((3, 101)))
    with pytest.raises(InputError, match="t must be uniformly spaced"):
        simulate(ss, om, np.r_[t[:50], t[51:] + 1e-4], np.zeros((4, 100)))
    with pytest.raises(InputError, match="t_from must be at most the last sample time"):
        simulate(ss, om, t, np.zeros((4, 101)), t_from=5.0)
    with pytest.raises(InputError, match="speed must be a finite number > 0 m/s, got -1"):
        simulate_vehicle(spec, "integral", Sine(10.0), -1.0)
    with pytest.raises(InputError, match="duration must be a finite number > 0 s"):
        simulate_vehicle(spec, "integral", Sine(10.0), 20.0, duration=0.0)
