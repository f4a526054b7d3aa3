"""Transient events (the seed's jump, a pothole, any road profile) as batched metrics of a quarter car.

An :class:`Event` is one road crossed at one speed with the non-smooth elements of
:mod:`mounttune.models.nonsmooth` on (tyre lift-off, bump/rebound stops, the motor's end-stops at the
study's rattle space). :func:`event_metrics` runs the exact piecewise-linear engine
(:func:`mounttune.simulate.nonsmooth.simulate_nonsmooth`) once for every design of a batched
:class:`~mounttune.models.quarter.QuarterCar` and returns the quantities of :data:`EVENT_QUANTITIES`
per design.

**What is exact.** The road is the profile sampled every ``dt`` and held linearly between samples
(first-order hold, as everywhere in :mod:`mounttune.simulate`); for that road the engine is exact at
the samples (matrix exponentials within each contact/stop mode, switching times by bisection on the
exact solution to within ``event_tolerance``). The quantities are then:

* *peaks* (``peak_*``, ``end_stop_force``): maxima over the samples of the run. Between samples a
  response can rise a little higher, by about ``(ω·dt)²/8`` of its amplitude for a component of
  angular frequency ω (0.08 % for a 13 Hz wheel hop at dt = 1 ms): the sampling's error, not the
  engine's.
* ``airborne_time``: the time with the tyre off the road from the located switching times (not
  counted in samples), to within the engine's ``event_tolerance`` (≤ ``event_tol`` = 1e-8 s) per
  lift-off and per landing.

How far the defaults (dt = 1 ms) are from the continuous-time peaks and from the *smooth* road
(seed-low car, k3/c3 = 8000/250, 32000/1000, 128000/4000 N/m, N·s/m; solve_ivp on a 20× finer grid,
``tests/test_events.py::test_sampling_error_of_the_defaults``):

* the seed's jump (linear ramps: the held road is the road): sampled peaks below the continuous
  ones by at most 0.07 % (rattle), 0.2 % for the end-stop force (a difference beyond the rattle
  space, so the relative error grows), airborne time within 2e-9 s;
* a 50 mm × 0.6 m pothole at 15 m/s: sampled peaks below the continuous ones by at most 0.5 %
  (contact force); against the smooth (1 − cos) road and continuous peaks together the end-stop
  force differs by up to 1.5 %, the other peaks by ≤ 0.25 %, the airborne time by 0.07 % (1e-5 s).

Both shrink as dt² with a smaller ``dt``.

At a sample where the road's slope changes, the tyre damper's force c1·(ẋ1 − ẋ0) uses the slope of
the step that starts there (the engine's right limit).

``tests/test_events.py`` checks every quantity against equations of motion written out in the test
and integrated by ``scipy.integrate.solve_ivp`` with events.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, check_choice, check_positive
from ..models.nonsmooth import NonSmooth, quarter_elements
from ..models.quarter import MOTOR_POSITIONS, QuarterCar
from ..road.profiles import RoadProfile, check_step
from .nonsmooth import simulate_nonsmooth

__all__ = [
    "DECAY_S",
    "DEFAULT_DT",
    "EVENT_DESCRIPTIONS",
    "EVENT_QUANTITIES",
    "EVENT_TOL",
    "MOTOR_QUANTITIES",
    "STEP_FRACTION",
    "Event",
    "event_metrics",
]

Array = NDArray[np.float64]

EVENT_QUANTITIES: dict[str, str] = {
    "peak_motor_rattle": "m",
    "end_stop_force": "N",
    "airborne_time": "s",
    "peak_contact_force": "N",
    "peak_body_accel": "m/s²",
}
"""The quantities of :func:`event_metrics`, name → SI unit."""

EVENT_DESCRIPTIONS: dict[str, str] = {
    "peak_motor_rattle": "peak motor travel on the hub from its static position, max |x3 − x1| over the samples",
    "end_stop_force": "peak force in the motor's end-stops, max over the samples of "
    "rattle_stop_rate·k3·(|x3 − x1| − rattle_space) while beyond the rattle space; 0 if never beyond it at a sample",
    "airborne_time": "total time the tyre is off the road (its force k1·δ + c1·δ̇ would be tensile), "
    "from the located switching times",
    "peak_contact_force": "peak dynamic tyre force, max |F_tyre − W| over the samples: the tyre's spring and "
    "damper force minus the static wheel load W; W itself while airborne",
    "peak_body_accel": "peak body acceleration, max |ẍ2| over the samples (gravity not included)",
}
"""One line per quantity of :data:`EVENT_QUANTITIES`, for tables and reports."""

MOTOR_QUANTITIES: tuple[str, ...] = ("peak_motor_rattle", "end_stop_force")
"""The quantities of the suspended motor: NaN for the integral and detached motors."""

DEFAULT_DT = 1e-3
"""The event's largest sample step (s): the package's usual 1 kHz."""

STEP_FRACTION = 4
"""The default step is at most the road's own largest step (:meth:`RoadProfile.max_step`, 10 samples
per period of its shortest feature) divided by this, i.e. 40 samples over the feature: the linear hold
of a (1 − cos) pothole then stays within 0.15 % of its depth."""

DECAY_S = 1.0
"""Seconds simulated after the road's last change (the event has passed the wheel), by default.

About one period of the slowest mode, the body's bounce (1.06 Hz for the seed-low car): after the
event the response is a free decay, whose largest excursions follow the last road input within the
first half period. Checked, not assumed: for 1000 seed-low designs (k3 2e3–1e6 N/m, c3 20–2e4 N·s/m,
log-spaced, shuffled) on the seed's jump and on a 50 mm × 0.6 m pothole at 15 m/s, run 4 s longer,
every peak was reached within 0.12 s after the road's last change and every lift-off and landing
within 0.04 s; only very soft, lightly damped mounts (k3 <= 6.2 kN/m with c3 <= 85 N·s/m, 21 of
the 1000, jump only) still touched their end-stops after 1 s, below their first peak.
``tests/test_events.py`` checks that a run 3 s longer changes no quantity of its designs. The cost is
per sample for every design, so a longer tail is not free (1000 samples at 1 ms).
"""

EVENT_TOL = 1e-8
"""The event's default switching-time tolerance (s): the engine's resolution Δt/2^J is at most this
(7.6e-9 s at dt = 1 ms; stiff designs get 3.8e-9 s from the engine's own accuracy rule), so an airborne
time with a few lift-offs is good to ~1e-7 s; a switch placed late by δ moves the state by O(δ²) only,
since each element's force vanishes at its switch."""

_CHUNK = 10_000  # designs per engine run: the engine's per-sample overhead favours one large run;
# its buffers take ~60 kB per design (0.6 GB at 10 000)
_NEEDS: dict[str, str] = {  # quantity → the engine output it needs ("" for none)
    "peak_motor_rattle": "motor_rattle",
    "end_stop_force": "",
    "airborne_time": "",
    "peak_contact_force": "contact_force_total",
    "peak_body_accel": "body_accel",
}


@dataclass(frozen=True)
class Event:
    """A transient event: one road crossed at one speed, with the non-smooth elements on.

    Attributes
    ----------
    name : str
        The event's name (non-empty), e.g. ``"jump"`` or ``"pothole"``.
    road : RoadProfile
        The road (:mod:`mounttune.road.profiles`: :class:`~mounttune.road.profiles.Jump`,
        :class:`~mounttune.road.profiles.Pothole`, …). A quarter car takes its front-left track,
        ``road.wheel_inputs(t, speed, 0.0)[0]``.
    speed : float
        Driving speed (m/s, > 0). (The jump is given in time and does not depend on it.)
    duration : float or None
        Simulated time (s) on the road's clock, from t = 0. None (default): until :data:`DECAY_S`
        = 1 s after the road's last change within its ``default_duration`` — the event and its
        decay; a road that is still changing at the end of its default duration (a sine, an ISO
        road) runs for that default duration.
    dt : float or None
        Sample step (s). None (default): ``min(DEFAULT_DT, road.max_step(speed)[0] / STEP_FRACTION)``,
        1 ms for the seed's jump; a given ``dt`` must resolve the road
        (:func:`~mounttune.road.profiles.check_step`).
    nonsmooth : NonSmooth
        The one-sided elements (:class:`~mounttune.models.nonsmooth.NonSmooth`); default all on:
        lift-off, bump/rebound stops at ±0.08 m and motor end-stops at ±0.015 m (the default
        study's rattle space). A study passes its own rattle space here.
    event_tol : float
        Switching-time tolerance of the engine (s, > 0), default :data:`EVENT_TOL` = 1e-8 s: the
        airborne time is then within ~1e-7 s for a few lift-offs. (The engine's resolution is
        ``dt/2^J`` <= event_tol; the engine's own default, 1e-9 s, costs ~7 % more time here for
        nothing the quantities show.)

    The simulated window starts at the sample before the road first leaves its initial height:
    until then the car rests in its static position, so the shortened run is the same run (the
    seed's jump simulates 6.00–7.55 s). :meth:`samples` gives its times and heights.

    Examples
    --------
    >>> from mounttune.road.profiles import Jump, Pothole
    >>> jump = Event("jump", Jump(), speed=20.0)
    >>> t, h = jump.samples()
    >>> float(t[0]), float(t[-1]), t.size, jump.step
    (6.0, 7.55, 1551, 0.001)
    >>> hole = Event("pothole", Pothole(depth=0.05, length=0.6), speed=15.0)
    >>> t, h = hole.samples()
    >>> round(float(t[0]), 6), round(float(t[-1]), 6), round(float(h.min()), 6)
    (0.066, 1.107, -0.049966)
    """

    name: str
    road: RoadProfile
    speed: float
    duration: float | None = None
    dt: float | None = None
    nonsmooth: NonSmooth = field(default_factory=NonSmooth)
    event_tol: float = EVENT_TOL

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InputError("event name", self.name, "be a non-empty string")
        where = f"event {self.name}"
        for attr in ("wheel_inputs", "max_step", "default_duration", "description"):
            if not hasattr(self.road, attr):
                raise InputError(f"{where} road", self.road, "be a road profile (mounttune.road.profiles)")
        if not isinstance(self.nonsmooth, NonSmooth):
            raise InputError(f"{where} nonsmooth", self.nonsmooth, "be a NonSmooth (mounttune.models.nonsmooth)")
        check_positive(f"{where} speed", self.speed, "m/s")
        if self.duration is not None:
            check_positive(f"{where} duration", self.duration, "s")
        if self.dt is not None:
            check_positive(f"{where} dt", self.dt, "s")
            check_step(self.road, self.speed, self.dt)
        check_positive(f"{where} event_tol", self.event_tol, "s")
        _ = self._grid  # sample the road now: a bad road fails at the edge

    @property
    def step(self) -> float:
        """The sample step in use (s): ``dt``, or the default (see the class docstring)."""
        if self.dt is not None:
            return float(self.dt)
        return min(DEFAULT_DT, self.road.max_step(self.speed)[0] / STEP_FRACTION)

    def _heights(self, t: Array) -> Array:
        h = np.asarray(self.road.wheel_inputs(t, self.speed, 0.0), dtype=float)[0]
        if not np.all(np.isfinite(h)):
            raise InputError(f"event {self.name} road", self.road.description, "give finite heights (m)")
        return h

    @cached_property
    def _grid(self) -> tuple[Array, Array]:
        dt = self.step
        if self.duration is not None:
            total = max(round(self.duration / dt), 1)
        else:
            horizon = float(self.road.default_duration(self.speed, 0.0))
            n_h = max(round(horizon / dt), 1)
            h = self._heights(np.arange(n_h + 1, dtype=np.float64) * dt)
            changes = np.flatnonzero(np.diff(h) != 0.0)
            last = int(changes[-1]) + 1 if changes.size else 0  # the first sample at the final height
            total = n_h if last >= n_h else last + max(round(DECAY_S / dt), 1)
        t: Array = np.arange(total + 1, dtype=np.float64) * dt
        h = self._heights(t)
        moved = np.flatnonzero(h != h[0])
        k0 = max(int(moved[0]) - 1, 0) if moved.size else total - 1
        return t[k0:], h[k0:]

    def samples(self) -> tuple[Array, Array]:
        """The run's sample times (s, shape (T,)) and road heights under the wheel (m, shape (T,))."""
        t, h = self._grid
        return t.copy(), h.copy()

    def describe(self) -> dict[str, Any]:
        """The event as plain JSON values (SI units)."""
        t, _ = self._grid
        return {
            "name": self.name,
            "road": self.road.description,
            "speed_m_s": float(self.speed),
            "dt_s": self.step,
            "simulated_from_s": float(t[0]),
            "simulated_to_s": float(t[-1]),
            "samples": int(t.size),
            "event_tol_s": float(self.event_tol),
            "nonlinear": self.nonsmooth.describe(),
        }


def _quantity_names(quantities: Sequence[str] | str | None) -> list[str]:
    if quantities is None:
        return list(EVENT_QUANTITIES)
    names = [quantities] if isinstance(quantities, str) else list(quantities)
    for name in names:
        check_choice("event quantity", name, tuple(EVENT_QUANTITIES))
    return list(dict.fromkeys(names))


_PARAMETERS = ("m1", "m2", "m3", "k1", "c1", "k2", "c2", "k3", "c3", "b3")


def _batch_shape(car: QuarterCar) -> tuple[int, ...]:
    """The broadcast shape of every parameter of ``car``, used by its structure or not."""
    return tuple(np.broadcast_shapes(*(np.shape(getattr(car, n)) for n in _PARAMETERS if getattr(car, n) is not None)))


def _screen(net: Any, nd: int) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(valid, stable) per design of a 1-D batch: finite linear model, no growing mode about the static position."""
    ss = net.state_space([])
    nx = ss.A.shape[-1]
    a = np.broadcast_to(ss.A, (nd, nx, nx))
    b = np.broadcast_to(ss.B, (nd,) + ss.B.shape[-2:])
    valid = np.all(np.isfinite(a), axis=(1, 2)) & np.all(np.isfinite(b), axis=(1, 2))
    stable = np.zeros(nd, dtype=bool)
    if np.any(valid):
        lam = np.linalg.eigvals(a[valid])
        # marginal designs (no damping at all) keep Re λ ≈ 0 to round-off and stay bounded: they run
        stable[valid] = np.max(lam.real, axis=-1) <= 1e-9 * np.maximum(np.max(np.abs(lam), axis=-1), 1.0)
    return valid, stable


def _take(car: QuarterCar, idx: NDArray[np.intp], batch: tuple[int, ...]) -> QuarterCar:
    """The designs ``idx`` (flat indices) of ``car`` as a car with 1-D parameter arrays."""
    changes: dict[str, Any] = {}
    for name in _PARAMETERS:
        value = getattr(car, name)
        if value is None:
            continue
        changes[name] = np.broadcast_to(np.asarray(value, dtype=float), batch).reshape(-1)[idx]
    return car.with_(**changes)


def _run(car: QuarterCar, event: Event, names: list[str], t: Array, heights: Array) -> dict[str, Array]:
    """The quantities of a 1-D batch of valid, stable designs (one engine run)."""
    net = car.network()
    wanted = {_NEEDS[n] for n in names if _NEEDS[n]} | {"contact_force_total"}  # ≥ 1 output: overflow check
    outs = [o for o in car.outputs(net) if o.name in wanted]
    els = quarter_elements(car, event.nonsmooth, net, {o.name for o in outs})
    res = simulate_nonsmooth(net, outs, els, t, heights[None, :], event_tol=event.event_tol, keep_traces=False)
    peak = res.result.peak.reshape(-1, len(outs))
    m = peak.shape[0]
    kinds = [el.kind for el in els]
    out: dict[str, Array] = {}
    for name in names:
        if _NEEDS[name]:
            value = peak[:, [o.name for o in outs].index(_NEEDS[name])]
        elif name == "airborne_time":
            value = res.active_time.reshape(m, -1)[:, kinds.index("liftoff")] if "liftoff" in kinds else np.full(m, np.nan)
        else:  # end_stop_force
            stops = [i for i, k in enumerate(kinds) if k in ("rattle_down", "rattle_up")]
            force = res.peak_force.reshape(m, -1)
            value = np.maximum(np.max(force[:, stops], axis=1), 0.0) + 0.0 if stops else np.full(m, np.nan)
        out[name] = np.where(res.result.stable.reshape(-1), value, np.nan)
    return out


def event_metrics(car: QuarterCar, event: Event, quantities: Sequence[str] | None = None) -> dict[str, Array]:
    """The event's quantities for every design of a batched quarter car, by one non-smooth run.

    Parameters
    ----------
    car : QuarterCar
        The car; its parameters (SI units) may be arrays over designs of batch shape ``B``
        (``(n,)`` for n designs, ``()`` for one). Kelvin–Voigt or inerter-parallel mount (a
        layout with massless nodes has no engine, :class:`InputError`).
    event : Event
        The road, speed, time grid and non-smooth elements.
    quantities : sequence of str, optional
        Names from :data:`EVENT_QUANTITIES`; default all of them, in its order.

    Returns
    -------
    dict of str to ndarray
        Per quantity an array of shape ``B`` (float64) in the unit of :data:`EVENT_QUANTITIES`
        (m, N, s, N, m/s²; definitions in :data:`EVENT_DESCRIPTIONS` and the module docstring):

        * ``peak_motor_rattle`` (m): max |x3 − x1| over the samples, x the deviations from the
          static position; NaN for the integral and detached motors (:data:`MOTOR_QUANTITIES`).
        * ``end_stop_force`` (N): peak force in the motor's end-stops; 0 if the rattle never passed
          the rattle space at a sample; NaN for the 2-DOF motors or with the end-stops off.
        * ``airborne_time`` (s): total time with the tyre off the road; NaN with lift-off off.
        * ``peak_contact_force`` (N): max |F_tyre − W| over the samples, the *dynamic* tyre force
          (spring and damper) about the static wheel load W = (m1 + m2 + m3)·g — the deviation
          engineers quote for road holding (its ratio to W is the dynamic load coefficient; it is
          W while airborne). The total tyre force peaks at W + this in compression.
        * ``peak_body_accel`` (m/s²): max |ẍ2| over the samples, gravity not included.

        A design whose linear model is not finite (a NaN, inf or zero mass or stiffness) gives NaN
        for every quantity; an unstable one (a mode of the linear model about its static position
        grows: a negative stiffness or damping) gives +inf; a run that overflows gives NaN. The
        other designs of the batch are unaffected and no exception is raised for them.

    Raises
    ------
    InputError
        For an unknown quantity or motor, or a mount layout with massless nodes.

    Notes
    -----
    All designs run together through :func:`~mounttune.simulate.nonsmooth.simulate_nonsmooth`
    (vectorised over designs, in runs of at most 10 000 designs to bound memory); the cost is per
    sample and grows with the number of switches. ``benchmarks/bench_events.py`` reports it.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune.models.quarter import preset
    >>> from mounttune.road.profiles import Jump
    >>> car = preset("seed-low", "suspended", k3=np.array([16000.0, 32000.0, np.nan]))
    >>> out = event_metrics(car, Event("jump", Jump(), 20.0), ["airborne_time", "peak_motor_rattle"])
    >>> out["airborne_time"].round(4), out["peak_motor_rattle"].round(4)
    (array([0.0612, 0.0612,    nan]), array([0.0254, 0.0233,    nan]))
    """
    names = _quantity_names(quantities)
    check_choice("motor", car.motor, MOTOR_POSITIONS)
    if not isinstance(event, Event):
        raise InputError("event", event, "be an Event (mounttune.simulate.events)")
    batch = _batch_shape(car)
    nd = math.prod(batch)
    every = _take(car, np.arange(nd), batch)  # every parameter as a 1-D array over the designs
    net = every.network()
    if net.massless() or net.springless():
        layout = getattr(car.mount, "layout", "this network")
        raise InputError("mount", layout, "be a layout without massless nodes (kelvin-voigt, inerter-parallel) for event metrics")
    valid, stable = _screen(net, nd)
    flat = {name: np.full(nd, np.nan) for name in names}
    for name in names:
        flat[name][valid & ~stable] = np.inf
    run_names = names if car.motor == "suspended" else [n for n in names if n not in MOTOR_QUANTITIES]
    for name in set(names) - set(run_names):
        flat[name][:] = np.nan  # no motor on a mount
    good = np.flatnonzero(valid & stable)
    t, heights = event._grid
    for start in range(0, good.size if run_names else 0, _CHUNK):
        idx = good[start : start + _CHUNK]
        part = _run(_take(every, idx, (nd,)), event, run_names, t, heights)
        for name in run_names:
            flat[name][idx] = part[name]
    return {name: flat[name].reshape(batch) for name in names}
