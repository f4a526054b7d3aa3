"""Blind spots of issue 24 (3/3): resumption of an optuna study, one-sided validity checks, grids
that must contain a point, the limit distance on a hand-built polygon, and the claim thresholds.

Every expected value is hand-written, its source in a comment next to it.
"""

from __future__ import annotations

import math
import types
from pathlib import Path

import numpy as np
import pytest

from mounttune.design.limits import LimitFront, compare_with_limit
from mounttune.design.robust import LoadCase, RobustSpec, dense_grid_scenarios
from mounttune.models.mount_fit import MountData, _grid, fit_generalised_maxwell, synthetic_fractional_zener
from mounttune.review import claims
from mounttune.simulate.validity import linear_validity

ROOT = Path(__file__).resolve().parents[1]


# ----- resumption: a resumed optuna study continues its random stream ---------------------------------
def test_resumed_optuna_study_draws_new_designs_instead_of_replaying_the_first(tmp_path: Path) -> None:
    """NSGA-II's first generation (population 20) is random sampling from the sampler's seed. A study
    interrupted after 10 trials and resumed to 20 must hold 20 distinct designs, as the uninterrupted
    study does; a resumed sampler restarted on the same seed would draw the first 10 again (the
    replayed study: a fresh run of 10 trials on that seed)."""
    from mounttune.design.problem import QuarterCarProblem
    from mounttune.design.study import load_study
    from mounttune.optimizers import optimize

    p = QuarterCarProblem(load_study(ROOT / "studies" / "default.toml"))
    settings = {"trials": 20, "sampler": "nsga2", "population": 20, "batch": 10}
    first = optimize(p, "optuna", settings, seed=5, results_dir=tmp_path / "r", study_name="s", stop_after=10)
    resumed = optimize(p, "optuna", settings, seed=5, results_dir=tmp_path / "r", study_name="s")
    whole = optimize(p, "optuna", settings, seed=5, results_dir=tmp_path / "u", study_name="s")
    replay = optimize(p, "optuna", {**settings, "trials": 10}, seed=5, results_dir=tmp_path / "p", study_name="s")
    X = resumed.candidates.X
    assert len(X) == 20 and np.array_equal(X[:10], first.candidates.X)
    assert np.array_equal(replay.candidates.X, first.candidates.X)  # same seed, same first draws
    assert len(np.unique(whole.candidates.X, axis=0)) == 20
    assert len(np.unique(X, axis=0)) == 20  # no design drawn twice
    assert not np.any(np.all(X[10:, None, :] == replay.candidates.X[None, :, :], axis=2))


# ----- one-sided checks: suspension travel beyond the clearance in both directions ------------------------
def _linear_result(travel: np.ndarray, rattle: np.ndarray, ft: np.ndarray, dt: float = 0.01) -> types.SimpleNamespace:
    """A stand-in for a linear SimulationResult with traces (one design) of a quarter car."""
    traces = {"contact_force_total": ft, "suspension_travel": travel, "motor_rattle": rattle}
    t = np.arange(travel.size) * dt
    return types.SimpleNamespace(traces=traces, t=t, names=list(traces), trace=lambda n: traces[n][None, :])


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["bump", "rebound"])
def test_linear_validity_flags_travel_and_rattle_beyond_the_clearance_either_way(sign: float) -> None:
    # 0.1 m of travel at samples 3 and 4 (0.03 s, 0.04 s) against the 0.08 m clearance: 2 samples × 0.01 s
    travel = np.zeros(10)
    travel[3:5] = sign * 0.1
    rattle = np.zeros(10)
    rattle[6] = -sign * 0.02  # 0.02 m against the 0.015 m rattle space, the other way
    res = linear_validity(_linear_result(travel, rattle, np.zeros(10)), {"": 3800.0})["wheel"]
    assert res["travel"]["violated"] and res["travel"]["first_s"] == pytest.approx(0.03)
    assert res["travel"]["time_beyond_s"] == pytest.approx(0.02)
    assert res["travel"]["peak_over_limit"] == pytest.approx(0.1 / 0.08)
    assert res["rattle"]["violated"] and res["rattle"]["first_s"] == pytest.approx(0.06)
    assert res["rattle"]["peak_over_limit"] == pytest.approx(0.02 / 0.015)
    assert not res["tyre_tension"]["violated"]


def test_linear_validity_within_the_clearance_both_ways_and_tyre_tension_one_way() -> None:
    """At ±0.079 m (inside 0.08) nothing is flagged; the tyre check is one-sided by definition: the
    dynamic tyre force Ft above the static load W pulls the wheel (flagged), far below it only
    presses the tyre harder (not flagged)."""
    travel = np.array([0.0, 0.079, -0.079, 0.0])
    ft = np.array([0.0, -9000.0, 3801.0, 0.0])
    res = linear_validity(_linear_result(travel, np.zeros(4), ft), {"": 3800.0})["wheel"]
    assert not res["travel"]["violated"] and not res["rattle"]["violated"]
    assert res["tyre_tension"]["violated"] and res["tyre_tension"]["first_s"] == pytest.approx(0.02)
    assert res["tyre_tension"]["time_beyond_s"] == pytest.approx(0.01)


# ----- grids that must contain a point --------------------------------------------------------------
def test_robust_dense_grid_holds_the_centre_first_and_every_node_of_the_box() -> None:
    """5 points per axis on [−1, 1]: nodes −1, −0.5, 0, 0.5, 1 (hand); 25 per case; the centre (the
    nominal design, factors 1) first in each case."""
    spec = RobustSpec(tolerance={"k3": 0.1, "c3": 0.2}, cases=(LoadCase("nominal"), LoadCase("laden", {"m2": 400.0})))
    grid = dense_grid_scenarios(spec, 5)
    assert len(grid) == 50
    nodes = {(a, b) for a in (-1.0, -0.5, 0.0, 0.5, 1.0) for b in (-1.0, -0.5, 0.0, 0.5, 1.0)}
    for case in (0, 1):
        rows = grid.units[grid.case == case]
        assert np.array_equal(rows[0], [0.0, 0.0])
        assert {tuple(map(float, r)) for r in rows} == nodes
    assert grid.factors("k3")[0] == 1.0 and grid.factors("c3")[25] == 1.0
    assert sorted(set(np.round(grid.factors("c3"), 12))) == [0.8, 0.9, 1.0, 1.1, 1.2]


def test_robust_samples_start_at_the_centre_then_the_corners() -> None:
    spec = RobustSpec(tolerance={"k3": 0.1, "c3": 0.2}, samples=3)
    u = spec.box_units(seed=1)
    assert u.shape == (1 + 4 + 3, 2)
    assert np.array_equal(u[0], [0.0, 0.0])
    assert {tuple(map(float, r)) for r in u[1:5]} == {(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)}
    assert np.all(np.abs(u[5:]) <= 1.0)


def test_mount_fit_grid_spans_one_step_beyond_both_ends_of_the_data() -> None:
    """Module docstring: per_decade points per decade anchored at the decades, from one grid step below
    fmin to one above fmax. 0.5–100 Hz, 4 per decade: 10^(k/4) for k = −3 … 9 (floor(4·log10 0.5) − 1 = −3,
    4·log10 100 + 1 = 9), i.e. 0.178 … 177.8 Hz."""
    np.testing.assert_allclose(_grid(0.5, 100.0, 4), 10.0 ** (np.arange(-3, 10) / 4.0), rtol=1e-14)
    f = np.geomspace(0.5, 100.0, 40)
    k = synthetic_fractional_zener(f, 3.0e4, 9.0e4, 0.01, 0.5)
    fit = fit_generalised_maxwell(MountData(f, k.real, k.imag), terms=4, per_decade=4)
    assert fit.grid_hz[0] < f[0] and fit.grid_hz[-1] > f[-1]
    assert fit.grid_hz[-1] == pytest.approx(10.0**2.25, rel=1e-12)  # 177.8 Hz, one step above 100 Hz
    assert fit.grid_hz[0] == pytest.approx(10.0**-0.75, rel=1e-12)
    assert fit.band_hz == (pytest.approx(0.5), pytest.approx(100.0))


# ----- geometry of the limit comparison on a hand-built polygon ---------------------------------------
# Three limit points in scaled mean-square space S = σ²/s², scales s = (2, 0.5), with weight vectors
# chosen by hand so that each line t·S = J supports the polygon (checked by hand at the other points):
S_PTS = np.array([[1.0, 6.0], [2.0, 3.0], [5.0, 1.5]])
W_PTS = np.array([[0.8, 0.2], [0.6, 0.4], [0.25, 0.75]])
SCALES = np.array([2.0, 0.5])
# vertices of the tangent polygon (intersections of neighbouring lines), solved by hand:
# 0.8a + 0.2b = 2.0, 0.6a + 0.4b = 2.4 → (1.6, 3.6); 0.6a + 0.4b = 2.4, 0.25a + 0.75b = 2.375 → (17/7, 33/14)


def _hand_limit() -> LimitFront:
    F = np.sqrt(S_PTS) * SCALES
    return LimitFront(("f0", "f1"), ("mount",), W_PTS, F, (), {}, {}, {}, SCALES, 1.0, 1.0, "hand-built", None)  # type: ignore[arg-type]


def test_limit_distance_on_a_hand_built_polygon() -> None:
    """A passive design at S = (3, 3.5). Objective 0 with s1 ≤ 3.5: the tangent polygon gives
    s0 = 5/3 (between (2, 3) and the vertex (1.6, 3.6)), the chord 11/6 (between (2, 3) and (1, 6));
    objective 1 with s0 ≤ 3: tangents 13/6 (between (17/7, 33/14) and (5, 1.5)), chord 2.5 (between
    (2, 3) and (5, 1.5)). Distance = 100·(1 − √(s_best/s_design)) %."""
    G = np.array([[3.0, 3.5]])
    cmp = compare_with_limit(_hand_limit(), np.sqrt(G) * SCALES, np.array([5.0, 1.25]))
    assert cmp.distance_pct_high is not None and cmp.distance_pct_low is not None
    np.testing.assert_allclose(cmp.distance_pct_high[0], [100 * (1 - math.sqrt(5 / 9)), 100 * (1 - math.sqrt(13 / 21))], rtol=1e-12)
    np.testing.assert_allclose(cmp.distance_pct_low[0], [100 * (1 - math.sqrt(11 / 18)), 100 * (1 - math.sqrt(5 / 7))], rtol=1e-12)


def test_limit_hypervolume_bound_on_a_hand_built_polygon() -> None:
    """The bound is the hypervolume of the limit points with, per pair of neighbours a, b and their
    vertex v, the corners (a0, v1) and (v0, b1): here the non-dominated staircase (1, 3.6), (1.6, 3),
    (2, 33/14), (17/7, 1.5) in S (hand), mapped to RMS σ = √S·s, under the reference (5, 1.25)."""
    stair = np.array([[1.0, 3.6], [1.6, 3.0], [2.0, 33 / 14], [17 / 7, 1.5]])
    x, y = np.sqrt(stair[:, 0]) * SCALES[0], np.sqrt(stair[:, 1]) * SCALES[1]
    ref = np.array([5.0, 1.25])
    xs = np.append(x, ref[0])
    hand = sum((xs[i + 1] - xs[i]) * (ref[1] - y[i]) for i in range(4))
    cmp = compare_with_limit(_hand_limit(), np.array([[4.0, 1.0]]), ref)
    assert cmp.limit_hv_bound == pytest.approx(hand, rel=1e-12)
    assert cmp.limit_hv_reachable < cmp.limit_hv_bound
    assert cmp.passive_hv == pytest.approx((5.0 - 4.0) * (1.25 - 1.0), rel=1e-12)


# ----- claim thresholds, each just inside and just outside ---------------------------------------------
def _claim(cid: str) -> claims.Claim:
    return next(c for c in claims.CLAIMS if c.id == cid)


def _peaks(monkeypatch: pytest.MonkeyPatch, table: dict[tuple[str, str, str], float], freqs: dict | None = None) -> None:
    monkeypatch.setattr(claims, "peak", lambda car, motor, out: (table[car, motor, out], (freqs or {}).get((car, motor, out), 10.0)))


@pytest.mark.parametrize("cid,out", [("IV.B-2", "body_accel"), ("IV.B-3", "body_force")])
@pytest.mark.parametrize("ratio,verdict", [(0.79, "yes"), (0.81, "no"), (1.25, "no")])
def test_suspended_at_least_20_percent_below(monkeypatch, cid, out, ratio, verdict) -> None:
    """Rule: 'at least 20 % below both 2-DOF structures'': suspended = ratio × both others."""
    _peaks(monkeypatch, {("seed-low", m, out): (ratio if m == "suspended" else 1.0) * 100.0 for m in ("suspended", "integral", "detached")})
    assert _claim(cid).check().verdict == verdict


def test_suspended_20_percent_rule_is_partly_when_only_one_structure_is_beaten(monkeypatch) -> None:
    _peaks(monkeypatch, {("seed-low", "suspended", "body_force"): 79.0, ("seed-low", "detached", "body_force"): 100.0,
                         ("seed-low", "integral", "body_force"): 98.0})  # 79 < 80 but 79 > 0.8·98 = 78.4
    assert _claim("IV.B-3").check().verdict == "partly"


@pytest.mark.parametrize("ratio,verdict", [(0.999, "yes"), (1.001, "no")])
def test_suspended_below_both_for_the_contact_force(monkeypatch, ratio, verdict) -> None:
    _peaks(monkeypatch, {("seed-low", m, "contact_force_total"): (ratio if m == "suspended" else 1.0) * 500.0 for m in ("suspended", "integral", "detached")})
    assert _claim("IV.B-1").check().verdict == verdict


@pytest.mark.parametrize("cid,car,paper", [("III.C-2", "seed-high", 120.0), ("III.D-2", "seed-low", 40.0)])
@pytest.mark.parametrize("factor,verdict", [(1.24, "yes"), (1.26, "no"), (0.76, "yes"), (0.74, "no")])
def test_difference_within_25_percent_of_the_papers(monkeypatch, cid, car, paper, factor, verdict) -> None:
    """Rule: 'within ±25 % of the paper's value': integral − detached = factor × the paper's."""
    table = {(c, "detached", "contact_force_total"): 1000.0 for c in ("seed-high", "seed-low")}
    table.update({(c, "integral", "contact_force_total"): 1000.0 + (factor * paper if c == car else 3 * paper) for c in ("seed-high", "seed-low")})
    _peaks(monkeypatch, table)
    assert _claim(cid).check().verdict == verdict


@pytest.mark.parametrize("nd,freq_order,verdict", [(91.0, "lower", "yes"), (89.0, "lower", "partly"), (91.0, "higher", "partly"), (89.0, "higher", "no")])
def test_body_force_peaks_within_10_percent(monkeypatch, nd, freq_order, verdict) -> None:
    """III.C-5: relative difference |ni − nd|/max ≤ 10 % (100 vs 91: 9 %; vs 89: 11 %) and the integral
    motor's resonance lower."""
    fi = 5.0 if freq_order == "lower" else 20.0
    _peaks(monkeypatch, {("seed-high", "integral", "body_force"): 100.0, ("seed-high", "detached", "body_force"): nd},
           {("seed-high", "integral", "body_force"): fi, ("seed-high", "detached", "body_force"): 10.0})
    assert _claim("III.C-5").check().verdict == verdict


@pytest.mark.parametrize("nd,verdict", [(90.5, "yes"), (89.5, "no")])
def test_low_stiffness_body_force_within_10_percent(monkeypatch, nd, verdict) -> None:
    _peaks(monkeypatch, {("seed-low", "integral", "body_force"): 100.0, ("seed-low", "detached", "body_force"): nd})
    assert _claim("III.D-4").check().verdict == verdict


@pytest.mark.parametrize("drop,ad,hd,verdict", [(0.74, 95.0, 200.0, "yes"), (0.76, 95.0, 200.0, "partly"), (0.74, 89.0, 200.0, "partly"),
                                                (0.74, 95.0, 126.0, "partly"), (0.74, 95.0, 127.0, "yes")])
def test_low_stiffness_acceleration_falls_by_more_than_25_percent(monkeypatch, drop, ad, hd, verdict) -> None:
    """III.D-3: each Table III peak < 0.75 × its *own* Table II peak (detached 95 against 0.75·126 = 94.5
    and 0.75·127 = 95.25), and the two Table III peaks within 10 %."""
    table = {("seed-high", "integral", "body_accel"): 100.0 / drop * 1.0, ("seed-high", "detached", "body_accel"): hd,
             ("seed-low", "integral", "body_accel"): 100.0, ("seed-low", "detached", "body_accel"): ad}
    _peaks(monkeypatch, table)
    assert _claim("III.D-3").check().verdict == verdict


@pytest.mark.parametrize("hops,verdict", [((14.9, 14.9), "yes"), ((14.9, 15.1), "partly"), ((15.1, 15.1), "no"), ((15.0, 15.0), "no")])
def test_wheel_hop_below_15_hz(monkeypatch, hops, verdict) -> None:
    """V.D-3: 15 Hz above the wheel-hop frequency (the highest mode) of both structures, per stiffness set;
    a hop at exactly 15 Hz (an exact input here, not a computed float) is not below 15 Hz."""
    low, high = hops
    monkeypatch.setattr(claims, "preset", lambda car, motor: car)
    monkeypatch.setattr(claims, "modes", lambda car: (np.array([1.2, low if car == "seed-low" else high]), np.array([0.3, 0.3])))
    assert _claim("V.D-3").check().verdict == verdict


# ----- two more found by the planted-bug round ---------------------------------------------------------
def test_motor_end_stops_take_their_own_rate_and_the_suspension_stops_theirs() -> None:
    """NonSmooth: stop stiffness = stop_rate·k2 (bump/rebound) and rattle_stop_rate·k3 (motor end-stops);
    with different rates the elements' gains are 10·16000 and 30·32000 N/m (seed-low: k2 16 kN/m, k3 32 kN/m)."""
    from mounttune.models.nonsmooth import NonSmooth, quarter_elements
    from mounttune.models.quarter import preset

    els = quarter_elements(preset("seed-low", "suspended"), NonSmooth(stop_rate=10.0, rattle_stop_rate=30.0))
    gains = {e.kind: float(np.asarray(e.gain)) for e in els if e.kind != "liftoff"}
    assert gains == {"bump_stop": 160000.0, "rebound_stop": 160000.0, "rattle_down": 960000.0, "rattle_up": 960000.0}


def test_optuna_last_batch_is_cut_to_the_trials_still_missing(tmp_path: Path) -> None:
    """25 trials in batches of 10: 10 + 10 + 5, exactly 25 (not 30)."""
    from mounttune.design.problem import QuarterCarProblem
    from mounttune.design.study import load_study
    from mounttune.optimizers import optimize

    p = QuarterCarProblem(load_study(ROOT / "studies" / "default.toml"))
    front = optimize(p, "optuna", {"trials": 25, "sampler": "nsga2", "population": 10, "batch": 10}, seed=3, results_dir=tmp_path, study_name="c")
    assert len(front.candidates) == 25
