"""Exact whole-vehicle RMS with the wheelbase delay, against independent methods.

References, none of which uses mounttune.metrics.vehicle_exact:

* spectral quadrature of |H_f(jω) + H_r(jω)·e^{−jωτ}|² S_u, with H from the exact displacement
  gains of mounttune.simulate.engine.displacement_response (Gauss–Legendre, written here);
* the mean square of long seeded time simulations (mounttune.simulate.vehicle_run over a
  RandomRoad), with the standard error of independent batch means;
* the quarter car's exact RMS (mounttune.metrics.rms, transfer polynomials + Åström's recursion);
* scipy's Lyapunov solver for the in-phase input (τ = 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.linalg

from mounttune.errors import InputError
from mounttune.metrics.rms import rms as quarter_rms
from mounttune.metrics.vehicle_exact import delayed_white_variance, track_weights
from mounttune.metrics.vehicle_rms import vehicle_rms
from mounttune.models.quarter import preset
from mounttune.models.vehicle import CORNERS, vehicle_preset
from mounttune.road.profiles import RandomRoad
from mounttune.road.spectrum import RoadSpectrum
from mounttune.simulate.engine import displacement_response, output_map, simulate
from mounttune.units import quantity

MOTORS = ("integral", "detached", "suspended")
ROAD = RoadSpectrum.iso("C", 20.0)
LEFT_RIGHT = {
    "correlated": [(np.array([1.0, 1, 0, 0]), np.array([0.0, 0, 1, 1]))],
    "independent": [(np.array([1.0, 0, 0, 0]), np.array([0.0, 0, 1, 0])), (np.array([0.0, 1, 0, 0]), np.array([0.0, 0, 0, 1]))],
}


def _gauss(edges: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(k)
    a, b = edges[:-1, None], edges[1:, None]
    return ((a + b) / 2 + (b - a) / 2 * x).ravel(), ((b - a) / 2 * w).ravel()


@dataclass
class Spectral:
    """Per-frequency velocity gains of each track, |H|² integrands, on a quadrature grid."""

    names: tuple[str, ...]
    f: np.ndarray
    w: np.ndarray
    h: np.ndarray  # displacement gains (F, p, 4)


def _spectral(spec, motor: str, f: np.ndarray, w: np.ndarray) -> Spectral:
    net, outs, ss = spec.state_space(motor)
    om = output_map(net, outs, ss)
    return Spectral(om.names, f, w, displacement_response(ss, om, f))


def _track_power(s: Spectral, tracks: str, tau: float) -> np.ndarray:
    """Σ_tracks |H_v,f + H_v,r e^{−jωτ}|² (F, p), H_v = H_disp/(jω): the gain from road velocity."""
    jw = 2j * np.pi * s.f[:, None]
    lag = np.exp(-jw * tau)
    return sum(np.abs((s.h @ a + (s.h @ b) * lag) / jw) ** 2 for a, b in LEFT_RIGHT[tracks])


def _edges(f1: float) -> np.ndarray:
    return np.concatenate([np.linspace(0.0, 50.0, 251)[:-1], np.linspace(50.0, f1, int(round((f1 - 50.0) / 4.0)) + 1)])


def quadrature_reference(spec, motor: str, tracks: str, tau: float, su: float, f1: float = 5000.0):
    """Variance = ∫_0^∞ Σ_tracks |H_f + H_r e^{−jωτ}|²/ω² · S_u df (single-sided S_u), all outputs.

    [0, 50] Hz on 0.2 Hz panels and [50, f1] Hz on ~4 Hz panels, 8 Gauss points each (the body
    modes, 0.6 Hz wide, and the e^{−jωτ} ripple, period 1/τ = 7.4 Hz, are resolved: panels of
    0.05 and 1 Hz change the result by < 4e-13 for every finite output). Above f1 the front and rear parts are integrated
    with f = f1/u (their 1/f² tails are smooth in u) and the oscillating cross part is bounded by
    2∫|H_f||H_r| S_u df, returned as ``tail_bound`` (≤ 6e-7 of the variance here).
    Returns (names, variance (p,), tail_bound (p,)).
    """
    f, w = _gauss(_edges(f1), 8)
    low = _spectral(spec, motor, f, w)
    var = su * np.sum(_track_power(low, tracks, tau) * w[:, None], axis=0)
    u, wu = _gauss(np.linspace(0.0, 1.0, 9), 16)
    high = _spectral(spec, motor, f1 / u, wu * f1 / u**2)
    jw = 2j * np.pi * high.f[:, None]
    parts = [(np.abs(high.h @ a / jw), np.abs(high.h @ b / jw)) for a, b in LEFT_RIGHT[tracks]]
    var = var + su * np.sum(sum(hf**2 + hr**2 for hf, hr in parts) * high.w[:, None], axis=0)
    bound = su * np.sum(sum(2 * hf * hr for hf, hr in parts) * high.w[:, None], axis=0)
    return low.names, var, bound


# ----- exact = spectral quadrature ------------------------------------------------------------------
@pytest.mark.parametrize("motor", MOTORS)
def test_exact_equals_spectral_quadrature(motor: str) -> None:
    # Both tracks models, every output. Tolerance 1e-6 relative (observed ≤ 2e-13: the
    # quadrature's own error; its cross-term tail bound is < 6e-7). Dropping the cross term,
    # doubling it or delaying the front instead of the rear changes pitch by > 10 %.
    spec = vehicle_preset("small-ev", "seed-low", motor)
    tau = spec.wheelbase / ROAD.speed
    for tracks in ("correlated", "independent"):
        names, ref, tail = quadrature_reference(spec, motor, tracks, tau, ROAD.white_velocity_psd)
        res = vehicle_rms(spec, motor, ROAD, tracks=tracks)
        exact = np.array([float(res.values[n]) ** 2 for n in names])
        infinite = {n for n, v in zip(names, exact) if not np.isfinite(v)}
        expected_inf = {n for n in names if quantity(n).white_finite is False}
        if tracks == "independent":
            expected_inf.add("roll")  # its static part follows two independent random walks
        assert infinite == expected_inf, tracks
        fin = np.array([n not in infinite for n in names])
        assert np.all(tail[fin] <= 1e-6 * ref[fin])
        err = np.abs(exact[fin] - ref[fin])
        assert np.all(err <= 1e-6 * ref[fin] + 1e-20), (tracks, np.max(err / (ref[fin] + 1e-300)))
        # the cross term is a real part of the result: without it pitch would be off by > 10 %
        i = names.index("pitch")
        assert abs(float(res.cross["pitch"])) > 0.1 * exact[i]


def test_front_rear_order_and_cross_term_matter() -> None:
    # Mutation check on the same reference: doubling the cross term or exchanging the roles of
    # front and rear (delaying the front wheels) moves the value > 1e-3 from the quadrature, a
    # thousand times the tolerance of the test above.
    spec = vehicle_preset("small-ev", "seed-low", "integral")
    tau = spec.wheelbase / ROAD.speed
    names, ref, _ = quadrature_reference(spec, "integral", "independent", tau, ROAD.white_velocity_psd)
    res = vehicle_rms(spec, "integral", ROAD, tracks="independent")
    i = names.index("suspension_travel_fl")
    exact = float(res.values["suspension_travel_fl"]) ** 2
    assert exact == pytest.approx(ref[i], rel=1e-6)
    wrong = float(res.direct["suspension_travel_fl"] + 2 * res.cross["suspension_travel_fl"])
    assert abs(wrong / ref[i] - 1) > 1e-3
    # the reversed delay (front delayed behind rear) is a different number
    rev = delayed_white_variance(*_matrices(spec, "integral"), [t.__class__(t.rear, t.front) for t in track_weights("independent")],
                                 tau, ROAD.white_velocity_psd / 2)
    assert abs(rev.variance[i] / ref[i] - 1) > 1e-3


def _matrices(spec, motor):
    net, outs, ss = spec.state_space(motor)
    c, d, e = net.output_matrices(outs, ss.A, ss.B)
    return ss.A, ss.B, c, d, e


# ----- exact = long seeded time simulations ---------------------------------------------------------
@dataclass(frozen=True)
class _SameTracks:
    """A RandomRoad whose right track repeats the left one (fully correlated tracks)."""

    road: RandomRoad

    @property
    def description(self) -> str:
        return self.road.description + ", right track = left track"

    def wheel_inputs(self, t, speed, wheelbase):
        h = self.road.wheel_inputs(t, speed, wheelbase)
        return h[[0, 0, 2, 2]]

    def default_duration(self, speed, wheelbase):
        return self.road.default_duration(speed, wheelbase)


SIM_OUTPUTS = ["cg_accel", "pitch", "pitch_accel", "body_accel_fl", "body_accel_rr",
               "suspension_travel_fl", "suspension_travel_rl", "motor_rattle_fl"]


@pytest.mark.parametrize("tracks", ["independent", "correlated"])
def test_exact_equals_mean_of_seeded_simulations(tracks: str) -> None:
    # Suspended motor, ISO C at 20 m/s, dt = 1 ms. Four seeded RandomRoad runs of 10 s + 10 × 30 s
    # (band from the first harmonic of the 310 s road to just below the sampling limit
    # 0.5/(v·dt) = 25 cycles/m = 500 Hz); the first 10 s are dropped (start transient
    # < e^{−2·1.9·10}) and each run is cut into 10 batches of 30 s. SE = std(batch means)/√40:
    # batches of different seeds are independent, neighbours within a run correlate only over the
    # car's memory (~1/σ_min = 0.5 s ≪ 30 s). Deterministic bias of the simulated road against
    # white velocity, from the quadrature reference: the variance outside the simulated band
    # [Δn/2·v, 500 Hz] plus the first-order hold's attenuation 1 − sinc⁴(f·dt) inside it —
    # asserted < 0.25 SE, so the 4 SE check is a statistical one. (contact_force is left out:
    # 0.7 % of its variance lies above 500 Hz; roll_accel only on independent tracks, as the
    # symmetric car does not roll on correlated ones.) Dropping the cross term moves pitch by
    # 30 % (asserted > 4 SE below).
    motor, v, dt, runs, batches, batch, lead = "suspended", 20.0, 1e-3, 4, 10, 30000, 10000
    names = SIM_OUTPUTS + (["roll_accel"] if tracks == "independent" else [])
    spec = vehicle_preset("small-ev", "seed-low", motor)
    samples = lead + batches * batch
    band = (1.0 / (samples * dt * v), 0.999 * 0.5 / (v * dt))
    ms = []
    for seed in range(runs):
        road = RandomRoad.iso("C", seed=seed, band=band, period_samples=samples)
        profile = road if tracks == "independent" else _SameTracks(road)
        # the engine itself: simulate_vehicle's guard of 10 samples per period (against silent
        # aliasing of user roads) refuses this deliberately wide band, whose first-order-hold
        # attenuation the bias term below accounts for exactly
        t = np.arange(samples) * dt
        net, outs, ss = spec.state_space(motor)
        run = simulate(ss, output_map(net, outs, ss), t, profile.wheel_inputs(t, v, spec.wheelbase))
        y = np.stack([run.trace(n)[lead:] for n in names])  # (outputs, batches·batch)
        ms.append(np.mean(y.reshape(len(names), batches, batch) ** 2, axis=-1).T)
    ms = np.concatenate(ms)
    mean, se = ms.mean(axis=0), ms.std(axis=0, ddof=1) / np.sqrt(ms.shape[0])
    exact = vehicle_rms(spec, motor, ROAD, names, tracks=tracks)
    var = np.array([float(exact.values[n]) ** 2 for n in names])
    # the deterministic bias, by the independent quadrature (white spectrum minus simulated one)
    tau = spec.wheelbase / v
    f, w = _gauss(_edges(5000.0), 8)
    s = _spectral(spec, motor, f, w)
    idx = [s.names.index(n) for n in names]
    power = _track_power(s, tracks, tau)[:, idx] * ROAD.white_velocity_psd
    f_lo, f_hi = 0.5 * band[0] * v, band[1] * v
    seen = np.where((f >= f_lo) & (f <= f_hi), np.sinc(f * dt) ** 4, 0.0)
    bias = np.sum(power * (1.0 - seen)[:, None] * w[:, None], axis=0)
    assert np.all(bias <= 0.25 * se), dict(zip(names, bias / se))
    z = (mean - var) / se
    assert np.all(np.abs(z) <= 4.0), dict(zip(names, z))
    assert np.all(se <= 0.03 * var)  # informative: a 30 % (pitch) error would show
    i = names.index("pitch")
    assert abs(mean[i] - float(exact.direct["pitch"])) > 4.0 * se[i]


# ----- decoupled vehicle = four quarter cars ----------------------------------------------------------
@pytest.mark.parametrize("motor", MOTORS)
def test_decoupled_vehicle_equals_four_quarter_cars(motor: str) -> None:
    # Decoupled body: each corner is its quarter car for any road without warp. Correlated tracks
    # (fl = fr, rl = rr) have none, whatever the delay, so every corner output equals the quarter
    # car's exact RMS (a different method: transfer polynomials and Åström's recursion) to
    # rounding. Independent tracks do warp the car: the corners then differ (> 0.5 %).
    spec = vehicle_preset("decoupled", "seed-low", motor)
    q = quarter_rms(preset("seed-low", motor), ROAD)
    pairs = ["contact_force", "body_accel", "suspension_travel"] + (["motor_rattle"] if motor == "suspended" else [])
    same = vehicle_rms(spec, motor, ROAD, tracks="correlated")
    other = vehicle_rms(spec, motor, ROAD, tracks="independent")
    worst = 0.0
    for c in CORNERS:
        for name in pairs:
            assert float(same.values[f"{name}_{c}"]) == pytest.approx(float(q.values[name]), rel=1e-9), (c, name)
            worst = max(worst, abs(float(other.values[f"{name}_{c}"]) / float(q.values[name]) - 1))
        for name in ("contact_force_total", "wheel_accel"):  # infinite in both (c1 feedthrough)
            assert float(same.values[f"{name}_{c}"]) == float(q.values[name]) == np.inf
    assert worst > 5e-3


# ----- τ → 0 --------------------------------------------------------------------------------------------
def test_zero_delay_equals_single_in_phase_input() -> None:
    # τ = 0: front and rear see the same signal, i.e. one input b_f + b_r: the H2 norm
    # C P Cᵀ with scipy's Lyapunov solution (Bartels–Stewart) for that input (to 1e-9). And the
    # exact value is continuous as τ → 0.
    motor = "suspended"
    spec = vehicle_preset("small-ev", "seed-low", motor)
    a, b, c, d, e = _matrices(spec, motor)
    names = [o.name for o in spec.outputs(motor)]
    level = ROAD.white_velocity_psd / 2
    for tracks in ("correlated", "independent"):
        res = delayed_white_variance(a, b, c, d, e, track_weights(tracks), 0.0, level)
        ref = np.zeros(len(names))
        for wf, wr in LEFT_RIGHT[tracks]:
            bb = b @ (wf + wr)
            p = scipy.linalg.solve_continuous_lyapunov(a, -np.outer(bb, bb))
            ref += level * np.einsum("pi,ij,pj->p", c, p, c)
        # pitch and roll are zero here (symmetric car, in-phase axles): 1e-14 rad² absolute
        fin = np.isfinite(res.variance)
        assert np.allclose(res.variance[fin], ref[fin], rtol=1e-9, atol=1e-14)
        # continuity: at τ = 1e-7 s within 1e-6 of each output's variance at the real delay
        # (the axle-difference outputs grow like τ: pitch_accel reaches 1e-9 rad²/s⁴)
        near = delayed_white_variance(a, b, c, d, e, track_weights(tracks), 1e-7, level)
        real = delayed_white_variance(a, b, c, d, e, track_weights(tracks), spec.wheelbase / ROAD.speed, level)
        assert np.all(np.abs(near.variance[fin] - ref[fin]) <= 1e-6 * real.variance[fin] + 1e-14)


def test_modal_path_equals_scipy_gramian_path() -> None:
    # The eigen-decomposition path and the real Gramian fallback (scipy Lyapunov + expm) agree,
    # and the fallback is taken for a design whose eigenvector matrix is ill-conditioned: an
    # exactly defective 2-state system (double pole at −1), where the modal path cannot be used.
    spec = vehicle_preset("small-ev", "seed-low", "suspended")
    a, b, c, d, e = _matrices(spec, "suspended")
    from mounttune.metrics import vehicle_exact as ve

    tw = track_weights("independent")
    wf = np.array([t.front for t in tw]).T
    wr = np.array([t.rear for t in tw]).T
    m = ve._modal_terms(a[None], (b @ wf)[None], (b @ wr)[None], c[None], 0.135)
    g = ve._gramian_terms(a[None], (b @ wf)[None], (b @ wr)[None], c[None], 0.135)
    for key in ("norms", "cross", "window"):  # per output, relative to its largest term
        scale = np.max(np.abs(g[key].reshape(g[key].shape[:2] + (-1,))), axis=-1)[..., None] + 1e-300
        diff = np.abs(m[key] - g[key]).reshape(scale.shape[:2] + (-1,))
        assert np.max(diff / scale) < 1e-8, key
    # defective: x1' = −x1 + x2, x2' = −x2 + u; y = x1. h(t) = t e^{−t}; front and rear inputs the same column.
    ad = np.array([[-1.0, 1.0], [0.0, -1.0]])
    bd = np.array([[0.0], [1.0]])
    res = delayed_white_variance(ad, np.hstack([bd, bd]), np.array([[1.0, 0.0]]), np.zeros((1, 2)), np.zeros((1, 2)),
                                 [ve.Track((1.0, 0.0), (0.0, 1.0))], 0.5, 1.0)
    assert not bool(res.modal)
    # ∫ t e^{−t}·(t+τ) e^{−(t+τ)} dt = e^{−τ}(1/4 + τ/4); ‖h‖² = 1/4 each
    tau = 0.5
    expected = 0.25 + 0.25 + 2 * np.exp(-tau) * (0.25 + tau / 4)
    assert float(res.variance[0]) == pytest.approx(expected, rel=1e-12)


# ----- widely separated axles ----------------------------------------------------------------------------
def test_cross_term_vanishes_for_widely_separated_axles() -> None:
    # Under white road velocity the inputs of the two axles are uncorrelated at any lag τ > 0;
    # the cross term exists only because the car still remembers the front wheel's input when the
    # rear wheel gets it, so it decays like e^{−σ_min τ} (σ_min the slowest modal decay rate,
    # here 1.96 /s). Expectation: at the real wheelbase it matters (≥ 5 % of the direct part for
    # cg_accel and pitch), at a 60 m wheelbase (τ = 3 s) it is below e^{−σ_min τ}·(its τ = 0 share)
    # ≈ 3e-3, and at 200 m (τ = 10 s) below 1e-6 — the axles add as independent inputs.
    motor = "suspended"
    spec = vehicle_preset("small-ev", "seed-low", motor)
    sigma = -np.max(np.real(np.linalg.eigvals(_matrices(spec, motor)[0])))
    names = ["cg_accel", "pitch_accel", "body_accel_fl", "suspension_travel_rl", "contact_force_fl"]
    share = {}
    for wheelbase in (2.7, 60.0, 200.0):
        s = spec.with_(lf=wheelbase / 2, lr=wheelbase / 2, pitch_inertia=0.9 * spec.sprung_mass * wheelbase**2 / 4)
        r = vehicle_rms(s, motor, ROAD, names, tracks="independent")
        share[wheelbase] = np.array([abs(float(r.cross[n])) / float(r.direct[n]) for n in names])
    assert share[2.7][0] >= 0.05
    assert np.all(share[60.0] <= np.exp(-sigma * 3.0))
    assert np.all(share[200.0] <= 1e-6)


# ----- batches and errors ---------------------------------------------------------------------------------
def test_batch_equals_single_designs() -> None:
    k3 = np.array([8e3, 32e3, 1.2e5])
    c3 = np.array([200.0, 1000.0, 3000.0])
    base = vehicle_preset("small-ev", "seed-low", "suspended")
    batch = vehicle_rms(base.with_(k3=k3[:, None], c3=c3[None, :]), "suspended", ROAD)
    assert batch.values["cg_accel"].shape == (3, 3)
    for i in range(3):
        for j in range(3):
            one = vehicle_rms(base.with_(k3=float(k3[i]), c3=float(c3[j])), "suspended", ROAD)
            for n in ("cg_accel", "pitch", "motor_rattle_rl", "contact_force_fr"):
                assert batch.values[n][i, j] == pytest.approx(float(one.values[n]), rel=1e-12)
    assert np.all(batch.rel_error["cg_accel"] < 1e-9)


def test_unstable_design_is_infinite_and_band_limited_road_is_refused() -> None:
    base = vehicle_preset("small-ev", "seed-low", "integral")
    a, b, c, d, e = _matrices(base, "integral")
    unstable = delayed_white_variance(-a, b, c, d, e, track_weights("correlated"), 0.1, 1.0)
    assert np.all(np.isinf(unstable.variance))
    with pytest.raises(InputError, match="w = 2"):
        vehicle_rms(base, "integral", RoadSpectrum.iso("C", 20.0, band=(0.011, 2.83)))
    with pytest.raises(InputError, match="tracks"):
        vehicle_rms(base, "integral", ROAD, tracks="left")


def test_road_holding_per_wheel() -> None:
    spec = vehicle_preset("small-ev", "seed-low", "suspended")
    res = vehicle_rms(spec, "suspended", ROAD)
    hold = res.road_holding()
    loads = spec.static_wheel_loads("suspended")
    for c in CORNERS:
        assert float(hold[f"dynamic_load_ratio_{c}"]) == pytest.approx(float(res.values[f"contact_force_{c}"]) / float(loads[c]))
    assert float(hold["dynamic_load_ratio"]) == max(float(hold[f"dynamic_load_ratio_{c}"]) for c in CORNERS)


# ----- the command ------------------------------------------------------------------------------------------
def test_cli_vehicle_rms_json_equals_library(cli) -> None:
    res = cli("rms", "--vehicle", "small-ev", "--motor", "suspended", "--json", "--detail", "--tracks", "correlated", "--k3", "20000")
    assert res.returncode == 0, res.stderr
    data = res.json()
    spec = vehicle_preset("small-ev", "seed-low", "suspended", k3=20000.0)
    lib = vehicle_rms(spec, "suspended", ROAD, tracks="correlated")
    assert data["rms"]["pitch"] == pytest.approx(float(lib.values["pitch"]), rel=1e-12)
    assert data["rms"]["contact_force_total_fl"] is None  # infinite: strict JSON null
    assert data["method"]["cg_accel"] == "exact H2 (Gramian, wheelbase delay)"
    assert data["delay_s"] == pytest.approx(2.7 / 20.0)
    table = cli("rms", "--vehicle", "small-ev", "--motor", "integral")
    assert table.returncode == 0 and "exact H2 (Gramian, wheelbase delay)" in table.stdout
    assert "dynamic_load_ratio_rl" in table.stdout


def test_cli_vehicle_rms_refuses_band_limited_road(cli) -> None:
    res = cli("rms", "--vehicle", "small-ev", "--iso-band")
    assert res.returncode == 2 and "white road velocity" in res.stderr
    bad = cli("rms", "--vehicle", "small-ev", "--tracks", "left")
    assert bad.returncode == 2 and "--tracks" in bad.stderr
