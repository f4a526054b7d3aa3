"""Transient events as batched metrics (mounttune.simulate.events) against an independent reference.

The reference (top of this file) uses numpy and scipy only, nothing of mounttune's matrices, road
profiles or networks:

* the quarter car's equations of motion written out in absolute heights from the static position,
  gravity and the static preloads explicit (tyre W = (m1 + m2 + m3)·g, suspension m2·g, mount m3·g);
  the tyre pushes ``max(0, W + k1(x0 − x1) + c1(ẋ0 − ẋ1))``, the bump/rebound stops add
  ``ks·(|x1 − x2| − clearance)`` beyond their clearance, the motor's end-stops add
  ``kr·(|x3 − x1| − rattle_space)`` beyond the rattle space (ks = stop_rate·k2, kr = rattle_stop_rate·k3);
* the road from the documented formulas of the jump (linear ramps between four knots) and of the
  pothole (−depth/2·(1 − cos(2π(s − start)/length))), written here, evaluated at the sample times
  and held linearly between them (the road an Event simulates, by its docstring);
* ``scipy.integrate.solve_ivp`` (LSODA, rtol 1e-10, atol 1e-13, the constant Jacobian of each mode
  from differences of the right-hand side) restarted at every change of road slope, with one terminal
  event per one-sided element (lift-off, bump, rebound, rattle down, rattle up) that flips its mode
  and restarts the integration;
* the quantities from the dense solution at the same sample times (peaks) and from the located
  lift-off and landing times (airborne time).

Tolerances: peaks 1e-6 relative, airborne time 1e-6 s. The engine is exact at the samples and
places switches within its event tolerance (≤ 1e-8 s, Event's default); the reference's own error
is far below. Observed (printed by ``-s``): peaks within 1e-8 relative, airborne time within
2.3e-9 s; with ``METHOD = "Radau"`` (5× slower) peaks within 6e-11, the same airborne time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import pairwise
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from mounttune.errors import InputError
from mounttune.models.mounts import GeneralisedMaxwell
from mounttune.models.nonsmooth import NonSmooth
from mounttune.models.quarter import preset
from mounttune.road.profiles import Jump, Pothole, Sine, parse_road
from mounttune.simulate.events import (
    DECAY_S,
    EVENT_DESCRIPTIONS,
    EVENT_QUANTITIES,
    MOTOR_QUANTITIES,
    Event,
    event_metrics,
)

Array = NDArray[Any]  # float arrays, and the boolean modes
GRAVITY = 9.80665  # m/s², standard gravity, written here rather than imported
METHOD = "LSODA"  # or "Radau": both agree with the engine to the same digits (LSODA is ~5x faster here)
NAMES = ("liftoff", "bump", "rebound", "rattle_down", "rattle_up")


# ----- the independent reference -------------------------------------------------------------
@dataclass
class Corner:
    """The 3-DOF quarter car with its one-sided elements; y = [x1, x2, x3, ẋ1, ẋ2, ẋ3] (m, m/s)."""

    m1: float
    m2: float
    m3: float
    k1: float
    c1: float
    k2: float
    c2: float
    k3: float
    c3: float
    clearance: float = 0.08  # bump and rebound clearance (m)
    ks: float = 0.0  # stop stiffness (N/m)
    rattle: float = 0.015  # rattle space (m)
    kr: float = 0.0  # end-stop stiffness (N/m)

    @property
    def W(self) -> float:
        return (self.m1 + self.m2 + self.m3) * GRAVITY

    def tyre_push(self, y: Array, x0: float, u: float) -> float:
        """Force the linear tyre would push the wheel up with (N): preload + spring + damper."""
        return self.W + self.k1 * (x0 - y[0]) + self.c1 * (u - y[3])

    def switches(self, y: Array, x0: float, u: float) -> Array:
        """One function per element of NAMES, positive while the element acts."""
        x1, x2, x3 = y[0], y[1], y[2]
        return np.array([
            -self.tyre_push(y, x0, u),  # airborne while the tyre would pull
            (x1 - x2) - self.clearance,
            (x2 - x1) - self.clearance,
            (x1 - x3) - self.rattle,
            (x3 - x1) - self.rattle,
        ])

    def forces(self, y: Array, x0: float, u: float, mode: Array) -> tuple[float, float, float]:
        """(tyre on wheel, suspension on body, mount on motor), N, positive up, preloads included."""
        x1, x2, x3, v1, v2, v3 = y
        tyre = 0.0 if mode[0] else self.tyre_push(y, x0, u)
        susp = self.m2 * GRAVITY + self.k2 * (x1 - x2) + self.c2 * (v1 - v2)
        susp += self.ks * ((x1 - x2 - self.clearance) * mode[1] - (x2 - x1 - self.clearance) * mode[2])
        mount = self.m3 * GRAVITY + self.k3 * (x1 - x3) + self.c3 * (v1 - v3)
        mount += self.kr * ((x1 - x3 - self.rattle) * mode[3] - (x3 - x1 - self.rattle) * mode[4])
        return tyre, susp, mount

    def rhs(self, y: Array, x0: float, u: float, mode: Array) -> Array:
        tyre, susp, mount = self.forces(y, x0, u, mode)
        a1 = (tyre - susp - mount) / self.m1 - GRAVITY
        a2 = susp / self.m2 - GRAVITY
        a3 = mount / self.m3 - GRAVITY
        return np.array([y[3], y[4], y[5], a1, a2, a3])


def corner(car: Any, stop_rate: float = 10.0, rattle_stop_rate: float = 10.0, clearance: float = 0.08, rattle: float = 0.015) -> Corner:
    p = {k: float(getattr(car, k)) for k in ("m1", "m2", "m3", "k1", "c1", "k2", "c2", "k3", "c3")}
    return Corner(**p, clearance=clearance, ks=stop_rate * p["k2"], rattle=rattle, kr=rattle_stop_rate * p["k3"])


def jump_formula(t: Array, height: float = 0.1, t_up: float = 6.0, t_down: float = 6.5, ramp: float = 0.05) -> Array:
    """Seed §V.C jump as documented: 0 → height over [t_up, t_up + ramp], back over [t_down, t_down + ramp]."""
    up = np.clip((t - t_up) / ramp, 0.0, 1.0)
    down = np.clip((t - t_down) / ramp, 0.0, 1.0)
    return height * (up - down)


def pothole_formula(t: Array, speed: float, depth: float, length: float, start: float = 1.0) -> Array:
    """The documented (1 − cos) pothole under a wheel at s = speed·t (m)."""
    x = (speed * t - start) / length
    return np.where((x >= 0) & (x <= 1), -0.5 * depth * (1 - np.cos(2 * math.pi * x)), 0.0)


def integrate(model: Corner, ts: Array, x0: Array, rtol: float = 1e-10, atol: float = 1e-13) -> dict[str, Any]:
    """States at the samples, the mode at the samples and every switch, by solve_ivp with events.

    The road is ``x0`` at the samples ``ts``, linear in between; the integration restarts where its
    slope changes and at every switch (a terminal event per element, towards the other side).
    """
    slopes = np.diff(x0) / np.diff(ts)
    kinks = np.flatnonzero(slopes[1:] != slopes[:-1]) + 1
    bounds = np.concatenate([[0], kinks, [ts.size - 1]])
    y = np.zeros(6)
    mode = np.zeros(5, dtype=bool)
    out = np.full((ts.size, 6), np.nan)
    out[0] = y
    switches: list[tuple[float, str, bool]] = []
    for i0, i1 in pairwise(bounds):
        u = float(slopes[i0])
        t_cur, t_end = float(ts[i0]), float(ts[i1])

        def road(t: float, i0: int = i0, u: float = u) -> float:
            return float(x0[i0] + u * (t - ts[i0]))

        new = model.switches(y, road(t_cur), u) > 0  # a slope change can switch the tyre
        for i in np.flatnonzero(new != mode):
            switches.append((t_cur, NAMES[i], bool(new[i])))
        mode = new
        while True:
            m = mode.copy()
            events = []
            for j in range(5):
                def g(t: float, yy: Array, j: int = j, road: Any = road, u: float = u) -> float:
                    return float(model.switches(yy, road(t), u)[j])

                g.terminal = True  # type: ignore[attr-defined]
                g.direction = -1.0 if m[j] else 1.0  # type: ignore[attr-defined]
                events.append(g)
            # within a mode and a road segment the right-hand side is affine in y: its Jacobian is
            # constant, taken from differences of the right-hand side itself
            base = model.rhs(np.zeros(6), road(t_cur), u, m)
            jac = np.column_stack([model.rhs(e, road(t_cur), u, m) - base for e in np.eye(6)])
            sol = solve_ivp(lambda t, yy, m=m, u=u, road=road: model.rhs(yy, road(t), u, m), (t_cur, t_end), y,
                            method=METHOD, rtol=rtol, atol=atol, dense_output=True, events=events,
                            jac=lambda t, yy, jac=jac: jac)
            assert sol.success, sol.message
            t_stop = float(sol.t[-1])
            k = np.flatnonzero((ts > t_cur) & (ts <= t_stop + 1e-15) & (np.arange(ts.size) <= i1))
            if k.size:
                out[k] = sol.sol(ts[k]).T
            if sol.status != 1:
                y = sol.y[:, -1]
                break
            j = min((j for j in range(5) if sol.t_events[j].size), key=lambda j: sol.t_events[j][0])
            t_cur, y = float(sol.t_events[j][0]), sol.y_events[j][0]
            mode = mode.copy()
            mode[j] = not mode[j]
            switches.append((t_cur, NAMES[j], bool(mode[j])))
    u_at = np.concatenate([slopes, slopes[-1:]])  # right limits, the last sample its left limit
    return {"t": ts, "y": out, "x0": x0, "u": u_at, "switches": switches}


def reference_quantities(model: Corner, ref: dict[str, Any]) -> dict[str, Any]:
    """The five quantities from the reference run (definitions of mounttune.simulate.events)."""
    y, x0, u = ref["y"], ref["x0"], ref["u"]
    rattle = y[:, 2] - y[:, 0]
    dyn, acc = np.empty(len(y)), np.empty(len(y))
    for k in range(len(y)):
        mode = model.switches(y[k], x0[k], u[k]) > 0
        tyre, susp, _ = model.forces(y[k], x0[k], u[k], mode)
        dyn[k] = tyre - model.W
        acc[k] = susp / model.m2 - GRAVITY
    lift = [(t, on) for t, name, on in ref["switches"] if name == "liftoff"]
    airborne = sum(b[0] - a[0] for a, b in pairwise(lift) if a[1] and not b[1])
    if lift and lift[-1][1]:
        airborne += ref["t"][-1] - lift[-1][0]
    return {
        "peak_motor_rattle": float(np.max(np.abs(rattle))),
        "end_stop_force": float(np.max(model.kr * np.maximum(np.abs(rattle) - model.rattle, 0.0))),
        "airborne_time": float(airborne),
        "peak_contact_force": float(np.max(np.abs(dyn))),
        "peak_body_accel": float(np.max(np.abs(acc))),
        "_rattle": rattle, "_dyn": dyn, "_acc": acc,  # the sampled traces, for the mutants
    }


# ----- the package against it ----------------------------------------------------------------

DESIGNS = {"soft": (8000.0, 250.0), "nominal": (32000.0, 1000.0), "stiff": (128000.0, 4000.0)}  # k3 (N/m), c3 (N·s/m)
DEPTH, LENGTH = 0.05, 0.6  # m: a 50 mm pothole over 0.6 m, met at 15 m/s (0.04 s)
EVENTS = {"jump": Event("jump", Jump(), 20.0), "pothole": Event("pothole", Pothole(depth=DEPTH, length=LENGTH), 15.0)}
PEAK_RTOL, AIRBORNE_ATOL = 1e-6, 1e-6  # relative; s


def formula(name: str, t: Array) -> Array:
    return jump_formula(t) if name == "jump" else pothole_formula(t, 15.0, DEPTH, LENGTH)


def batch_car(motor: str = "suspended", **over: Any) -> Any:
    k3 = np.array([k for k, _ in DESIGNS.values()])
    c3 = np.array([c for _, c in DESIGNS.values()])
    return preset("seed-low", motor, k3=k3, c3=c3, **over)


def reference_grid(event: Event) -> Array:
    """The reference's own sample times: from t = 0 (it knows nothing of the shortened window)."""
    t, _ = event.samples()
    return np.arange(round(t[-1] / event.step) + 1) * event.step


def close(name: str, a: float, b: float) -> bool:
    if name == "airborne_time":
        return abs(a - b) <= AIRBORNE_ATOL
    return abs(a - b) <= PEAK_RTOL * abs(b)


@pytest.fixture(scope="module")
def runs() -> dict[str, Any]:
    """Per event: the package's quantities for the batch of 3 designs, and the reference per design."""
    out: dict[str, Any] = {}
    for name, event in EVENTS.items():
        ts = reference_grid(event)
        refs = {}
        for design, (k3, c3) in DESIGNS.items():
            model = corner(preset("seed-low", "suspended", k3=k3, c3=c3))
            ref = integrate(model, ts, formula(name, ts))
            refs[design] = {"model": model, "ref": ref, "q": reference_quantities(model, ref)}
        out[name] = {"pkg": event_metrics(batch_car(), event), "refs": refs}
    return out


@pytest.mark.parametrize("event", list(EVENTS))
def test_reference_agreement(runs: dict[str, Any], event: str) -> None:
    """Three designs (soft, seed §IV nominal k3 = 32000 N/m, c3 = 1000 N·s/m, stiff) against the reference."""
    pkg, refs = runs[event]["pkg"], runs[event]["refs"]
    worst = {name: 0.0 for name in EVENT_QUANTITIES}
    for i, design in enumerate(DESIGNS):
        q = refs[design]["q"]
        for name in EVENT_QUANTITIES:
            a, b = float(pkg[name][i]), q[name]
            assert close(name, a, b), (event, design, name, a, b)
            worst[name] = max(worst[name], abs(a - b) if name == "airborne_time" else abs(a - b) / max(abs(b), 1e-300))
    print(f"\n{event}: largest differences (relative; airborne time in s): {worst}")
    # the events exercise what they should: lift-off for every design, end-stops for the soft and
    # nominal mounts only (so end_stop_force is checked both at 0 and above it), and on the jump
    # the bump and rebound stops too
    kinds = {d: {n for _, n, _ in refs[d]["ref"]["switches"]} for d in DESIGNS}
    assert all("liftoff" in k for k in kinds.values())
    assert {"rattle_down", "rattle_up"} & kinds["soft"] and {"rattle_down", "rattle_up"} & kinds["nominal"]
    assert not {"rattle_down", "rattle_up"} & kinds["stiff"] and pkg["end_stop_force"][2] == 0.0
    if event == "jump":
        assert {"bump", "rebound"} <= kinds["nominal"]


@pytest.mark.parametrize("event", list(EVENTS))
def test_the_event_road_is_the_documented_formula(event: str) -> None:
    ev = EVENTS[event]
    t, h = ev.samples()
    np.testing.assert_allclose(h, formula(event, t), rtol=0, atol=1e-15)
    ts = reference_grid(ev)
    assert np.all(formula(event, ts[ts < t[0] - 1e-12]) == 0.0)  # flat (at rest) before the window


def _mutants(name: str, model: Corner, ref: dict[str, Any], q: dict[str, Any]) -> dict[str, float]:
    """Wrong versions of quantity ``name``: ×2, a one-sample lag, a swapped pair, and kin."""
    y, x0, u, ts = ref["y"], ref["x0"], ref["u"], ref["t"]
    rattle = q["_rattle"]
    if name == "peak_motor_rattle":
        return {
            "x2": 2 * q[name],
            "lag: x3[k] - x1[k-1]": float(np.max(np.abs(y[1:, 2] - y[:-1, 0]))),
            "swapped: x1 - x2": float(np.max(np.abs(y[:, 0] - y[:, 1]))),
            "static offset kept": float(np.max(np.abs(rattle - model.m3 * GRAVITY / model.k3))),
        }
    if name == "end_stop_force":
        down = model.kr * np.maximum(-rattle - model.rattle, 0.0)
        up = model.kr * np.maximum(rattle - model.rattle, 0.0)
        return {
            "x2": 2 * q[name],
            "lag: x3[k] - x1[k-1]": float(np.max(model.kr * np.maximum(np.abs(y[1:, 2] - y[:-1, 0]) - model.rattle, 0.0))),
            "one stop only (the other way)": float(min(down.max(), up.max())),
            "swapped: the bump stop's force": float(np.max(model.ks * np.maximum(y[:, 0] - y[:, 1] - model.clearance, 0.0))),
        }
    if name == "airborne_time":
        airborne = np.array([model.switches(y[k], x0[k], u[k])[0] > 0 for k in range(len(y))])
        bump = [(t, on) for t, n, on in ref["switches"] if n == "bump"]
        return {
            "x2": 2 * q[name],
            "counted in samples": float(airborne[:-1].sum() * (ts[1] - ts[0])),
            "swapped: time on the bump stop": float(sum(b[0] - a[0] for a, b in pairwise(bump) if a[1] and not b[1])),
        }
    if name == "peak_contact_force":
        push = np.array([model.tyre_push(y[k], x0[k], u[k]) for k in range(len(y))])
        lagged = np.array([model.tyre_push(y[k], x0[k - 1], u[k - 1]) for k in range(1, len(y))])
        return {
            "x2": 2 * q[name],
            "lag: road one sample late": float(np.max(np.abs(np.maximum(lagged, 0.0) - model.W))),
            "total, not dynamic": float(np.max(np.maximum(push, 0.0))),
            "spring only": float(np.max(np.abs(np.maximum(push - model.c1 * (u - y[:, 3]), 0.0) - model.W))),
        }
    if name == "peak_body_accel":
        acc_wheel = [model.rhs(y[k], x0[k], u[k], model.switches(y[k], x0[k], u[k]) > 0)[3] for k in range(len(y))]
        return {
            "x2": 2 * q[name],
            "lag: backward difference of v2": float(np.max(np.abs(np.diff(y[:, 4]) / np.diff(ts)))),
            "swapped: wheel (x1)": float(np.max(np.abs(acc_wheel))),
        }
    raise AssertionError(name)


@pytest.mark.parametrize("name", list(EVENT_QUANTITIES))
def test_each_quantity_fails_on_a_factor_of_2_a_lag_or_a_swap(runs: dict[str, Any], name: str) -> None:
    """The reference check of each quantity rejects its plausible wrong versions (computed from the reference).

    On the seed's jump with the nominal design (end-stops, lift-off and every stop engaged), the
    package equals the right value to the tolerance and every wrong one is off by more than twice
    the tolerance (printed with ``-s``: most by orders of magnitude; the smallest, the tyre damper
    left out of the contact force, by 6×: c1 = 50 N·s/m adds only 0.04 N at the peak).
    """
    design = "nominal"
    entry = runs["jump"]["refs"][design]
    value = float(runs["jump"]["pkg"][name][list(DESIGNS).index(design)])
    assert close(name, value, entry["q"][name])
    tol = AIRBORNE_ATOL if name == "airborne_time" else PEAK_RTOL * abs(entry["q"][name])
    for label, wrong in _mutants(name, entry["model"], entry["ref"], entry["q"]).items():
        off = abs(value - wrong)
        print(f"\n{name}: '{label}' is off by {off / tol:.3g} tolerances")
        assert off > 2 * tol, f"{name}: the check would not see '{label}' ({wrong} vs {value})"


def test_a_bad_design_gives_nan_or_inf_for_itself_only() -> None:
    """NaN for a non-finite or singular design, +inf for an unstable one; the others as if alone."""
    k3 = np.array([32000.0, np.nan, 32000.0, 32000.0, -2000.0, 8000.0])
    c3 = np.array([1000.0, 1000.0, -500.0, 1000.0, 1000.0, 250.0])
    m3 = np.array([20.0, 20.0, 20.0, 0.0, 20.0, 20.0])
    car = preset("seed-low", "suspended", k3=k3, c3=c3, m3=m3)
    out = event_metrics(car, EVENTS["jump"])
    expected = np.array([0.0, np.nan, np.inf, np.nan, np.inf, 0.0])  # 0: a finite value
    for name, value in out.items():
        assert value.shape == (6,)
        np.testing.assert_array_equal(np.isnan(value), np.isnan(expected), err_msg=name)
        np.testing.assert_array_equal(np.isposinf(value), np.isposinf(expected), err_msg=name)
    for i in (0, 5):
        alone = event_metrics(preset("seed-low", "suspended", k3=k3[i], c3=c3[i]), EVENTS["jump"])
        for name in EVENT_QUANTITIES:
            assert alone[name].shape == ()
            assert out[name][i] == pytest.approx(float(alone[name]), rel=1e-9, abs=1e-9), name


def test_end_stop_force_is_zero_until_the_rattle_space_is_reached() -> None:
    """0 exactly when the rattle stays inside the rattle space; > 0, and k_stop·(peak − space), beyond it."""
    car = preset("seed-low", "suspended")  # nominal: peak rattle 23.3 mm on the jump
    wide = event_metrics(car, Event("jump", Jump(), 20.0, nonsmooth=NonSmooth(rattle_space=0.05)))
    assert float(wide["peak_motor_rattle"]) < 0.05 and float(wide["end_stop_force"]) == 0.0
    for space in (0.015, 0.01):
        ns = NonSmooth(rattle_space=space)
        out = event_metrics(car, Event("jump", Jump(), 20.0, nonsmooth=ns))
        peak = float(out["peak_motor_rattle"])
        assert peak > space and float(out["end_stop_force"]) > 0.0
        # both are maxima over the same samples of monotone functions of |x3 − x1|
        assert float(out["end_stop_force"]) == pytest.approx(ns.rattle_stop_rate * 32000.0 * (peak - space), rel=1e-12)
    off = event_metrics(car, Event("jump", Jump(), 20.0, nonsmooth=NonSmooth(rattle_space=None, liftoff=False)))
    assert np.isnan(off["end_stop_force"]) and np.isnan(off["airborne_time"])  # not modelled: not 0
    assert np.isfinite(off["peak_motor_rattle"])


@pytest.mark.parametrize("motor", ["integral", "detached"])
def test_two_dof_motors_have_no_motor_quantities(motor: str) -> None:
    out = event_metrics(batch_car(motor), EVENTS["jump"])
    for name in EVENT_QUANTITIES:
        assert out[name].shape == (3,)
        assert np.all(np.isnan(out[name])) == (name in MOTOR_QUANTITIES), name


def test_a_longer_run_changes_no_quantity(runs: dict[str, Any]) -> None:
    """The default window (DECAY_S after the road's last change) already holds every peak and lift-off."""
    for name, event in EVENTS.items():
        t, _ = event.samples()
        longer = Event(event.name, event.road, event.speed, duration=float(t[-1]) + 3.0)
        assert longer.samples()[0][-1] == pytest.approx(t[-1] + 3.0)
        out = event_metrics(batch_car(), longer)
        for q in EVENT_QUANTITIES:
            np.testing.assert_allclose(out[q], runs[name]["pkg"][q], rtol=1e-12, atol=1e-12, err_msg=f"{name} {q}")


@pytest.mark.slow
def test_sampling_error_of_the_defaults() -> None:
    """What the defaults (dt = 1 ms) miss: continuous-time peaks and the smooth pothole (stated in the module).

    The reference on a 20× finer grid, (a) with the same linearly held road, (b) with the smooth
    (1 − cos) pothole, against the package at its default step. Bounds with some margin over the
    observed values (printed with ``-s``).
    """
    fine = 20
    for name, event in EVENTS.items():
        ts = reference_grid(event)
        tf = np.arange((ts.size - 1) * fine + 1) * (event.step / fine)
        t0 = event.samples()[0][0]
        tf = tf[tf >= t0 - 1e-12]
        pkg = event_metrics(batch_car(), event)
        worst_a = {q: 0.0 for q in EVENT_QUANTITIES}
        worst_b = {q: 0.0 for q in EVENT_QUANTITIES}
        for i, (k3, c3) in enumerate(DESIGNS.values()):
            model = corner(preset("seed-low", "suspended", k3=k3, c3=c3))
            held = reference_quantities(model, integrate(model, tf, np.interp(tf, ts, formula(name, ts))))
            # the jump is linear between samples already: its smooth road is the held one
            smooth = held if name == "jump" else reference_quantities(model, integrate(model, tf, formula(name, tf)))
            for q in EVENT_QUANTITIES:
                for worst, ref in ((worst_a, held), (worst_b, smooth)):
                    if q != "airborne_time":
                        assert pkg[q][i] <= ref[q] * (1 + 1e-9) or worst is worst_b  # samples never exceed the max
                    worst[q] = max(worst[q], abs(pkg[q][i] - ref[q]) / max(ref[q], 1e-300) if ref[q] else 0.0)
        print(f"\n{name}: sampled vs continuous peaks {worst_a}\n{name}: vs the smooth road as well {worst_b}")
        bound = {"jump": 1e-3, "pothole": 6e-3}[name]
        assert max(v for q, v in worst_a.items() if q != "end_stop_force") <= bound
        assert worst_a["end_stop_force"] <= 3e-3 and worst_a["airborne_time"] <= 1e-6  # relative, as all here
        if name == "pothole":
            assert max(v for q, v in worst_b.items() if q != "end_stop_force") <= 3e-3 and worst_b["end_stop_force"] <= 2e-2


def test_quantities_subset_and_order() -> None:
    car = batch_car()
    full = event_metrics(car, EVENTS["pothole"])
    part = event_metrics(car, EVENTS["pothole"], ["airborne_time", "peak_motor_rattle"])
    assert list(part) == ["airborne_time", "peak_motor_rattle"]
    for q in part:
        np.testing.assert_allclose(part[q], full[q], rtol=1e-12)
    assert list(event_metrics(car, EVENTS["pothole"], "airborne_time")) == ["airborne_time"]
    with pytest.raises(InputError, match="event quantity must be one of peak_motor_rattle"):
        event_metrics(car, EVENTS["pothole"], ["peak_rattle"])


def test_quantity_tables() -> None:
    assert EVENT_QUANTITIES == {
        "peak_motor_rattle": "m", "end_stop_force": "N", "airborne_time": "s",
        "peak_contact_force": "N", "peak_body_accel": "m/s²",
    }
    assert set(EVENT_DESCRIPTIONS) == set(EVENT_QUANTITIES) and set(MOTOR_QUANTITIES) <= set(EVENT_QUANTITIES)
    assert "static wheel load" in EVENT_DESCRIPTIONS["peak_contact_force"]  # dynamic, not total


def test_event_defaults_and_window() -> None:
    jump = EVENTS["jump"]
    t, h = jump.samples()
    # at rest until the jump (6 s), then until DECAY_S after its end (6.55 s), at 1 ms
    assert jump.step == 1e-3 and t[0] == pytest.approx(6.0) and t[-1] == pytest.approx(6.55 + DECAY_S)
    assert h[0] == 0.0 and h[1] > 0.0
    # a short pothole at speed gets a finer step: 40 samples over the dip
    quick = Event("quick", Pothole(depth=0.03, length=0.3), speed=30.0)
    assert quick.step == pytest.approx(0.3 / 30.0 / 40)
    # an endless road (a sine) runs its own default duration; a given duration is kept
    assert Event("sine", Sine(10.0), 20.0).samples()[0][-1] == pytest.approx(5.0)
    assert Event("j", Jump(), 20.0, duration=6.8).samples()[0][-1] == pytest.approx(6.8)
    d = jump.describe()
    assert d["simulated_from_s"] == pytest.approx(6.0) and d["samples"] == t.size and d["nonlinear"]["rattle_space_m"] == 0.015


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"name": "", "road": Jump(), "speed": 20.0}, "event name must be a non-empty string"),
        ({"name": "j", "road": Jump(), "speed": -1.0}, "event j speed must be a finite number > 0 m/s, got -1.0"),
        ({"name": "j", "road": Jump(), "speed": 20.0, "duration": 0.0}, "event j duration must be a finite number > 0 s"),
        ({"name": "j", "road": Jump(), "speed": 20.0, "dt": -1e-3}, "event j dt must be a finite number > 0 s"),
        ({"name": "j", "road": Jump(), "speed": 20.0, "dt": 0.01}, "road must be resolved by the time step"),
        ({"name": "j", "road": Jump(), "speed": 20.0, "event_tol": 0.0}, "event j event_tol must be a finite number > 0 s"),
        ({"name": "j", "road": "jump", "speed": 20.0}, "event j road must be a road profile"),
        ({"name": "j", "road": Jump(), "speed": 20.0, "nonsmooth": {"liftoff": True}}, "event j nonsmooth must be a NonSmooth"),
    ],
)
def test_event_validation(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(InputError, match=match):
        Event(**kwargs)


def test_a_mount_with_massless_nodes_is_refused() -> None:
    car = preset("seed-low", "suspended").with_(mount=GeneralisedMaxwell(32000.0, ((20000.0, 500.0),), 500.0))
    with pytest.raises(InputError, match="mount must be a layout without massless nodes"):
        event_metrics(car, EVENTS["jump"])


# ----- the pothole profile ----------------------------------------------------------------------
def test_pothole_profile() -> None:
    hole = Pothole(depth=0.05, length=0.6, start=2.0)
    s = np.array([1.9, 2.0, 2.15, 2.3, 2.45, 2.6, 2.7])
    np.testing.assert_allclose(hole.profile(s), pothole_formula(s, 1.0, 0.05, 0.6, start=2.0), rtol=0, atol=1e-17)
    assert hole.profile(2.3) == pytest.approx(-0.05) and hole.profile(2.15) == pytest.approx(-0.025)
    t: Array = np.arange(0, 2001) * 1e-3
    h = hole.wheel_inputs(t, 15.0, 2.7)  # rear wheels 2.7/15 = 0.18 s (180 samples) later; left track only
    assert np.all(h[1] == 0) and np.all(h[3] == 0)
    np.testing.assert_allclose(h[2, 180:], h[0, :-180], atol=1e-15)
    np.testing.assert_allclose(hole.track(t, 15.0), pothole_formula(t, 15.0, 0.05, 0.6, start=2.0), atol=1e-17)
    both = Pothole(depth=0.05, length=0.6, tracks="both").wheel_inputs(t, 15.0, 2.7)
    assert np.array_equal(both[0], both[1]) and both[0].min() < -0.049
    assert hole.max_step(15.0)[0] == pytest.approx(0.6 / 15.0 / 10)
    assert hole.default_duration(15.0, 2.7) == pytest.approx((2.0 + 0.6 + 2.7) / 15.0 + 3.0)
    assert parse_road("pothole:0.05:0.6:2") == hole
    assert parse_road("pothole:0.05:0.6") == Pothole(depth=0.05, length=0.6)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"depth": -1.0, "length": 0.5}, "depth must be a finite number > 0 m, got -1.0"),
        ({"depth": 0.05, "length": 0.0}, "length must be a finite number > 0 m, got 0.0"),
        ({"depth": float("nan"), "length": 0.5}, "depth must be a finite number > 0 m, got nan"),
        ({"depth": 0.05, "length": 0.5, "start": -1.0}, "start must be a finite number >= 0 m, got -1.0"),
        ({"depth": 0.05, "length": 0.5, "tracks": "right"}, "tracks must be both or left"),
    ],
)
def test_pothole_validation(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(InputError, match=match):
        Pothole(**kwargs)


@pytest.mark.parametrize(
    "text, match",
    [
        ("pothole", "give a pothole as pothole:<depth m>:<length m>"),
        ("pothole:0.05", "give a pothole as pothole:<depth m>:<length m>"),
        ("pothole:deep:0.5", "as numbers of m"),
        ("pothole:-0.05:0.5", "pothole depth must be a finite number > 0 m, got -0.05"),
    ],
)
def test_parse_road_pothole_errors(text: str, match: str) -> None:
    with pytest.raises(InputError, match=match):
        parse_road(text)
