"""The semi-active mount (clipped hybrid skyhook/groundhook damper): force law, simulation, front.

The law and the equations of motion of the references are in tests/references.py (numpy/scipy only).

References, each independent of the code under test:
* the law: a direct transcription of the clipped law with a division (the code uses a median);
* the passive case (c_min = c_max = c): the exact H2 variance (Åström's recursion, not a
  simulation) plus the road content above the simulated band, from the ISO spectrum by hand;
* one design against scipy.integrate.solve_ivp on the test's own 3-DOF equations of motion;
* the stated statistical error against the spread over independent road seeds;
* the CLI's semi-active front against the active limit front printed by the same run.
"""

from __future__ import annotations

import numpy as np
import pytest
from references import clipped_mount_force, integrate_semi_active

from mounttune.design.semiactive import SemiActiveSettings, companion_damping, estimate
from mounttune.errors import InputError
from mounttune.metrics.exact import exact_variance
from mounttune.models.quarter import preset
from mounttune.road.profiles import RandomRoad
from mounttune.road.spectrum import RoadSpectrum
from mounttune.simulate.semiactive import (
    SemiActiveLaw,
    mount_force,
    simulate_semi_active,
)

CAR = preset("seed-low", "suspended")
OUTS = ["body_accel", "contact_force", "motor_rattle", "suspension_travel"]
SPEED = 20.0
GD_C = 256e-6  # ISO 8608 class C geometric mean Gd(n0), m³ (ISO 8608:2016 Table 1)


def test_clipped_force_is_dissipative_bounded_and_the_literature_law() -> None:
    rng = np.random.default_rng(3)
    vh, vm = rng.normal(size=4000), rng.normal(size=4000)
    vh[:50] = vm[:50]  # v = 0 exactly
    cs, cg, cmin, cmax = 800.0, 1500.0, 100.0, 2000.0
    f = mount_force(vh, vm, cs, cg, cmin, cmax)
    v = vh - vm
    power = f * v
    assert np.all(power >= cmin * v**2 * (1 - 1e-12) - 1e-300)
    assert np.all(power <= cmax * v**2 * (1 + 1e-12))
    assert np.all(f[:50] == 0.0)
    np.testing.assert_allclose(f, clipped_mount_force(vh, vm, cs, cg, cmin, cmax), rtol=1e-12, atol=1e-12)
    # both branches occur (clipped high, clipped low / non-dissipative, inside the bounds)
    c = np.divide(f, v, out=np.full_like(v, np.nan), where=v != 0)
    assert np.any(np.isclose(c, cmax)) and np.any(np.isclose(c, cmin)) and np.any((c > cmin * 1.01) & (c < cmax * 0.99))


def test_bad_bounds_name_the_field() -> None:
    with pytest.raises(InputError, match=r"c_max must be at least c_min"):
        SemiActiveLaw(1.0, 1.0, 500.0, 100.0)
    with pytest.raises(InputError, match=r"c_min must be a finite number >= 0"):
        SemiActiveLaw(1.0, 1.0, -5.0, 100.0)


def _roads(seeds, t, nhi):
    return np.stack([RandomRoad.iso("C", seed=s, band=(0.011, nhi)).wheel_inputs(t, SPEED, 1.0)[0] for s in seeds])


def test_passive_limit_equals_exact_h2_within_the_stated_error() -> None:
    """c_min = c_max = c: the plain simulated mean squares against the exact H2 variances.

    The simulated road stops at n_hi = 1/(10·dt·v) cycles/m; above it the wheel does not follow
    the road (100 Hz ≫ wheel hop), so the tyre force lacks k1²·∫_{n_hi}^∞ Gd(n) dn =
    k1²·Gd(n0)·n0²/n_hi (w = 2), added here. Tolerance: 3 stated standard errors plus the force-hold
    discretisation error (first order in dt, < 1 % of a mean square at dt = 1 ms, measured by the
    front's dt-halving check).
    """
    dt = 1e-3
    t = np.arange(32001) * dt
    nhi = 0.1 / dt / SPEED
    roads = _roads(range(100, 108), t, nhi)
    c = 1000.0
    run = simulate_semi_active(CAR, np.array([32000.0]), SemiActiveLaw.passive(c), OUTS, t, roads, t_from=2.0, batch_s=3.0)
    ex = exact_variance(CAR.with_(k3=32000.0, c3=c), RoadSpectrum.iso("C", SPEED), OUTS)
    tail = {"contact_force": float(CAR.k1) ** 2 * GD_C * 0.1**2 / nhi}
    ms, se = run.mean_square[0], run.standard_error()[0]
    for j, o in enumerate(OUTS):
        ref = float(ex[o])
        sim = ms[j] + tail.get(o, 0.0)
        assert abs(sim - ref) <= 3.0 * se[j] + 0.01 * ref, (o, sim, ref, se[j])
        assert se[j] < 0.05 * ref  # the check has teeth: a 5 % error would fail it


def test_stated_error_matches_the_spread_over_seeds() -> None:
    """Per seed (4 batches each), the stated standard error against the spread of 8 seeds' estimates.

    For 8 independent estimates the sample std / true σ lies in [0.38, 1.70] with 99 % probability
    (χ² with 7 degrees of freedom); the batch-means σ is itself estimated, so [0.35, 2.0] is required.
    Checked for the plain and the control-variate estimate of a clipped design.
    """
    dt = 1e-3
    t = np.arange(14001) * dt
    roads = _roads(range(200, 208), t, 0.1 / dt / SPEED)
    law = SemiActiveLaw(np.array([500.0]), np.array([1500.0]), 10.0, 1e4)
    est = estimate(CAR, np.array([30000.0]), law, OUTS, RoadSpectrum.iso("C", SPEED), t, roads, SemiActiveSettings(t_from=2.0, batch_s=3.0))
    for data, offset in ((est.plain, 0.0), (est.diff, est.exact)):
        per_seed = np.mean(data[0], axis=1) + offset  # (S, p)
        stated = np.std(data[0], axis=1, ddof=1) / np.sqrt(data.shape[2])  # (S, p)
        ratio = np.std(per_seed, axis=0, ddof=1) / np.sqrt(np.mean(stated**2, axis=0))
        assert np.all((ratio > 0.35) & (ratio < 2.0)), ratio
    # the control variate is the point: a smaller error than the plain estimate in the two
    # objectives of the default study (for this clipped design about ×0.6 and ×0.2)
    plain_se = np.std(est.plain[0].reshape(-1, len(OUTS)), axis=0, ddof=1) / np.sqrt(32)
    assert np.all(est.standard_error()[0][:2] < 0.7 * plain_se[:2])
    # and it estimates the same thing: the plain mean square plus the road content above the
    # band (k1²·Gd(n0)·n0²/n_hi in the tyre force, see the passive test), within 3σ + 1 %
    nhi = 0.1 / dt / SPEED
    plain = np.mean(est.plain[0], axis=(0, 1)) + np.array([0.0, float(CAR.k1) ** 2 * GD_C * 0.1**2 / nhi, 0.0, 0.0])
    cv = est.mean_square()[0]
    assert np.all(np.abs(cv - plain) <= 3 * np.hypot(plain_se, est.standard_error()[0]) + 0.01 * plain), (cv, plain)


def test_one_design_alone_equals_the_same_design_in_a_batch_bit_for_bit() -> None:
    dt = 1e-3
    t = np.arange(5001) * dt
    roads = _roads([7, 8], t, 5.0)
    k3 = np.array([2e4, 3e4, 3e4, 5e4, 3e4])
    law = SemiActiveLaw(np.array([100.0, 500.0, 900.0, 300.0, 2000.0]), np.array([800.0, 1500.0, 50.0, 300.0, 10.0]), 10.0, np.array([1e4, 1e4, 1e4, 1e4, 3e3]))
    batch = simulate_semi_active(CAR, k3, law, OUTS, t, roads, t_from=1.0, batch_s=1.0)
    for i in (1, 4):
        one = SemiActiveLaw(law.c_sky[i : i + 1], law.c_gnd[i : i + 1], 10.0, np.asarray(law.c_max)[i : i + 1])
        alone = simulate_semi_active(CAR, k3[i : i + 1], one, OUTS, t, roads, t_from=1.0, batch_s=1.0)
        assert np.array_equal(alone.ms_batches[0], batch.ms_batches[i])
        assert np.array_equal(alone.c_eq, batch.c_eq[i : i + 1])


def test_one_design_against_solve_ivp_on_a_deterministic_road() -> None:
    """The test's own equations of motion (seed notation) with the clipped force, by RK45.

    m1ẍ1 = −k1(x1−x0) − c1(ẋ1−ẋ0) − k2(x1−x2) − c2(ẋ1−ẋ2) − k3(x1−x3) − f
    m2ẍ2 = k2(x1−x2) + c2(ẋ1−ẋ2)
    m3ẍ3 = k3(x1−x3) + f,   f = the clipped law of (ẋ1, ẋ3)
    Batches of 2 ms (20 samples), so that a lag of one sample shows; tolerance 0.5 % of each
    batch mean square plus 0.1 % of the largest: the simulation holds the force over dt = 0.1 ms
    (first order) and interpolates the road linearly between samples.
    """
    p = {k: float(v) for k, v in CAR.params().items()}
    k3, cs, cg, cmin, cmax = 30000.0, 600.0, 1800.0, 50.0, 2500.0

    def x0(t):
        return 0.02 * np.sin(2 * np.pi * 1.3 * t) + 0.006 * np.sin(2 * np.pi * 9.0 * t + 0.4) + 0.002 * np.sin(2 * np.pi * 15.0 * t)

    def v0(t):
        return 0.02 * 2 * np.pi * 1.3 * np.cos(2 * np.pi * 1.3 * t) + 0.006 * 2 * np.pi * 9.0 * np.cos(2 * np.pi * 9.0 * t + 0.4) + 0.002 * 2 * np.pi * 15.0 * np.cos(2 * np.pi * 15.0 * t)

    dt = 1e-4
    t = np.arange(20001) * dt
    ref = integrate_semi_active(p, k3, (cs, cg, cmin, cmax), x0, v0, t, max_step=2e-4)
    law = SemiActiveLaw(np.array([cs]), np.array([cg]), cmin, cmax)
    run = simulate_semi_active(CAR, np.array([k3]), law, OUTS, t, x0(t)[None], t_from=0.0, batch_s=0.002)
    for j, o in enumerate(OUTS):
        want = np.mean(ref[o][:20000].reshape(1000, 20) ** 2, axis=1)
        np.testing.assert_allclose(run.ms_batches[0, 0, :, j], want, rtol=5e-3, atol=1e-3 * want.max(), err_msg=o)


def test_companion_of_a_passive_design_is_the_design() -> None:
    law = SemiActiveLaw(np.array([700.0, 200.0]), np.array([700.0, 4000.0]), 10.0, 1000.0)
    np.testing.assert_array_equal(companion_damping(law), [700.0, 1000.0])


def test_limits_json_semi_active_front_lies_on_or_above_the_active_limit(cli) -> None:
    """`mounttune limits --json`: the semi-active front with errors, and each point (lowered by 3σ)
    dominates no point of the active limit's chords (reachable designs: a point that dominated one
    would be below the limit)."""
    from conftest import ROOT

    res = cli("limits", str(ROOT / "studies" / "default.toml"), "--json", timeout=300)
    assert res.returncode == 0, res.stderr
    data = res.json()
    semi = data["semi_active"]
    objs = data["objectives"]
    assert semi is not None and semi["front"] and "simulation" in semi["method"]
    assert set(semi["dt_halved_max_relative_change"]) == set(objs)
    F = np.array([[r[o] for o in objs] for r in semi["front"]])
    E = np.array([[r[o + "_error"] for o in objs] for r in semi["front"]])
    assert np.all(E >= 0) and np.all(E < 0.01 * F)
    A = np.array([[r[o] for o in objs] for r in data["active"]["front"]])
    A = A[np.argsort(A[:, 0])]
    u = np.linspace(0, 1, 50)[:, None]
    chords = np.concatenate([np.sqrt(A[i] ** 2 * (1 - u) + A[i + 1] ** 2 * u) for i in range(len(A) - 1)])
    low = F - 3 * E
    dominated = np.all(low[:, None, :] < chords[None, :, :], axis=2).any(axis=1)
    assert not dominated.any(), F[dominated]
    assert semi["points_below_active_limit_at_3sigma"] == 0
    # the semi-active front reaches beyond the passive one in at least one objective
    P = np.array([[r[o] for o in objs] for r in data["passive"]["front"]])
    assert (F.min(axis=0) < P.min(axis=0)).any()
    # the law contains every passive mount (c_sky = c_gnd), so its front weakly dominates the passive
    # one: no reported point is beaten by a passive design (found at review: 4 of 8 were), and the
    # passive points it keeps are exact (error 0, c_sky = c_gnd)
    beaten = np.array([np.any(np.all(P <= f, axis=1) & np.any(P < f, axis=1)) for f in F])
    assert not beaten.any(), F[beaten]
    exact = E[:, 0] == 0
    assert exact.any() and (~exact).any()
    assert all(r["c_sky"] == r["c_gnd"] for r, e in zip(semi["front"], exact) if e)
    # hypervolume and fraction recomputed by hand: the 2-D staircase against the reference point
    ref = np.array([data["reference_point"][o] for o in objs])
    S = F[np.argsort(F[:, 0])]
    hv = sum((ref[0] - S[i, 0]) * ((ref[1] if i == 0 else S[i - 1, 1]) - S[i, 1]) for i in range(len(S)))
    assert semi["hypervolume"] == pytest.approx(hv, rel=1e-12)
    assert semi["hypervolume_fraction_of_active"] == pytest.approx(hv / data["active"]["hypervolume"], rel=1e-12)
    assert semi["hypervolume"] >= data["passive"]["hypervolume"]


@pytest.mark.parametrize(
    "args, words",
    [
        (["--c-min", "-1"], "--c-min must be a finite number >= 0 N·s/m, got -1.0"),
        (["--c-min", "500", "--c-max", "100"], "--c-max must be at least --c-min = 500 N·s/m, got 100.0"),
    ],
)
def test_limits_bad_damping_bounds_are_one_line(cli, args, words) -> None:
    from conftest import ROOT

    res = cli("limits", str(ROOT / "studies" / "default.toml"), *args)
    assert res.returncode == 2
    assert res.stdout == "" and "Traceback" not in res.stderr
    assert words in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_a_bad_design_in_a_batch_is_nan_for_that_design_only() -> None:
    """A NaN stiffness and an unstable (negative) one: NaN mean squares for those two only."""
    t = np.arange(3001) * 1e-3
    roads = _roads([5], t, 5.0)
    k3 = np.array([3e4, np.nan, -3e5, 3e4])
    law = SemiActiveLaw(np.array([500.0, 500.0, 500.0, 800.0]), np.array([900.0, 900.0, 900.0, 200.0]), 10.0, 1e4)
    run = simulate_semi_active(CAR, k3, law, OUTS, t, roads, t_from=1.0, batch_s=1.0)
    ok = np.all(np.isfinite(run.ms_batches), axis=(1, 2, 3))
    assert ok.tolist() == [True, False, False, True]
    good = simulate_semi_active(CAR, k3[[0, 3]], SemiActiveLaw(law.c_sky[[0, 3]], law.c_gnd[[0, 3]], 10.0, 1e4), OUTS, t, roads, t_from=1.0, batch_s=1.0)
    assert np.array_equal(good.ms_batches, run.ms_batches[[0, 3]])
