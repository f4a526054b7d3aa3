"""Non-smooth simulation (tyre lift-off, stops, rattle end-stops, asymmetric damping) against independent references.

The references at the top of this file use numpy and scipy only: equations of motion written out here
in absolute coordinates with gravity and explicit preloads (statics solved by hand, not by the
package), integrated by ``scipy.integrate.solve_ivp`` (DOP853) with one terminal event per
one-sided element and a restart at every road kink and every switch. ``benchmarks/bench_simulate.py``
imports :func:`integrate_events` and :class:`VehicleModel` as its baseline.

Tolerances: traces within 1e-6 of each output's peak (the references run at rtol 1e-11; observed
errors are printed by the benchmark); switching times within one ``event_tolerance`` (Δt/2^J ≈ 1e-9 s
for Δt = 1 ms) plus 1e-9 s for the reference's own event location.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

Array = NDArray[np.float64]
GRAVITY = 9.80665  # m/s², standard gravity, written here rather than imported


# ----- independent references (numpy/scipy only) ---------------------------------------------
def _road_segments(ts: Array, x0: Array) -> list[tuple[int, int]]:
    """Runs [i0, i1] of samples over which every track's slope is constant."""
    slope = np.diff(x0, axis=-1) / np.diff(ts)
    kinks = np.flatnonzero(np.any(slope[:, 1:] != slope[:, :-1], axis=0)) + 1
    bounds = np.concatenate([[0], kinks, [ts.size - 1]])
    return [(int(a), int(b)) for a, b in pairwise(bounds) if b > a]


def integrate_events(model: Any, ts: Array, x0: Array, y0: Array, rtol: float = 1e-11, atol: float = 1e-12) -> dict[str, Any]:
    """States at the samples and every switch of a piecewise-smooth model, by solve_ivp with events.

    ``model`` gives ``rhs(t, y, h, u, mode)`` (h road heights, u road velocities, mode booleans of
    its switches), ``switch(y, h, u)`` (the switching functions, one per switch, active while > 0)
    and ``names`` of its switches. Within a run of constant road slope and fixed mode the right-hand
    side is smooth; a terminal event per switch (direction: towards the other side) stops the
    integration, the switch flips, and it restarts.
    """
    x0 = np.atleast_2d(x0)
    slopes = np.diff(x0, axis=-1) / np.diff(ts)
    out = np.full((ts.size, y0.size), np.nan)
    modes = np.zeros((ts.size, len(model.names)), dtype=bool)
    events: list[tuple[float, str, bool]] = []
    state = np.asarray(y0, dtype=float).copy()
    mode = np.zeros(len(model.names), dtype=bool)
    first = True

    def road(t: float) -> Array:
        return np.array([np.interp(t, ts, row) for row in x0])

    for i0, i1 in _road_segments(ts, x0):
        u = slopes[:, i0]
        t_cur = float(ts[i0])
        want = model.switch(state, road(t_cur), u) > 0
        for j in np.flatnonzero(want != mode):
            if not first or want[j]:
                events.append((t_cur, model.names[j], bool(want[j])))
        mode, first = want, False
        while True:
            funcs = []
            for j in range(len(model.names)):
                def f(t: float, y: Array, j: int = j) -> float:
                    return float(model.switch(y, road(t), u)[j])

                f.terminal = True  # type: ignore[attr-defined]
                f.direction = -1.0 if mode[j] else 1.0  # type: ignore[attr-defined]
                funcs.append(f)
            m = mode.copy()
            sol = solve_ivp(lambda t, y: model.rhs(t, y, road(t), u, m), (t_cur, float(ts[i1])), state,
                            method="DOP853", rtol=rtol, atol=atol, dense_output=True, events=funcs)
            if not sol.success:
                raise RuntimeError(sol.message)
            t_end = float(sol.t[-1])
            inside = np.flatnonzero((ts >= t_cur - 1e-15) & (ts <= t_end + 1e-15) & (np.arange(ts.size) >= i0) & (np.arange(ts.size) <= i1))
            if inside.size:
                out[inside] = sol.sol(ts[inside]).T
                modes[inside] = m
            if sol.status != 1:
                state = sol.y[:, -1]
                break
            fired = [j for j in range(len(model.names)) if sol.t_events[j].size]
            j = min(fired, key=lambda j: sol.t_events[j][0])
            t_cur = float(sol.t_events[j][0])
            state = sol.y_events[j][0]
            # every switch within 1 ns of zero (the fired one, and any that cross at the same
            # instant: left and right wheels on a symmetric road) takes the side it moves to; the
            # vector field is continuous across a switch, so ḣ does not depend on the mode
            h_now = model.switch(state, road(t_cur), u)
            eps = 1e-7
            h_dot = (model.switch(state + eps * model.rhs(t_cur, state, road(t_cur), u, mode), road(t_cur + eps), u) - h_now) / eps
            near = np.abs(h_now) <= 1e-9 * np.abs(h_dot)
            new = np.where(near, h_dot > 0, h_now > 0)
            new[j] = not mode[j]
            for i in np.flatnonzero(new != mode):
                events.append((t_cur, model.names[i], bool(new[i])))
            mode = new
    # the mode at a sample is decided by the signs (right-limit road velocity), as in the package
    u_samples = np.concatenate([slopes, slopes[:, -1:]], axis=1)
    for k in range(ts.size):
        modes[k] = model.switch(out[k], x0[:, k], u_samples[:, k]) > 0
    return {"y": out, "mode": modes, "events": events, "u": u_samples, "x0": x0}


@dataclass
class QuarterModel:
    """3-DOF (m3 > 0) or 2-DOF quarter car, absolute heights from the static position, gravity explicit.

    Forces (positive up): tyre on wheel ``max(0, k1·δ + c1·δ̇)``, δ = W/k1 + x0 − x1 with
    W = (m1 + m2 + m3)·g; suspension on body ``m2·g + k2(x1 − x2) + c(ẋ1 − ẋ2)`` (c = c_bump while
    closing, ẋ1 > ẋ2, else c_rebound) plus the stops ``+ks·(x1 − x2 − cb)`` beyond the bump clearance
    and ``−ks·(x2 − x1 − cr)`` beyond the rebound clearance; mount on motor ``m3·g + k3(x1 − x3) +
    c3(ẋ1 − ẋ3)`` with end-stops ``±kr·(…)`` beyond the rattle space. The wheel takes the reactions.
    """

    m1: float
    m2: float
    k1: float
    c1: float
    k2: float
    c2: float
    m3: float = 0.0
    k3: float = 0.0
    c3: float = 0.0
    liftoff: bool = True
    cb: float | None = None  # bump clearance (m)
    cr: float | None = None  # rebound clearance (m)
    ks: float = 0.0
    rattle: float | None = None
    kr: float = 0.0
    c_bump: float | None = None
    c_rebound: float | None = None
    names: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.n = 3 if self.m3 > 0 else 2
        self.W = (self.m1 + self.m2 + self.m3) * GRAVITY
        cand = [("liftoff", self.liftoff), ("bump_stop", self.cb is not None), ("rebound_stop", self.cr is not None),
                ("rattle_down", self.rattle is not None and self.n == 3), ("rattle_up", self.rattle is not None and self.n == 3),
                ("closing", self.c_bump is not None or self.c_rebound is not None)]
        self.names = [name for name, on in cand if on]

    def switch(self, y: Array, h: Array, u: Array) -> Array:
        x1, x2 = y[0], y[1]
        v1, v2 = y[self.n], y[self.n + 1]
        out = []
        for name in self.names:
            if name == "liftoff":
                delta = self.W / self.k1 + h[0] - x1
                out.append(-(self.k1 * delta + self.c1 * (u[0] - v1)))  # active (airborne) when the force is < 0
            elif name == "bump_stop":
                out.append(x1 - x2 - self.cb)
            elif name == "rebound_stop":
                out.append(x2 - x1 - self.cr)
            elif name == "rattle_down":
                out.append(y[0] - y[2] - self.rattle)
            elif name == "rattle_up":
                out.append(y[2] - y[0] - self.rattle)
            elif name == "closing":
                out.append(v1 - v2)
        return np.array(out)

    def forces(self, y: Array, h: Array, u: Array, mode: Array) -> dict[str, float]:
        on = dict(zip(self.names, mode))
        x1, x2 = y[0], y[1]
        v1, v2 = y[self.n], y[self.n + 1]
        delta = self.W / self.k1 + h[0] - x1
        tyre = self.k1 * delta + self.c1 * (u[0] - v1)
        if on.get("liftoff", False):
            tyre = 0.0
        c = self.c2
        if "closing" in on:
            c = (self.c_bump if self.c_bump is not None else self.c2) if on["closing"] else (self.c_rebound if self.c_rebound is not None else self.c2)
        susp = self.m2 * GRAVITY + self.k2 * (x1 - x2) + c * (v1 - v2)
        if on.get("bump_stop", False):
            susp += self.ks * (x1 - x2 - self.cb)
        if on.get("rebound_stop", False):
            susp -= self.ks * (x2 - x1 - self.cr)
        mount = 0.0
        if self.n == 3:
            x3, v3 = y[2], y[5]
            mount = self.m3 * GRAVITY + self.k3 * (x1 - x3) + self.c3 * (v1 - v3)
            if on.get("rattle_down", False):
                mount += self.kr * (x1 - x3 - self.rattle)
            if on.get("rattle_up", False):
                mount -= self.kr * (x3 - x1 - self.rattle)
        return {"tyre": tyre, "susp": susp, "mount": mount}

    def rhs(self, t: float, y: Array, h: Array, u: Array, mode: Array) -> Array:
        f = self.forces(y, h, u, mode)
        acc = [(-self.m1 * GRAVITY + f["tyre"] - f["susp"] - f["mount"]) / self.m1, (-self.m2 * GRAVITY + f["susp"]) / self.m2]
        if self.n == 3:
            acc.append((-self.m3 * GRAVITY + f["mount"]) / self.m3)
        return np.concatenate([y[self.n :], acc])

    def outputs(self, ref: dict[str, Any]) -> dict[str, Array]:
        y, x0, u, mode = ref["y"], ref["x0"], ref["u"], ref["mode"]
        rows: dict[str, list[float]] = {k: [] for k in ("wheel_accel", "body_accel", "contact_force_total", "suspension_travel", "body_force", "motor_rattle", "mount_force")}
        for k in range(y.shape[0]):
            f = self.forces(y[k], x0[:, k], u[:, k], mode[k])
            a = self.rhs(0.0, y[k], x0[:, k], u[:, k], mode[k])
            rows["wheel_accel"].append(a[self.n])
            rows["body_accel"].append(a[self.n + 1])
            rows["contact_force_total"].append(self.W - f["tyre"])  # the package's sign: fluctuation, + unloads
            rows["suspension_travel"].append(y[k, 1] - y[k, 0])
            rows["body_force"].append(f["susp"] - self.m2 * GRAVITY)
            if self.n == 3:
                rows["motor_rattle"].append(y[k, 2] - y[k, 0])
                rows["mount_force"].append(f["mount"] - self.m3 * GRAVITY)
        return {k: np.array(v) for k, v in rows.items() if v}

    def energy(self, y: Array, h: float) -> Array:
        """Mechanical energy (J) of states y (T, 2n) on a road held at height h (m)."""
        n = self.n
        x, v = y[:, :n], y[:, n:]
        m = np.array([self.m1, self.m2, self.m3][:n])
        e = 0.5 * (v**2 * m).sum(axis=1) + GRAVITY * (x * m).sum(axis=1)
        delta = self.W / self.k1 + h - x[:, 0]
        e += 0.5 * self.k1 * np.maximum(delta, 0.0) ** 2
        e += 0.5 * self.k2 * (self.m2 * GRAVITY / self.k2 + x[:, 0] - x[:, 1]) ** 2
        if self.cb is not None:
            e += 0.5 * self.ks * np.maximum(x[:, 0] - x[:, 1] - self.cb, 0.0) ** 2
        if self.cr is not None:
            e += 0.5 * self.ks * np.maximum(x[:, 1] - x[:, 0] - self.cr, 0.0) ** 2
        if n == 3:
            e += 0.5 * self.k3 * (self.m3 * GRAVITY / self.k3 + x[:, 0] - x[:, 2]) ** 2
            if self.rattle is not None:
                e += 0.5 * self.kr * np.maximum(x[:, 0] - x[:, 2] - self.rattle, 0.0) ** 2
                e += 0.5 * self.kr * np.maximum(x[:, 2] - x[:, 0] - self.rattle, 0.0) ** 2
        return e


CORNER_NAMES = ("fl", "fr", "rl", "rr")


@dataclass
class VehicleModel:
    """Body heave z, pitch θ (nose down), roll φ (left up) on four corners; integral (7 DOF) or suspended motor (11 DOF).

    Body corner heights: fl z − lf·θ + (t/2)·φ, fr z − lf·θ − (t/2)·φ, rl z + lr·θ + (t/2)·φ,
    rr z + lr·θ − (t/2)·φ. Requires lf = lr (then, by symmetry, every suspension carries M·g/4 and
    every tyre W = (M/4 + m_w (+ m_m))·g statically, with the body level): the statics are solved
    here by hand. Per corner the forces of :class:`QuarterModel` (lift-off, stops; no rattle stops).
    """

    M: float
    Iy: float
    Ix: float
    lf: float
    lr: float
    track: float
    mw: float
    k1: float
    c1: float
    k2: float
    c2: float
    mm: float = 0.0
    k3: float = 0.0
    c3: float = 0.0
    liftoff: bool = True
    cb: float | None = None
    cr: float | None = None
    ks: float = 0.0
    names: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        assert abs(self.lf - self.lr) < 1e-12, "the hand-solved statics need lf = lr"
        self.susp = self.mm > 0
        self.nc = 3 + 4 + (4 if self.susp else 0)
        self.W = (self.M / 4 + self.mw + self.mm) * GRAVITY
        self.arm = np.array([-self.lf, -self.lf, self.lr, self.lr])
        self.side = np.array([1.0, -1.0, 1.0, -1.0]) * self.track / 2
        kinds = [k for k, on in (("liftoff", self.liftoff), ("bump_stop", self.cb is not None), ("rebound_stop", self.cr is not None)) if on]
        self.names = [f"{k}_{c}" for c in CORNER_NAMES for k in kinds]
        self.kinds = kinds

    def _split(self, y: Array) -> tuple[Array, ...]:
        q, v = y[: self.nc], y[self.nc :]
        return q[:3], q[3:7], q[7:], v[:3], v[3:7], v[7:]

    def corners(self, body: Array) -> Array:
        return body[0] + self.arm * body[1] + self.side * body[2]

    def switch(self, y: Array, h: Array, u: Array) -> Array:
        body, w, _, vb, vw, _ = self._split(y)
        top = self.corners(body)
        out = []
        for c in range(4):
            for k in self.kinds:
                if k == "liftoff":
                    out.append(-(self.k1 * (self.W / self.k1 + h[c] - w[c]) + self.c1 * (u[c] - vw[c])))
                elif k == "bump_stop":
                    out.append(w[c] - top[c] - self.cb)
                else:
                    out.append(top[c] - w[c] - self.cr)
        return np.array(out)

    def forces(self, y: Array, h: Array, u: Array, mode: Array) -> tuple[Array, Array, Array]:
        body, w, mot, vb, vw, vm = self._split(y)
        top, vtop = self.corners(body), self.corners(vb)
        on = dict(zip(self.names, mode))
        tyre = self.k1 * (self.W / self.k1 + h - w) + self.c1 * (u - vw)
        susp = self.M * GRAVITY / 4 + self.k2 * (w - top) + self.c2 * (vw - vtop)
        mount = np.zeros(4)
        if self.susp:
            mount = self.mm * GRAVITY + self.k3 * (w - mot) + self.c3 * (vw - vm)
        for c, name in enumerate(CORNER_NAMES):
            if on.get(f"liftoff_{name}", False):
                tyre[c] = 0.0
            if on.get(f"bump_stop_{name}", False):
                susp[c] += self.ks * (w[c] - top[c] - self.cb)
            if on.get(f"rebound_stop_{name}", False):
                susp[c] -= self.ks * (top[c] - w[c] - self.cr)
        return tyre, susp, mount

    def rhs(self, t: float, y: Array, h: Array, u: Array, mode: Array) -> Array:
        tyre, susp, mount = self.forces(y, h, u, mode)
        mwheel = self.mw if self.susp else self.mw + self.mm
        acc_body = [(-self.M * GRAVITY + susp.sum()) / self.M, (susp * self.arm).sum() / self.Iy, (susp * self.side).sum() / self.Ix]
        acc_w = (-mwheel * GRAVITY + tyre - susp - mount) / mwheel
        parts = [y[self.nc :], acc_body, acc_w]
        if self.susp:
            parts.append((-self.mm * GRAVITY + mount) / self.mm)
        return np.concatenate(parts)

    def outputs(self, ref: dict[str, Any]) -> dict[str, Array]:
        y, x0, u, mode = ref["y"], ref["x0"], ref["u"], ref["mode"]
        out: dict[str, list[float]] = {}
        for k in range(y.shape[0]):
            tyre, _, _ = self.forces(y[k], x0[:, k], u[:, k], mode[k])
            a = self.rhs(0.0, y[k], x0[:, k], u[:, k], mode[k])[self.nc :]
            body, w, mot, *_ = self._split(y[k])
            top, atop = self.corners(body), self.corners(a[:3])
            vals = {"cg_accel": a[0], "pitch": body[1], "roll": body[2]}
            for c, name in enumerate(CORNER_NAMES):
                vals[f"wheel_accel_{name}"] = a[3 + c]
                vals[f"body_accel_{name}"] = atop[c]
                vals[f"contact_force_total_{name}"] = self.W - tyre[c]
                vals[f"suspension_travel_{name}"] = top[c] - w[c]
                if self.susp:
                    vals[f"motor_rattle_{name}"] = mot[c] - w[c]
            for key, v in vals.items():
                out.setdefault(key, []).append(float(v))
        return {k: np.array(v) for k, v in out.items()}


def vehicle_model_from(spec: Any, motor: str, **kw: Any) -> VehicleModel:
    """The reference vehicle with the numbers (not the equations) of a package VehicleSpec."""
    f = lambda name: float(getattr(spec, name))  # noqa: E731
    extra = dict(mm=f("m_motor"), k3=f("k3"), c3=f("c3")) if motor == "suspended" else {}
    mw = f("m_wheel") if motor == "suspended" else f("m_wheel") + f("m_motor")
    return VehicleModel(f("sprung_mass"), f("pitch_inertia"), f("roll_inertia"), f("lf"), f("lr"), f("track"), mw,
                        f("k1"), f("c1"), f("k2"), f("c2"), **extra, **kw)


# ----- helpers -------------------------------------------------------------------------------
def _rel_errors(pkg: dict[str, Array], ref: dict[str, Array]) -> dict[str, float]:
    """max |pkg − ref| / max |ref| per output; outputs that stay at zero (roll on a symmetric road)
    are compared against the largest peak of their unit group instead (here: 1 mrad for angles)."""
    out = {}
    for k in ref:
        scale = np.max(np.abs(ref[k]))
        if k in ("pitch", "roll"):
            scale = max(scale, 1e-3)
        out[k] = float(np.max(np.abs(pkg[k] - ref[k])) / scale)
    return out


def _pkg_traces(res: Any, names: list[str], design: tuple[int, ...] = ()) -> dict[str, Array]:
    return {k: res.result.traces[design + (res.result.index(k),)] for k in names}


def _match_events(pkg_events: list[tuple[float, str, bool]], ref_events: list[tuple[float, str, bool]]) -> float:
    """Largest time difference between the package's and the reference's switches (same sequence)."""
    assert [(n, on) for _, n, on in pkg_events] == [(n, on) for _, n, on in ref_events]
    return max((abs(a[0] - b[0]) for a, b in zip(pkg_events, ref_events)), default=0.0)


def _pkg_events(res: Any, design: int = 0, rename: Callable[[str], str | None] = lambda s: s) -> list[tuple[float, str, bool]]:
    out = []
    for d, e, t, on in zip(res.event_design, res.event_element, res.event_time, res.event_on):
        name = rename(res.elements[e])
        if d == design and name is not None:
            out.append((float(t), name, bool(on)))
    return sorted(out)


from mounttune.models.nonsmooth import NonSmooth  # noqa: E402
from mounttune.models.quarter import preset  # noqa: E402
from mounttune.models.vehicle import vehicle_preset  # noqa: E402
from mounttune.road.profiles import Jump  # noqa: E402
from mounttune.simulate.engine import simulate_network  # noqa: E402
from mounttune.simulate.nonsmooth import (  # noqa: E402
    simulate_quarter_nonsmooth,
    simulate_vehicle_nonsmooth,
)

SHORT_JUMP = Jump(t_up=0.2, t_down=0.7)  # the seed's 0.1 m jump with 0.05 s ramps, moved to 0.2 s
DT = 1e-3


def _quarter_model(car: Any, ns: NonSmooth) -> QuarterModel:
    p = {k: float(np.ravel(getattr(car, k))[0]) for k in ("m1", "m2", "k1", "c1", "k2", "c2", "m3", "k3", "c3")}
    if car.motor != "suspended":
        p.update(m3=0.0, k3=0.0, c3=0.0)
    return QuarterModel(**p, liftoff=ns.liftoff, cb=ns.bump_clearance, cr=ns.rebound_clearance, ks=ns.stop_rate * p["k2"],
                        rattle=ns.rattle_space, kr=ns.rattle_stop_rate * p["k3"], c_bump=ns.c2_bump, c_rebound=ns.c2_rebound)


def _quarter_rename(name: str) -> str | None:
    return None if name.startswith("damper_") else name


QUARTER_CASES = {
    "suspended, lift-off + stops + rattle stops": ("suspended", NonSmooth()),
    "integral, lift-off + stops": ("integral", NonSmooth()),
    "suspended, asymmetric damping 800/2500 N·s/m": ("suspended", NonSmooth(c2_bump=800.0, c2_rebound=2500.0)),
}


@pytest.mark.parametrize("case", list(QUARTER_CASES))
def test_quarter_car_matches_solve_ivp_with_events(case: str) -> None:
    motor, ns = QUARTER_CASES[case]
    car = preset("seed-low", motor)
    t = np.arange(int(round(1.6 / DT)) + 1) * DT
    road = SHORT_JUMP.track(t)[None]
    res = simulate_quarter_nonsmooth(car, ns, t, road)
    model = _quarter_model(car, ns)
    ref = integrate_events(model, t, road, np.zeros(2 * model.n))
    ref_out = model.outputs(ref)
    errors = _rel_errors(_pkg_traces(res, list(ref_out)), ref_out)
    assert max(errors.values()) < 1e-6, errors
    pkg_ev = _pkg_events(res, rename=_quarter_rename)
    ref_ev = [e for e in ref["events"] if e[1] != "closing"]
    kinds = {n for _, n, _ in ref_ev}
    assert {"liftoff", "bump_stop", "rebound_stop"} <= kinds  # the jump exercises every stop of the test
    assert _match_events(pkg_ev, ref_ev) <= res.event_tolerance + 1e-9
    if ns.c2_bump is not None:
        # at rest before the jump the reference's v1 − v2 is rounding noise around 0 (its preloads
        # and gravity cancel only to round-off) and it switches spuriously; compare from the jump on
        closing = [e for e in ref["events"] if e[1] == "closing" and e[0] >= SHORT_JUMP.t_up]
        opened = [(t_, "closing", on) for t_, n, on in _pkg_events(res) if n == "damper_bump" and t_ >= SHORT_JUMP.t_up]
        assert len(closing) >= 6 and _match_events(opened, closing) <= res.event_tolerance + 1e-9


@pytest.mark.parametrize("motor", ["integral", "suspended"])
def test_no_event_equals_linear_to_round_off(motor: str) -> None:
    """A 10 mm jump stays inside every clearance: the elements are on but never switch."""
    car = preset("seed-low", motor).with_(c2=np.array([1000.0, 1496.0, 2000.0]))
    t = np.arange(1601) * DT
    road = Jump(height=0.01, t_up=0.2, t_down=0.7).track(t)[None]
    lin = simulate_network(car.network(), car.outputs(), t, road)
    for ns in (NonSmooth(), NonSmooth.none()):
        res = simulate_quarter_nonsmooth(car, ns, t, road)
        assert res.event_time.size == 0 and not np.any(res.engagements)
        scale = np.max(np.abs(lin.traces), axis=-1, keepdims=True)
        assert np.max(np.abs(res.result.traces - lin.traces) / scale) < 1e-11
    # and the same car on the 0.1 m jump does switch (so the elements are really there)
    big = simulate_quarter_nonsmooth(car, NonSmooth(), t, SHORT_JUMP.track(t)[None])
    assert np.all(big.engagements[:, big.element_index("liftoff")] >= 1)


@pytest.mark.parametrize("c1", [0.0, 50.0])
def test_dropped_wheel_lands_at_the_ballistic_time(c1: float) -> None:
    """Held with every spring at its free length, H above the road, the car falls freely until contact.

    Contact (tyre force k1·δ + c1·δ̇ turning positive, δ = −H + g t²/2, δ̇ = g t) at the root of
    (k1 g/2) t² + c1 g t − k1 H = 0, i.e. √(2H/g) for c1 = 0. Until then every mass accelerates at −g.
    """
    height = 0.05
    car = preset("seed-low", "suspended", c1=c1)
    m1, m2, m3, k1, k2, k3 = (float(getattr(car, k)) for k in ("m1", "m2", "m3", "k1", "k2", "k3"))
    w = (m1 + m2 + m3) * GRAVITY
    q1 = w / k1 + height  # from the static position: the tyre is unloaded at +W/k1
    x_init = np.array([q1, q1 + m2 * GRAVITY / k2, q1 + m3 * GRAVITY / k3, 0.0, 0.0, 0.0])
    t = np.arange(301) * DT
    ns = NonSmooth(bump_clearance=None, rebound_clearance=None, rattle_space=None)
    res = simulate_quarter_nonsmooth(car, ns, t, np.zeros(t.size), x_init=x_init)
    landing = res.switch_times("liftoff", on=False)
    a, b, c = k1 * GRAVITY / 2, c1 * GRAVITY, -k1 * height
    expected = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert landing.size >= 1 and res.switch_times("liftoff", on=True)[0] == 0.0
    assert abs(landing[0] - expected) <= res.event_tolerance
    if c1 == 0.0:
        assert expected == pytest.approx(math.sqrt(2 * height / GRAVITY), rel=1e-15)
    falling = t < expected - DT
    for name in ("wheel_accel", "body_accel", "motor_accel"):
        np.testing.assert_allclose(res.result.trace(name)[falling], -GRAVITY, rtol=0, atol=1e-9)
    assert np.all(res.result.trace("contact_force_total")[falling] == pytest.approx(w, rel=1e-12))


def test_energy_is_never_created_across_a_switch() -> None:
    """Dropped 0.25 m with the springs at their static deflection, road flat: a passive car, no input.

    Every element is on (lift-off, progressive stops, rattle stops, asymmetric damping); the energy
    (written here from the states: kinetic, gravity, springs from their free lengths, tyre ½k1·max(δ, 0)²,
    stops ½k·max(h, 0)²) must not rise over any step, in particular over the steps with switches.
    """
    car = preset("seed-low", "suspended")
    ns = NonSmooth(c2_bump=700.0, c2_rebound=2300.0, stop_progression=((0.02, 30.0),))
    t = np.arange(2001) * DT
    x_init = np.array([0.25, 0.25, 0.25, 0.0, 0.0, 0.0])
    res = simulate_quarter_nonsmooth(car, ns, t, np.zeros(t.size), x_init=x_init, keep_states=True)
    model = _quarter_model(car, ns)
    q = res.states.T  # (T, 2n), deviations from the static position = the reference's coordinates
    energy = model.energy(q, 0.0)
    stage2 = 0.5 * 30.0 * model.k2 * (np.maximum(q[:, 0] - q[:, 1] - 0.1, 0) ** 2 + np.maximum(q[:, 1] - q[:, 0] - 0.1, 0) ** 2)
    energy = energy + stage2
    rise = np.diff(energy)
    switched = np.unique(np.searchsorted(t, res.event_time) - 1)
    switched = switched[(switched >= 0) & (switched < t.size - 1)]
    assert {"liftoff", "rebound_stop", "damper_bump", "damper_rebound"} <= {res.kinds[e] for e in res.event_element}
    assert switched.size > 10
    scale = energy[0] - energy.min()
    assert np.max(rise) <= 1e-9 * scale, (np.max(rise), scale)
    assert np.max(rise[switched]) <= 1e-9 * scale
    assert energy[-1] < energy[0] - 0.5 * scale


VEHICLE_CASES = {
    "integral, jump on the left track, lift-off + stops": ("integral", Jump(t_up=0.2, t_down=0.7, tracks="left"), NonSmooth(rattle_space=None)),
    "suspended, both tracks, lift-off only": ("suspended", SHORT_JUMP, NonSmooth(bump_clearance=None, rebound_clearance=None, rattle_space=None)),
}


@pytest.mark.parametrize("case", list(VEHICLE_CASES))
def test_vehicle_matches_solve_ivp_with_events(case: str) -> None:
    motor, profile, ns = VEHICLE_CASES[case]
    spec = vehicle_preset("small-ev", "seed-low", motor)
    run, res = simulate_vehicle_nonsmooth(spec, motor, profile, 20.0, ns, duration=1.4)
    t, heights = run.result.t, run.result.road
    model = vehicle_model_from(spec, motor, liftoff=ns.liftoff, cb=ns.bump_clearance, cr=ns.rebound_clearance,
                               ks=ns.stop_rate * float(spec.k2))
    loads = spec.static_wheel_loads(motor)  # cross-check of the hand-solved statics
    assert all(float(loads[c]) == pytest.approx(model.W, rel=1e-12) for c in CORNER_NAMES)
    ref = integrate_events(model, t, heights, np.zeros(2 * model.nc))
    ref_out = model.outputs(ref)
    errors = _rel_errors(_pkg_traces(res, list(ref_out)), ref_out)
    assert max(errors.values()) < 1e-6, errors
    pkg_ev, ref_ev = _pkg_events(res), sorted(ref["events"])
    liftoffs = {n for _, n, on in ref_ev if on and n.startswith("liftoff")}
    assert liftoffs == {f"liftoff_{c}" for c in (CORNER_NAMES if profile.tracks == "both" else ("fl", "rl"))}
    assert _match_events(pkg_ev, ref_ev) <= res.event_tolerance + 1e-9
    # airborne time = the summed on/off intervals of the reference, to one tolerance per switch
    for c in ("fl", "rl"):
        i = res.element_index(f"liftoff_{c}")
        on = [t_ for t_, n, o in ref_ev if n == f"liftoff_{c}" and o]
        off = [t_ for t_, n, o in ref_ev if n == f"liftoff_{c}" and not o]
        assert res.active_time[i] == pytest.approx(sum(b - a for a, b in zip(on, off)), abs=2 * len(on) * res.event_tolerance + 1e-9)


def test_vehicle_batch_equals_single_designs() -> None:
    """Designs switching at different steps (masks) give the same traces as one design at a time."""
    motor = "suspended"
    spec = vehicle_preset("small-ev", "seed-low", motor)
    c2 = np.array([800.0, 1496.0, 3000.0])
    run, res = simulate_vehicle_nonsmooth(spec.with_(c2=c2), motor, SHORT_JUMP, 20.0, NonSmooth(), duration=1.2)
    firsts = res.first_on[:, res.element_index("liftoff_fl")]
    assert np.all(np.isfinite(firsts)) and np.unique(np.round(firsts / DT)).size == 3  # lift-off at different steps
    assert len({tuple(e) for e in res.engagements}) == 3  # and they switch differently
    for j, k in enumerate(c2):
        _, one = simulate_vehicle_nonsmooth(spec.with_(c2=float(k)), motor, SHORT_JUMP, 20.0, NonSmooth(), duration=1.2)
        np.testing.assert_allclose(res.result.traces[j], one.result.traces, rtol=0, atol=1e-9 * np.max(np.abs(one.result.traces)))
        np.testing.assert_array_equal(res.engagements[j], one.engagements)


def test_sub_step_propagators_equal_scipy_expm() -> None:
    """The bisection's chain E_j = expm(Â·Δt/2^j) (scaling and squaring on E − I) against scipy's expm."""
    from scipy.linalg import expm

    from mounttune.simulate.nonsmooth import _chain

    spec = vehicle_preset("small-ev", "seed-low", "suspended")
    ss = spec.state_space("suspended")[2]
    nx, r = ss.A.shape[0], 4
    a_hat = np.zeros((nx + 2 * r + 1,) * 2)
    a_hat[:nx, :nx], a_hat[:nx, nx + r : nx + 2 * r] = ss.A, ss.B
    a_hat[nx : nx + r, nx + r : nx + 2 * r] = np.eye(r)
    a_hat[nx // 2, -1] = -GRAVITY  # an affine (gravity-like) term
    chain = _chain(a_hat[None], DT, 20)[0]
    for j in (0, 1, 7, 20):
        ref = expm(a_hat * DT / 2**j)
        assert np.max(np.abs(chain[j] - ref)) <= 1e-14 * np.max(np.abs(ref))


# ----- the command line -----------------------------------------------------------------------
def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "mounttune.cli", "simulate", *args], capture_output=True, text=True, timeout=300)


def _read_csv(path: Path) -> tuple[list[str], Array]:
    lines = path.read_text(encoding="utf-8").splitlines()
    return lines[0].split(","), np.loadtxt(lines[1:], delimiter=",")


def test_csv_traces_equal_the_independent_reference_and_a_lag_fails(tmp_path: Path) -> None:
    """Decoupled body, jump on both tracks (no warp): each corner is the seed's 2-DOF integral car.

    The CSV's front-left columns are compared with tests/references.py (hand-written matrices,
    solve_ivp DOP853 at rtol 1e-11) driven by the CSV's own road column; with that road lagged by
    one sample the same check must fail.
    """
    from references import (
        integrate_second_order,
        quarter_car_matrices,
        quarter_car_outputs,
    )

    out = _cli("--vehicle", "decoupled", "--car", "seed-low", "--motor", "integral", "--road", "jump", "--duration", "8",
               "--out", str(tmp_path), "--json")
    assert out.returncode == 0, out.stderr
    header, data = _read_csv(tmp_path / "traces_integral.csv")
    assert header[:2] == ["t [s]", "road_fl [m]"] and "wheel_accel_fl [m/s²]" in header and "contact_force_total_fl [N]" in header
    col = {h.split(" [")[0]: data[:, i] for i, h in enumerate(header)}
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary == json.loads(out.stdout) and (tmp_path / "traces.png").stat().st_size > 10_000
    car = preset("seed-low", "integral")
    params = {k: float(getattr(car, k)) for k in ("m1", "m2", "k1", "c1", "k2", "c2")}
    ts = col["t"]
    names = ("wheel_accel", "body_accel", "contact_force_total", "suspension_travel")

    def worst(road: Array) -> float:
        sol = integrate_second_order(quarter_car_matrices("integral", **params), ts, road)
        ref = quarter_car_outputs("integral", params, sol)
        return max(float(np.max(np.abs(col[f"{n}_fl"] - ref[n])) / np.max(np.abs(ref[n]))) for n in names)

    assert worst(col["road_fl"]) < 1e-6
    lagged = np.concatenate([col["road_fl"][:1], col["road_fl"][:-1]])
    assert worst(lagged) > 1e-3


def test_cli_validity_flags_and_nonlinear_summary(tmp_path: Path) -> None:
    lin = json.loads(_cli("--motor", "integral", "--road", "jump", "--json").stdout)
    per = lin["validity"]["per_wheel"]
    assert lin["model"] == "linear" and lin["validity"]["linear_model_holds"] is False
    assert per["fl"]["tyre_tension"]["violated"] and per["fl"]["travel"]["violated"]
    assert 6.0 < per["fl"]["tyre_tension"]["first_s"] < 6.6 and per["rl"]["tyre_tension"]["first_s"] > per["fl"]["tyre_tension"]["first_s"]
    assert per["fl"]["tyre_tension"]["peak_over_limit"] == pytest.approx(lin["per_wheel"]["fl"]["contact_force_total"]["peak"] / per["fl"]["static_load_N"], rel=1e-9)
    small = json.loads(_cli("--motor", "integral", "--road", "sine15", "--duration", "1", "--json").stdout)
    assert small["validity"]["linear_model_holds"] is True
    toml = tmp_path / "car.toml"
    toml.write_text('[vehicle]\npreset = "small-ev"\n\n[nonlinear]\nbump_clearance = 0.06\nrattle_space = false\n')
    non = json.loads(_cli("--vehicle", str(toml), "--motor", "integral", "--road", "jump", "--json").stdout)
    assert non["model"] == "non-smooth" and non["nonlinear"]["bump_clearance_m"] == 0.06 and non["nonlinear"]["rattle_space_m"] is None
    wheel = non["nonlinear_per_wheel"]["fl"]
    assert wheel["liftoffs"] >= 1 and 0.0 < wheel["time_airborne_s"] < 0.5 and wheel["bump_stop"]["peak_force_N"] > 0
    flag = json.loads(_cli("--motor", "integral", "--road", "jump", "--nonlinear", "--json").stdout)
    assert flag["nonlinear"]["bump_clearance_m"] == 0.08
    bad = _cli("--motor", "integral", "--out", str(toml))
    assert bad.returncode == 2 and "--out must name a folder, not an existing file" in bad.stderr
