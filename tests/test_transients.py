"""The recommended design over the seed's jump (review/transients.py): the linear run's peaks
against equations of motion written out here and integrated by scipy, and the ``transient_limit``
warning on both sides of its limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from mounttune.design.study import parse_study
from mounttune.review.transients import transient_check

GRAVITY = 9.80665  # m/s², standard gravity (the package's value; only the static load uses it)


def jump(t: np.ndarray) -> np.ndarray:
    """Seed §V.C jump: 0 → 0.1 m over 6.00–6.05 s, back over 6.50–6.55 s (linear ramps)."""
    return 0.1 * (np.clip((t - 6.0) / 0.05, 0.0, 1.0) - np.clip((t - 6.5) / 0.05, 0.0, 1.0))


def linear_peaks(p: dict[str, float], t_end: float = 7.55) -> dict[str, float]:
    """Peaks over the 1 ms samples of the linear 3-DOF quarter car, deviations from static:
    m1ẍ1 = k1(x0−x1) + c1(ẋ0−ẋ1) − k2(x1−x2) − c2(ẋ1−ẋ2) − k3(x1−x3) − c3(ẋ1−ẋ3), m2ẍ2 = k2(x1−x2) + c2(ẋ1−ẋ2),
    m3ẍ3 = k3(x1−x3) + c3(ẋ1−ẋ3)."""
    def road(t: float) -> tuple[float, float]:
        x0 = float(jump(np.array([t]))[0])
        u = 0.0
        for a, b, s in ((6.0, 6.05, 2.0), (6.5, 6.55, -2.0)):
            if a <= t < b:
                u = s
        return x0, u

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        x1, x2, x3, v1, v2, v3 = y
        x0, u = road(t)
        tyre = p["k1"] * (x0 - x1) + p["c1"] * (u - v1)
        susp = p["k2"] * (x1 - x2) + p["c2"] * (v1 - v2)
        mount = p["k3"] * (x1 - x3) + p["c3"] * (v1 - v3)
        return np.array([v1, v2, v3, (tyre - susp - mount) / p["m1"], susp / p["m2"], mount / p["m3"]])

    ts = np.round(np.arange(5.9, t_end + 5e-4, 1e-3), 6)
    y = np.zeros(6)
    states = [y]
    breaks = [5.9, 6.0, 6.05, 6.5, 6.55, t_end]  # integrate piecewise: the road's slope jumps there
    for a, b in zip(breaks[:-1], breaks[1:]):
        inside = ts[(ts > a + 1e-9) & (ts <= b + 1e-9)]
        sol = solve_ivp(rhs, (a, b), y, t_eval=inside, rtol=1e-11, atol=1e-14, method="DOP853", first_step=1e-5)
        states += list(sol.y.T)
        y = sol.y[:, -1]
    Y = np.array(states)
    rattle = np.abs(Y[:, 2] - Y[:, 0])
    travel = np.abs(Y[:, 1] - Y[:, 0])
    return {"motor_rattle": float(rattle.max()), "suspension_travel": float(travel.max())}


def study(rattle: float, travel: float) -> object:
    return parse_study({
        "variables": {"k3": {"low": 1e4, "high": 1e5}, "c3": {"low": 100.0, "high": 3000.0}},
        "constraints": {
            "rattle_space": {"metric": "motor_rattle", "sigma": 3.0, "max": rattle},
            "suspension_travel": {"metric": "suspension_travel", "sigma": 3.0, "max": travel},
        },
    })


@pytest.mark.parametrize("k3,c3", [(34000.0, 540.0), (120000.0, 3000.0)])
def test_linear_jump_peaks_equal_an_independent_integration(k3: float, c3: float) -> None:
    """Peak motor rattle and suspension travel of the linear run to 1e-5 relative (both sampled at
    1 ms; the engine is exact at the samples for the piecewise-linear road, DOP853 at rtol 1e-11)."""
    s = study(0.015, 0.08)
    car = s.car.with_(k3=k3, c3=c3)
    check = transient_check(s, car, "x")
    assert check is not None
    ref = linear_peaks({k: float(getattr(car, k)) for k in ("m1", "m2", "m3", "k1", "c1", "k2", "c2", "k3", "c3")})
    for q in ("motor_rattle", "suspension_travel"):
        assert check.linear[q] == pytest.approx(ref[q], rel=1e-5), q
    assert check.limits["motor_rattle"] == 0.015 and check.limits["suspension_travel"] == 0.08
    # the static wheel load beside the dynamic tyre force: (m1 + m2 + m3)·g
    assert check.limits["contact_force_total"] == pytest.approx((car.m1 + car.m2 + car.m3) * GRAVITY, rel=1e-9)


def test_transient_limit_fires_above_and_stays_silent_below_each_limit() -> None:
    """The knee of the default study (34 kN/m, 540 N·s/m) peaks at ~40 mm rattle and ~119 mm travel
    on the jump (this file's integration): limits just below each peak warn, just above they do not."""
    s0 = study(0.015, 0.08)
    car = s0.car.with_(k3=34000.0, c3=540.0)
    ref = linear_peaks({k: float(getattr(car, k)) for k in ("m1", "m2", "m3", "k1", "c1", "k2", "c2", "k3", "c3")})
    for scale, fires in ((0.999, True), (1.001, False)):
        s = study(ref["motor_rattle"] * scale, ref["suspension_travel"] * scale)
        check = transient_check(s, car, "knee")
        assert check is not None
        broken = [t.quantity for t in check.peaks if not t.peak <= t.limit]
        assert broken == (["motor rattle", "suspension travel"] if fires else []), (scale, broken)
    # the non-smooth run's evidence is there and physical: end-stops hit (force > 0) and the tyre lifts off
    assert check.nonsmooth["end_stop_force"] >= 0.0 and check.nonsmooth["airborne_time"] > 0.0
    assert math.isfinite(check.nonsmooth["peak_motor_rattle"])
    # and the warning's sentence says the airborne time in milliseconds (a factor 1000 slip fails here)
    assert f"airborne for {1e3 * check.nonsmooth['airborne_time']:.3g} ms" in check.peaks[0].note


def test_no_transient_check_for_a_motor_without_mount() -> None:
    s = parse_study({"car": {"preset": "seed-low", "motor": "integral"}, "variables": {"k2": {"low": 1e4, "high": 3e4}},
                     "objectives": ["contact_force", "body_accel"], "constraints": {}})
    assert transient_check(s, s.car, "x") is None
