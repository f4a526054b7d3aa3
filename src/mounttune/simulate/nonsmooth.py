"""Exact piecewise-linear time simulation with one-sided elements (tyre lift-off, stops, asymmetric dampers).

The elements are those of :mod:`mounttune.models.nonsmooth`: while an element's affine switching
function h is positive it adds the force ``force·h``. For a fixed set of active elements (a *mode*)
the car is linear and affine in the augmented state

    ξ = [x (2n), x0 (r), u (r), 1]

with x the package's states ``[q − G·x0, q̇]`` (:meth:`Network.state_space`), x0 the road heights
and u the road velocities, constant over a sample step (first-order hold, as in
:mod:`mounttune.simulate.engine`). In mode m

    ξ̇ = Â_m ξ,   Â_m = Â_0 + Σ_{i active} F_i H_iᵀ,

where Â_0 holds the linear system (A, B) and ẋ0 = u, ``H_i·ξ = h_i`` (the element's x0 terms
become ``hq·G + h0``, since q = x_pos + G·x0) and ``F_i = [0; M⁻¹·force_i; 0; 0; 0]``. The static
(gravity) terms enter through the constant state 1: a lifted-off tyre removes the static wheel
load W, which is what shifts the equilibrium of the airborne mode.

**Stepping.** Each step applies ``Φ_m = expm(Â_m Δt)`` (from :func:`_chain`, batched over
designs), exact within the mode. After each step h is evaluated; a design whose element signs no longer match its mode
had a switch inside the step. Its switching time is found by bisection on the *exact* intra-step
solution: the sub-step propagators ``E_j = expm(Â_m Δt/2^j)``, j = 0…J, come from one
scaling-and-squaring chain (order-5 Taylor at Δt/2^J, then ``D ← 2D + D²`` on ``D = E − I``, which
keeps full relative accuracy), so each bisection level is one exact matrix–vector product. The
switch is placed at the end of the first sub-interval of length ``Δt/2^J`` (≤ ``event_tol``)
whose end violates the mode; there the mode is recomputed from the signs of h and the step
continues exactly in the new mode (further switches in the same step are found the same way).
Road-velocity jumps at samples can also switch a mode; that switch is exact at the sample.

Limits, stated: a switch and its reversal within one sub-interval tested (a graze shorter than the
step Δt that leaves the sign unchanged at the step end) is not seen; the switching time is known
to within ``event_tolerance`` = Δt/2^J; each element's force vanishes at its switch, so placing the
switch late by δ changes the state by O(δ²).

Designs are vectorised: all designs take the full step together (a Python loop over samples); only
designs with a switch in a step enter the bisection, together. ``benchmarks/bench_simulate.py``
reports its speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, check_nonnegative, check_positive
from ..models.network import Network, Output
from ..models.nonsmooth import NonSmooth, Unilateral, quarter_elements, vehicle_elements
from .engine import SimulationResult, check_time_grid, output_map, road_velocity

if TYPE_CHECKING:
    from ..models.quarter import QuarterCar
    from ..models.vehicle import VehicleSpec
    from ..road.profiles import RoadProfile
    from .vehicle_run import VehicleRun

__all__ = ["DEFAULT_EVENT_TOL", "NonSmoothResult", "simulate_nonsmooth", "simulate_quarter_nonsmooth", "simulate_vehicle_nonsmooth"]

Array = NDArray[np.float64]
DEFAULT_EVENT_TOL = 1e-9  # s: switching times are located to within this (rounded down to Δt/2^J)
_TAYLOR_NORM = 1e-3  # ‖Â·Δt/2^J‖₁ at most this, so the order-5 Taylor term left out is < 1e-21
_BLOCK = 256  # samples per output flush


@dataclass(frozen=True)
class NonSmoothResult:
    """A non-smooth run: the traces (same outputs, names and units as the linear run) and the elements.

    Attributes (batch shape ``B`` in front, ``e`` elements)
    ----------
    result : the :class:`~mounttune.simulate.engine.SimulationResult` of the non-smooth model.
        Accelerations include the element forces, ``contact_force*`` equal the static load while
        the wheel is airborne (zero tyre force), ``body_force``/``mount_force`` include stop forces.
    elements, kinds, corners : per element its name, kind and corner.
    active_time : (B + (e,)) seconds each element was active (airborne, on its stop), to within
        ``event_tolerance`` per switch.
    engagements : (B + (e,)) number of times each element switched on (lift-offs, stop contacts),
        an element active at t = 0 included.
    first_on : (B + (e,)) time (s) it first switched on, NaN if never.
    peak_force : (B + (e,)) max over samples in the statistics window of the element's force gain·h
        (N; for lift-off the tension the linear tyre would have carried).
    event_design, event_element, event_time, event_on : every switch, in time order per design:
        flat design index, element index, time (s, the end of the sub-interval in which h changed
        sign), True for on.
    event_tolerance : Δt/2^J (s), the width of the sub-interval that locates a switch.
    states : (B + (2n, T)) the states ``[q − G x0, q̇]`` (m, m/s) if kept, else None.
    """

    result: SimulationResult
    elements: tuple[str, ...]
    kinds: tuple[str, ...]
    corners: tuple[str, ...]
    active_time: Array
    engagements: NDArray[np.int64]
    first_on: Array
    peak_force: Array
    event_design: NDArray[np.int64]
    event_element: NDArray[np.int64]
    event_time: Array
    event_on: NDArray[np.bool_]
    event_tolerance: float
    states: Array | None = field(default=None, repr=False)

    def element_index(self, name: str) -> int:
        return self.elements.index(name)

    def switch_times(self, element: str, design: int = 0, on: bool | None = None) -> Array:
        """Switching times (s) of ``element`` for flat design index ``design`` (on, off or both)."""
        sel = (self.event_design == design) & (self.event_element == self.element_index(element))
        if on is not None:
            sel &= self.event_on == on
        return self.event_time[sel]


def _chain(a_hat: Array, dt: float, levels: int, keep: bool = True) -> Array:
    """Exact sub-step propagators ``E[:, j] = expm(Â·dt/2^j)``, j = 0…levels; a_hat (m, N, N).

    Scaling and squaring on ``D = E − I``: an order-5 Taylor polynomial at ``dt/2^levels`` (where
    ‖Â·dt/2^levels‖₁ ≤ 1e-3, so the first term left out is < 1e-17 relative), then
    ``D ← 2D + D·D`` per level, which keeps the full relative accuracy of the small D (squaring
    E = I + D directly would lose it). With ``keep=False`` only E[:, 0] = expm(Â·dt) is returned,
    shape (m, N, N). It agrees with ``scipy.linalg.expm`` to ~1e-16 relative (tests/test_nonsmooth.py).
    """
    m, nn, _ = a_hat.shape
    eye = np.eye(nn)
    x = a_hat * (dt / 2.0**levels)
    d = x @ (eye + x @ (eye / 2 + x @ (eye / 6 + x @ (eye / 24 + x / 120))))  # e^X − I, order 5
    if not keep:
        for _ in range(levels):
            d = 2.0 * d + d @ d
        return np.asarray(d + eye)
    out = np.empty((m, levels + 1, nn, nn))
    out[:, levels] = d
    for j in range(levels, 0, -1):
        d = 2.0 * d + d @ d
        out[:, j - 1] = d
    out += eye
    return out


def _mv(mats: Array, vecs: Array) -> Array:
    """Batched matrix–vector product (m, N, N) × (m, N) → (m, N)."""
    return np.asarray((mats @ vecs[:, :, None])[:, :, 0])


def simulate_nonsmooth(
    net: Network,
    outputs: Sequence[Output],
    elements: Sequence[Unilateral],
    t: ArrayLike,
    road: ArrayLike,
    *,
    x_init: ArrayLike | None = None,
    event_tol: float = DEFAULT_EVENT_TOL,
    t_from: float = 0.0,
    keep_traces: bool = True,
    keep_states: bool = False,
) -> NonSmoothResult:
    """Exact response of a batch of piecewise-linear cars to piecewise-linear road displacements.

    Parameters
    ----------
    net, outputs : the linear network and its outputs (as for :func:`~mounttune.simulate.engine.simulate_network`).
    elements : the one-sided elements (:func:`~mounttune.models.nonsmooth.quarter_elements`,
        :func:`~mounttune.models.nonsmooth.vehicle_elements`); none gives the linear response.
    t : uniform sample times (s), shape (T,).
    road : road heights (m), shape (r, T), shared by all designs.
    x_init : initial states ``[q − G x0, q̇]`` (m, m/s), shape (2n,) or ``B + (2n,)``; default the
        static position at rest on ``road[:, 0]`` (zeros).
    event_tol : switching-time tolerance (s); the bisection resolves Δt/2^J ≤ event_tol.
    t_from : start of the statistics window (s).
    keep_traces, keep_states : keep the output traces (``B × p × T``) / the states (``B × 2n × T``).

    Returns
    -------
    NonSmoothResult
    """
    t, dt = check_time_grid(t)
    event_tol = check_positive("event_tol", event_tol, "s")
    check_nonnegative("t_from", t_from, "s")
    road = np.asarray(road, dtype=float)
    r = len(net.inputs)
    nt = t.size
    if road.shape != (r, nt):
        raise InputError("road", road.shape, f"have shape (inputs={r}, samples={nt})")
    if not np.all(np.isfinite(road)):
        raise InputError("road", "non-finite values", "be finite (m)")
    window = t >= t_from - 1e-12 * max(1.0, abs(t_from))
    if not np.any(window):
        raise InputError("t_from", t_from, f"be at most the last sample time {t[-1]:g} s")
    ss = net.state_space(outputs)
    omap = output_map(net, outputs, ss)
    n = len(net.names)
    shapes = [ss.A.shape[:-2]] + [el.hc.shape for el in elements]
    batch = np.broadcast_shapes(*shapes)
    nd = int(np.prod(batch)) if batch else 1
    ne, p = len(elements), len(omap.names)
    nx = 2 * n
    N = nx + 2 * r + 1
    X0, U = slice(nx, nx + r), slice(nx + r, nx + 2 * r)

    def flat(a: Array, tail: tuple[int, ...]) -> Array:
        return np.broadcast_to(np.asarray(a, dtype=float), batch + tail).reshape((nd,) + tail)

    a = flat(ss.A, (nx, nx))
    b = flat(ss.B, (nx, r))
    g = -b[:, :n, :]  # quasi-static gain G (Network.state_space stores B[:n] = −G)
    minv = np.linalg.inv(flat(net.matrices()["M"], (n, n)))
    a0 = np.zeros((nd, N, N))
    a0[:, :nx, :nx] = a
    a0[:, :nx, U] = b
    a0[:, X0, U] = np.eye(r)
    hmat = np.zeros((nd, ne, N))
    fmat = np.zeros((nd, N, ne))
    gains = np.zeros((nd, ne))
    for i, el in enumerate(elements):
        hq = flat(el.hq, (n,))
        hmat[:, i, :n] = hq
        hmat[:, i, n:nx] = flat(el.hv, (n,))
        hmat[:, i, X0] = np.einsum("dn,dnr->dr", hq, g) + flat(el.h0, (r,))
        hmat[:, i, U] = flat(el.hu, (r,))
        hmat[:, i, -1] = flat(el.hc, ())
        fmat[:, n:nx, i] = np.einsum("dij,dj->di", minv, flat(el.force, (n,)))
        gains[:, i] = flat(el.gain, ())
    # outputs: y = Cfull ξ + Wel (s ⊙ h), then the held rows
    cfull = np.zeros((nd, p, N))
    cfull[:, :, :nx] = flat(omap.C, (p, nx))
    cfull[:, :, X0] = flat(omap.E, (p, r))
    cfull[:, :, U] = flat(omap.D, (p, r))
    shape0 = ss.A.shape[:-2]
    zero_a, zero_b = np.zeros(shape0 + (nx, nx)), np.zeros(shape0 + (nx, r))
    probe = zero_a.copy()
    probe[..., n:, n:] = np.eye(n)
    c_plain = net.output_matrices(outputs, zero_a, zero_b)[0]
    c_probe = net.output_matrices(outputs, probe, zero_b)[0]
    pick = flat((c_probe - c_plain)[..., n:], (p, n))  # acceleration pick-off of each output
    wel = np.einsum("dpn,dnk->dpk", pick, fmat[:, n:nx, :])
    holds: list[tuple[int, int, Array]] = []
    for i, el in enumerate(elements):
        for name, sign in el.adds:
            wel[:, omap.names.index(name), i] += sign * gains[:, i]
        for name, value in el.holds:
            holds.append((omap.names.index(name), i, flat(value, ())))
    # levels of the bisection chain: resolution and Taylor accuracy
    bound = np.abs(a0).sum(axis=1).max() + (np.abs(fmat).sum(axis=1)[:, None, :] * np.abs(hmat).transpose(0, 2, 1)).sum(axis=-1).max()
    levels = max(1, math.ceil(math.log2(dt / event_tol)), math.ceil(math.log2(max(bound * dt / _TAYLOR_NORM, 1.0))))
    unit = dt / 2.0**levels

    u = road_velocity(t, road)
    xi = np.zeros((nd, N))
    if x_init is not None:
        xi[:, :nx] = flat(np.asarray(x_init, dtype=float), (nx,))
    xi[:, -1] = 1.0

    def mode_matrix(idx: NDArray[np.intp], s: NDArray[np.bool_]) -> Array:
        return np.asarray(a0[idx] + fmat[idx] @ (s[:, :, None] * hmat[idx]))

    def h_of(idx: NDArray[np.intp] | slice, state: Array) -> Array:
        return _mv(hmat[idx], state)

    ev_d: list[NDArray[np.int64]] = []
    ev_e: list[NDArray[np.int64]] = []
    ev_t: list[Array] = []
    ev_on: list[NDArray[np.bool_]] = []
    engagements = np.zeros((nd, ne), dtype=np.int64)
    first_on = np.full((nd, ne), np.nan)
    active_time = np.zeros((nd, ne))

    def record(idx: NDArray[np.intp], old: NDArray[np.bool_], new: NDArray[np.bool_], times: Array) -> None:
        dd, ee = np.nonzero(old != new)
        if dd.size == 0:
            return
        on = new[dd, ee]
        gd = idx[dd]
        ev_d.append(gd.astype(np.int64))
        ev_e.append(ee.astype(np.int64))
        ev_t.append(np.asarray(times)[dd])
        ev_on.append(on)
        np.add.at(engagements, (gd[on], ee[on]), 1)
        fresh = on & np.isnan(first_on[gd, ee])
        first_on[gd[fresh], ee[fresh]] = np.asarray(times)[dd][fresh]

    def set_road(k: int) -> None:
        xi[:, X0] = road[:, k]
        xi[:, U] = u[:, k]

    everyone = np.arange(nd)
    set_road(0)
    mode = h_of(slice(None), xi) > 0
    record(everyone, np.zeros_like(mode), mode, np.full(nd, t[0]))
    phi = _chain(mode_matrix(everyone, mode), dt, levels, keep=False)

    def locate(idx: NDArray[np.intp], k: int) -> None:
        """Advance designs ``idx`` over step k with switches inside it (see the module docstring)."""
        m = idx.size
        total = 1 << levels
        pos = np.zeros(m, dtype=np.int64)
        state = xi[idx].copy()
        s = mode[idx].copy()
        chain = _chain(mode_matrix(idx, s), dt, levels)
        while True:
            live = np.flatnonzero(pos < total)
            if live.size == 0:
                break
            p0 = pos[live]
            low = p0 & -p0
            level = np.where(p0 == 0, 0, levels - np.log2(np.maximum(low, 1)).astype(np.int64))
            nxt = _mv(chain[live, level], state[live])
            bad = np.any((h_of(idx[live], nxt) > 0) != s[live], axis=1)
            good = live[~bad]
            size = (1 << (levels - level[~bad])).astype(np.int64)
            state[good] = nxt[~bad]
            active_time[idx[good]] += s[good] * (size * unit)[:, None]
            pos[good] += size
            if not np.any(bad):
                continue
            bi = live[bad]
            lo, hi = state[bi].copy(), nxt[bad].copy()
            lev = level[bad].copy()
            lo_pos = pos[bi].copy()
            while np.any(lev < levels):
                w = np.flatnonzero(lev < levels)
                lev[w] += 1
                mid = _mv(chain[bi[w], lev[w]], lo[w])
                ok = ~np.any((h_of(idx[bi[w]], mid) > 0) != s[bi[w]], axis=1)
                lo[w[ok]] = mid[ok]
                lo_pos[w[ok]] += (1 << (levels - lev[w[ok]])).astype(np.int64)
                hi[w[~ok]] = mid[~ok]
            new_pos = lo_pos + 1
            active_time[idx[bi]] += s[bi] * ((new_pos - pos[bi]) * unit)[:, None]
            pos[bi] = new_pos
            state[bi] = hi
            new_s = h_of(idx[bi], hi) > 0
            record(idx[bi], s[bi], new_s, t[k] + new_pos * unit)
            s[bi] = new_s
            chain[bi] = _chain(mode_matrix(idx[bi], new_s), dt, levels)
        xi[idx] = state
        changed = np.any(s != mode[idx], axis=1)
        mode[idx] = s
        if np.any(changed):
            phi[idx[changed]] = chain[changed, 0]

    peak = np.zeros((nd, p))
    sumsq = np.zeros((nd, p))
    peak_force = np.zeros((nd, ne))
    count = 0
    traces = np.full((nd, p, nt), np.nan) if keep_traces else None
    states = np.full((nd, nx, nt), np.nan) if keep_states else None
    buf_xi = np.empty((nd, _BLOCK, N))
    buf_s = np.empty((nd, _BLOCK, ne), dtype=bool)

    def flush(k0: int, kn: int) -> None:
        nonlocal count
        xb, sb = buf_xi[:, :kn], buf_s[:, :kn]
        xt = xb.transpose(0, 2, 1)  # (nd, N, kn)
        active = sb.transpose(0, 2, 1)  # (nd, e, kn)
        fe = (hmat @ xt) * active
        y = cfull @ xt + wel @ fe
        for row, el, value in holds:
            y[:, row, :] = np.where(active[:, el], value[:, None], y[:, row, :])
        win = window[k0 : k0 + kn]
        if np.any(win):
            yw = y if win.all() else y[:, :, win]
            peak[:] = np.maximum(peak, np.maximum(yw.max(axis=-1), -yw.min(axis=-1)))
            sumsq[:] += np.einsum("dpt,dpt->dp", yw, yw)
            count += int(win.sum())
            if ne:
                fw = fe if win.all() else fe[:, :, win]
                peak_force[:] = np.maximum(peak_force, np.abs(gains) * fw.max(axis=-1))
        if traces is not None:
            traces[:, :, k0 : k0 + kn] = y
        if states is not None:
            states[:, :, k0 : k0 + kn] = xb[:, :, :nx].transpose(0, 2, 1)

    k0 = 0
    with np.errstate(all="ignore"):
        for k in range(nt):
            if k:
                set_road(k)
                want = h_of(slice(None), xi) > 0
                jumped = np.flatnonzero(np.any(want != mode, axis=1))
                if jumped.size:  # a road-velocity jump at the sample switched a mode
                    record(jumped, mode[jumped], want[jumped], np.full(jumped.size, t[k]))
                    mode[jumped] = want[jumped]
                    phi[jumped] = _chain(mode_matrix(jumped, want[jumped]), dt, levels, keep=False)
            j = k - k0
            buf_xi[:, j] = xi
            buf_s[:, j] = mode
            if j + 1 == _BLOCK or k == nt - 1:
                flush(k0, j + 1)
                k0 = k + 1
            if k == nt - 1:
                break
            nxt = _mv(phi, xi)
            bad = np.flatnonzero(np.any((h_of(slice(None), nxt) > 0) != mode, axis=1)) if ne else np.zeros(0, np.intp)
            if bad.size:
                keep = np.ones(nd, dtype=bool)
                keep[bad] = False
                active_time[keep] += mode[keep] * dt
                xi[keep] = nxt[keep]
                locate(bad, k)
            else:
                active_time += mode * dt
                xi[:] = nxt
    rms = np.sqrt(sumsq / max(count, 1))
    if ev_t:
        order = np.lexsort((np.concatenate(ev_t), np.concatenate(ev_d)))
        ed, ee = np.concatenate(ev_d)[order], np.concatenate(ev_e)[order]
        et, eo = np.concatenate(ev_t)[order], np.concatenate(ev_on)[order]
    else:
        ed, ee, et, eo = (np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), np.zeros(0, bool))
    finite = np.all(np.isfinite(peak), axis=-1)
    res = SimulationResult(
        t=t,
        road=road,
        inputs=tuple(net.inputs),
        names=omap.names,
        units=omap.units,
        peak=np.where(finite[:, None], peak, np.nan).reshape(batch + (p,)),
        rms=np.where(finite[:, None], rms, np.nan).reshape(batch + (p,)),
        stable=finite.reshape(batch),
        t_from=float(t_from),
        traces=None if traces is None else traces.reshape(batch + (p, nt)),
    )
    return NonSmoothResult(
        result=res,
        elements=tuple(el.name for el in elements),
        kinds=tuple(el.kind for el in elements),
        corners=tuple(el.corner for el in elements),
        active_time=active_time.reshape(batch + (ne,)),
        engagements=engagements.reshape(batch + (ne,)),
        first_on=first_on.reshape(batch + (ne,)),
        peak_force=peak_force.reshape(batch + (ne,)),
        event_design=ed,
        event_element=ee,
        event_time=et,
        event_on=eo,
        event_tolerance=unit,
        states=None if states is None else states.reshape(batch + (nx, nt)),
    )


def simulate_quarter_nonsmooth(
    car: "QuarterCar", ns: NonSmooth, t: ArrayLike, road: ArrayLike, **kwargs: object
) -> NonSmoothResult:
    """:func:`simulate_nonsmooth` for a quarter car; ``road`` (T,) or (1, T) in m."""
    net = car.network()
    outs = car.outputs(net)
    els = quarter_elements(car, ns, net, {o.name for o in outs})
    return simulate_nonsmooth(net, outs, els, t, np.atleast_2d(np.asarray(road, dtype=float)), **kwargs)  # type: ignore[arg-type]


def simulate_vehicle_nonsmooth(
    spec: "VehicleSpec",
    motor: str,
    road: "RoadProfile",
    speed: float,
    ns: NonSmooth,
    duration: float | None = None,
    dt: float = 1e-3,
    *,
    t_from: float = 0.0,
    keep_traces: bool = True,
    event_tol: float = DEFAULT_EVENT_TOL,
) -> tuple["VehicleRun", NonSmoothResult]:
    """As :func:`~mounttune.simulate.vehicle_run.simulate_vehicle` with the elements of ``ns`` on.

    Returns the :class:`~mounttune.simulate.vehicle_run.VehicleRun` (its ``result`` the non-smooth
    traces, so reports and figures take it unchanged) and the :class:`NonSmoothResult`.
    """
    from .vehicle_run import VehicleRun, road_samples

    t, heights = road_samples(spec, road, speed, duration, dt)
    net = spec.network(motor)
    outs = spec.outputs(motor, net)
    els = vehicle_elements(spec, motor, ns, net, {o.name for o in outs})
    nres = simulate_nonsmooth(net, outs, els, t, heights, t_from=t_from, keep_traces=keep_traces, event_tol=event_tol)
    return VehicleRun(spec, motor, road, float(speed), nres.result), nres
