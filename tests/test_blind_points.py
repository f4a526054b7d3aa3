"""Blind spots of issue 24 (2/3): which operating point a constraint uses (semi-active and limit
fronts), and the selection bias of the semi-active front.

Hand-written expectations, each with its source:

* ISO 8608 classes step ×4 in Gd(n0) (A 16e-6, B 64e-6, C 256e-6 m³; ISO 8608:2016 Table 1) and
  the white road-velocity PSD is S_u = (2π n0)²·Gd(n0)·v, so at one speed the level ratio of
  C to B is 4 and of A to B 1/4: with points B, C, A the worst is the *second* (ratio 4), neither
  the first (1) nor the weighted mean ((1 + 4 + 1/4)/3 = 1.75);
* a linear car's variances are proportional to S_u (exact: the H2 norm of a white input);
* the estimate's arithmetic of design/semiactive.py's docstring (weighted mean squares Σ wᵢ msᵢ,
  errors √Σ wᵢ²σᵢ², the constraints at the worst point) on synthetic batch values chosen by hand.
"""

from __future__ import annotations

import tomllib
import types
from pathlib import Path

import numpy as np
import pytest

from mounttune.design import semiactive as sa
from mounttune.design.study import parse_study
from mounttune.metrics.exact import exact_variance
from mounttune.models.quarter import G

ROOT = Path(__file__).resolve().parents[1]
POINTS_BCA = [{"class": "B", "speed": 20.0, "weight": 1.0}, {"class": "C", "speed": 20.0, "weight": 1.0}, {"class": "A", "speed": 20.0, "weight": 1.0}]


def _study(points=POINTS_BCA, **changes):
    data = tomllib.loads((ROOT / "studies" / "default.toml").read_text())
    data["road"] = {"points": points}
    data.update(changes)
    return parse_study(data)


# ----- the semi-active front's combination over operating points -------------------------------------
def _estimate(ms: np.ndarray, half_spread: np.ndarray) -> sa.Estimate:
    """An Estimate of D designs, p outputs, 2 seeds × 2 batches whose batch values are ms ± half_spread
    (alternating), exact part 0: mean square ms, batch-means error half_spread·√(4/3)/√4 = half_spread/√3."""
    sign = np.array([[1.0, -1.0], [1.0, -1.0]])  # (S, B)
    diff = ms[:, None, None, :] + sign[None, :, :, None] * half_spread[:, None, None, :]
    return sa.Estimate(diff, np.zeros_like(ms), diff, np.zeros(ms.shape[0]))


def test_semi_active_constraints_take_the_worst_point_and_objectives_the_weighted_mean() -> None:
    study = _study()  # weights 1, 1, 1 → 1/3 each
    # 2 designs × 2 outputs; the worst point differs by design and output and is never the first
    ms = [np.array([[1.0, 5.0], [2.0, 1.0]]), np.array([[3.0, 2.0], [1.0, 4.0]]), np.array([[2.0, 9.0], [0.5, 3.0]])]
    spread = [np.full((2, 2), 0.3), np.full((2, 2), 0.6), np.full((2, 2), 1.2)]
    ms_w, se_w, worst, worst_se = sa._combine(study, [_estimate(m, s) for m, s in zip(ms, spread)], slice(None))
    np.testing.assert_allclose(ms_w, [[2.0, 16.0 / 3.0], [3.5 / 3.0, 8.0 / 3.0]], rtol=1e-12)  # Σ msᵢ/3 by hand
    se = np.sqrt((0.3**2 + 0.6**2 + 1.2**2) / 9.0) / np.sqrt(3.0)  # √Σ (σᵢ/3)², σᵢ = spreadᵢ/√3
    np.testing.assert_allclose(se_w, np.full((2, 2), se), rtol=1e-12)
    # worst: design 0 → point 2 (3.0) and point 3 (9.0); design 1 → point 1 (2.0) and point 2 (4.0)
    np.testing.assert_allclose(worst, [[3.0, 9.0], [2.0, 4.0]], rtol=1e-12)
    np.testing.assert_allclose(worst_se, [[0.6, 1.2], [0.3, 0.6]] / np.sqrt(3.0), rtol=1e-12)


class _Passive(types.SimpleNamespace):
    pass


def test_semi_active_passive_points_mount_force_is_that_of_the_worst_point() -> None:
    """The exact passive designs added to the semi-active front report their RMS mount force at the
    worst operating point: with B, C, A that is C's (ratio 4 to the first point: twice B's RMS)."""
    study = _study()
    X = np.array([[3.2e4, 1000.0], [6.0e4, 400.0]])
    passive = _Passive(X=X, F=np.ones((2, 2)), C=np.zeros((2, len(study.constraints))), empty=False)
    got = sa._passive_points(study, passive, ["k3", "c3"], 10.0, 1e4)
    assert got is not None
    force = got[3]
    car = study.car.with_(k3=X[:, 0], c3=X[:, 1])
    at_c = np.sqrt(exact_variance(car, study.road[1].spectrum(), ["mount_force"])["mount_force"])
    at_b = np.sqrt(exact_variance(car, study.road[0].spectrum(), ["mount_force"])["mount_force"])
    np.testing.assert_allclose(force, at_c, rtol=1e-10)
    np.testing.assert_allclose(force, 2.0 * at_b, rtol=1e-10)  # ISO class step, by hand


# ----- selection bias: chosen on some seeds, reported on others ------------------------------------------
def test_semi_active_front_is_reported_on_other_seeds_than_it_was_chosen_on(monkeypatch: pytest.MonkeyPatch) -> None:
    """Four designs (one k3 × c_sky, c_gnd ∈ {1000, 2000}) whose true mean squares lie on a front, and
    two seed sets: on the first half of the seeds design 0 is lucky (mean squares × 0.1, dominating
    every other design), on the second half design 3 is. Whichever half selects, the design kept
    must be reported with its true value (the other half carries no luck for it); reporting on the
    selecting seeds, or on all, reports the lucky value (biased low)."""
    study = _study(points=[{"class": "C", "speed": 20.0, "weight": 1.0}])
    settings = sa.SemiActiveSettings(k3_points=1, gain_points=2, seeds=2, c_min=100.0, c_max=2000.0)
    true = {(1000.0, 1000.0): (1.0, 4.0), (1000.0, 2000.0): (2.0, 3.0), (2000.0, 1000.0): (3.0, 2.0), (2000.0, 2000.0): (4.0, 1.0)}
    lucky_first, lucky_second = (1000.0, 1000.0), (2000.0, 2000.0)
    base = study.seed * 1000  # the documented seeds: study.seed·1000 + i

    def fake_evaluate(study_, X, seeds, s, dt, outs):
        D, S, B = len(X), len(seeds), 2
        ests = []
        for _ in study_.road:
            diff = np.zeros((D, S, B, len(outs)))
            for d, (_, cs, cg) in enumerate(X):
                for k, seed in enumerate(seeds):
                    for j, o in enumerate(outs):
                        v = true[(float(cs), float(cg))][["contact_force", "body_accel"].index(o)] if o in ("contact_force", "body_accel") else 1e-8
                        first_half = seed < base + settings.seeds
                        luck = (first_half and (cs, cg) == lucky_first) or (not first_half and (cs, cg) == lucky_second)
                        diff[d, k, :, j] = v * (0.1 if luck else 1.0)
            ests.append(sa.Estimate(diff, np.zeros((D, len(outs))), diff, np.full(D, 1500.0)))
        return ests

    monkeypatch.setattr(sa, "_evaluate", fake_evaluate)
    passive = _Passive(X=np.array([[4.0e4, 3000.0]]), F=np.ones((1, 2)), C=np.zeros((1, len(study.constraints))), empty=False)
    front = sa.semi_active_front(study, passive, settings)  # passive c3 = 3000 > c_max: no passive points join
    assert len(front.F) == 1
    key = (float(front.X[0, 1]), float(front.X[0, 2]))
    assert key in (lucky_first, lucky_second)
    np.testing.assert_allclose(front.F[0], np.sqrt(true[key]), rtol=1e-12)


# ----- the limit front's constraints at the worst point -------------------------------------------------
def test_limit_front_bounds_the_variances_at_the_worst_point() -> None:
    """The LQ limit bounds every variance at the first point's level so that the constraint holds at
    the worst point: bound = (max/σ)²/worst with worst = 4 (C against the first point B, by hand)."""
    from mounttune.design.limits import limit_front

    study = _study()
    lim = limit_front(study, budget=300.0, weights=3)
    assert lim.worst == pytest.approx(4.0, rel=1e-12)
    assert lim.wmean == pytest.approx((1.0 + 4.0 + 0.25) / 3.0, rel=1e-12)
    assert lim.bounds["motor_rattle"] == pytest.approx((0.015 / 3.0) ** 2 / 4.0, rel=1e-12)
    assert lim.bounds["suspension_travel"] == pytest.approx((0.08 / 3.0) ** 2 / 4.0, rel=1e-12)
    static_load = (330.0 + 30.0 + 20.0) * G  # seed-low: body 330, wheel 30, motor 20 kg per corner
    assert lim.bounds["contact_force"] == pytest.approx((0.3333 * static_load) ** 2 / 4.0, rel=1e-12)
    assert lim.bounds["actuator_force_mount"] == pytest.approx(300.0**2 / 4.0, rel=1e-12)
    # and each point's reported RMS is sqrt(wmean · variance at the first point's level)
    for r, f in zip(lim.points, lim.F):
        np.testing.assert_allclose(f, [np.sqrt(1.75 * r.variances[o]) for o in study.objectives], rtol=1e-12)


def test_semi_active_constraint_errors_are_the_rms_errors_of_the_worst_point() -> None:
    """σ_rms = σ_ms/(2·rms) (first-order propagation through the square root, the module docstring):
    a worst-point mean square 4e-6 m² (RMS 2 mm) with error 4e-7 m² gives an RMS error 0.1 mm, times
    sigma = 3 for the 3σ travel constraint: value 6 mm, error 0.3 mm."""
    study = _study(points=[{"class": "C", "speed": 20.0, "weight": 1.0}])
    outs = ["body_accel", "contact_force", "motor_rattle", "mount_force", "suspension_travel"]
    worst = np.array([[1.0, 1.0e4, 1.0e-6, 1.0e4, 4.0e-6]])
    worst_se = np.array([[0.1, 1.0e3, 1.0e-7, 1.0e3, 4.0e-7]])
    vals, errs, ok = sa._constraints(study, np.array([[4.0e4, 1000.0, 1000.0]]), worst, worst_se, outs)
    assert vals["suspension_travel"][0] == pytest.approx(3.0 * 2.0e-3, rel=1e-12)
    assert errs["suspension_travel"][0] == pytest.approx(3.0 * 1.0e-4, rel=1e-12)
    assert errs["rattle_space"][0] == pytest.approx(3.0 * 1.0e-7 / (2.0 * 1.0e-3), rel=1e-12)
    static_load = (330.0 + 30.0 + 20.0) * G
    assert vals["road_holding"][0] == pytest.approx(100.0 / static_load, rel=1e-12)
    assert errs["road_holding"][0] == pytest.approx(1.0e3 / (2.0 * 100.0) / static_load, rel=1e-12)
    assert vals["mount_sag"][0] == pytest.approx(20.0 * G / 4.0e4, rel=1e-12) and errs["mount_sag"][0] == 0.0
    assert bool(ok[0])
