"""Driving the whole vehicle over a road profile: the run, its result and its report summary."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError, check_nonnegative, check_positive
from ..metrics.comfort import comfort_reaction, vibration_total_value
from ..metrics.vehicle_rms import (
    COMFORT_OUTPUT,
    SEAT_AXES,
    WEIGHTED_OUTPUTS,
    weighted_system,
)
from ..road.profiles import check_step
from .engine import OutputMap, SimulationResult, output_map, simulate

if TYPE_CHECKING:
    from ..models.network import StateSpace
    from ..models.vehicle import VehicleSpec
    from ..road.profiles import RoadProfile

__all__ = ["GROUPED", "SEAT", "SEAT_WEIGHTED", "simulate_vehicle", "SINGLE", "summary", "VehicleRun"]



# ----- whole vehicle ----------------------------------------------------------------------------
GROUPED = ("wheel_accel", "body_accel", "contact_force", "contact_force_total", "suspension_travel", "motor_rattle")
SINGLE = ("cg_accel", "pitch", "roll", "pitch_accel", "roll_accel")
# a vehicle with a seat (VehicleSpec.seat): the occupant's vertical acceleration (m/s²) and the cushion's
# travel, occupant minus the body point under the seat (m)
SEAT = ("seat_accel", "seat_travel")
# and the ISO 2631-1 weighted accelerations of rms --vehicle --seat (Wk on seat_accel, We on pitch and roll
# acceleration): the same filters (metrics.comfort.weighting_state_space) appended to the car's state
SEAT_WEIGHTED: tuple[str, ...] = tuple(WEIGHTED_OUTPUTS)


@dataclass(frozen=True)
class VehicleRun:
    """One simulated configuration: the car, its motor position, the road and the result.

    Built by :func:`simulate_vehicle`.

    Attributes
    ----------
    spec : VehicleSpec
        The car (corner parameters scalars or arrays over a batch of designs, ...).
    motor : str
        Motor position: ``"integral"``, ``"detached"`` or ``"suspended"``.
    road : RoadProfile
        The road driven (:class:`Jump`, :class:`Sine`, :class:`RandomRoad`, :class:`MeasuredRoad`).
    speed : float
        Driving speed (m/s).
    result : SimulationResult
        Traces, peaks and RMS of every output of :meth:`VehicleSpec.outputs` (SI units), peak and
        RMS of shape ``batch + (outputs,)``.

    Examples
    --------
    >>> from mounttune import Sine, simulate_vehicle, vehicle_preset
    >>> run = simulate_vehicle(vehicle_preset("small-ev", "seed-low", "integral"), "integral", Sine(2.0), 20.0,
    ...                        duration=1.0, dt=0.005)
    >>> run.motor, run.speed, run.result.names[:3]
    ('integral', 20.0, ('cg_accel', 'pitch', 'roll'))
    """

    spec: "VehicleSpec"
    motor: str
    road: "RoadProfile"
    speed: float
    result: SimulationResult


def road_samples(
    spec: "VehicleSpec", road: "RoadProfile", speed: float, duration: float | None, dt: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sample times (s) and road heights under the four wheels (m) for a run, checked once.

    Parameters
    ----------
    spec : VehicleSpec
        The car (its wheelbase sets the rear wheels' delay).
    road : RoadProfile
        The road; ``duration`` defaults to its own.
    speed : float
        Speed (m/s).
    duration, dt : float
        Simulated time and step (s); ``dt`` must resolve the road (:func:`check_step`).

    Returns
    -------
    t : array (T,)
        Uniform sample times from 0 (s).
    heights : array (4, T)
        Road height under fl, fr, rl, rr (m).
    """
    check_positive("speed", speed, "m/s")
    dt = check_positive("dt", dt, "s")
    check_step(road, speed, dt)  # the one aliasing check: dt must resolve the road
    if duration is None:
        duration = road.default_duration(speed, spec.wheelbase)
    duration = check_positive("duration", duration, "s")
    steps = int(round(duration / dt))
    if steps < 2:
        raise InputError("duration", duration, f"be at least 2 time steps ({2 * dt:g} s)")
    if steps > 5_000_000:
        raise InputError("duration", duration, f"need at most 5e6 steps of {dt:g} s")
    t: NDArray[np.float64] = np.arange(steps + 1, dtype=np.float64) * dt
    return t, road.wheel_inputs(t, speed, spec.wheelbase)


def simulate_vehicle(
    spec: "VehicleSpec",
    motor: str,
    road: "RoadProfile",
    speed: float,
    duration: float | None = None,
    dt: float = 1e-3,
    *,
    t_from: float = 0.0,
    keep_traces: bool = True,
    outputs: Sequence[str] | None = None,
) -> VehicleRun:
    """Drive ``spec`` with its motor at ``motor`` over ``road`` at ``speed`` (m/s) for ``duration`` (s).

    Samples every ``dt`` (s, default 1 ms), which must resolve the road
    (``mounttune.road.profiles.check_step``: ≥ 10 samples per period of its highest frequency,
    else InputError); ``duration`` defaults to the road's own. The response
    is exact for the piecewise-linear interpolant of the sampled road (see the module docstring
    of ``mounttune.simulate.engine``).

    Parameters
    ----------
    spec : VehicleSpec
        The car; corner parameters scalars or arrays over a batch of designs (...).
    motor : str
        Motor position: ``"integral"``, ``"detached"`` or ``"suspended"``.
    road : RoadProfile
        The road (e.g. from :func:`parse_road`); heights (m) under fl, fr, rl, rr, the rear wheels
        one wheelbase behind.
    speed : float
        Driving speed (m/s, > 0).
    duration : float, optional
        Simulated time (s); the grid is ``round(duration/dt) + 1`` samples from t = 0 (2 to 5e6 steps).
        Default: the road's own (10 s for a jump, 5 s for a sine, 20 s for a random road, the
        profile's length for a measured one).
    dt : float
        Time step (s, default 1e-3).
    t_from : float
        Start of the peak/RMS window (s, >= 0; default 0).
    keep_traces : bool
        Keep the traces (``batch × outputs × samples`` floats) or only peak and RMS.
    outputs : sequence of str, optional
        Only these outputs (names as in ``result.names``; default every one). The state recursion
        is the same; fewer outputs cost fewer output products (a report's figure needs three of 29).

    Returns
    -------
    VehicleRun
        The run; ``result`` is a :class:`SimulationResult` with peak and RMS of shape
        ``batch + (outputs,)`` (SI units per ``result.units``), **exact** for the piecewise-linear
        road and the sampled trace; ``stable = False`` and NaN values for a design that is unstable or
        cannot be computed.

    Raises
    ------
    InputError
        If speed, dt or duration is not positive, dt does not resolve the road, the duration is
        under 2 or over 5e6 steps, t_from is negative or after the last sample, or ``motor`` is unknown.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import Sine, simulate_vehicle, vehicle_preset
    >>> spec = vehicle_preset("small-ev", "seed-low", "suspended", k3=np.array([20000.0, 40000.0]))
    >>> run = simulate_vehicle(spec, "suspended", Sine(10.0), 20.0, duration=0.5, keep_traces=False)
    >>> res = run.result
    >>> res.peak.shape, res.stable, res.t.shape  # 2 designs × 29 outputs; 501 samples of 1 ms
    ((2, 29), array([ True,  True]), (501,))
    >>> res.peak[:, res.index("motor_rattle_fl")].round(6)  # m
    array([0.005471, 0.005841])
    >>> simulate_vehicle(spec, "suspended", Sine(10.0), 20.0, dt=0.02)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: road must be resolved by the time step: dt = 0.02 s is above 0.01 s ...
    """
    check_nonnegative("t_from", t_from, "s")
    t, heights = road_samples(spec, road, speed, duration, dt)
    net, outs, ss = spec.state_space(motor)
    omap = output_map(net, outs, ss)
    if spec.seat is not None and (outputs is None or any(o in SEAT_WEIGHTED for o in outputs)):
        ss, omap = _with_weightings(ss, omap)
    if outputs is not None:
        omap = _only(omap, outputs)
    res = simulate(ss, omap, t, heights, t_from=t_from, keep_traces=keep_traces)
    return VehicleRun(spec, motor, road, float(speed), res)


def _only(omap: OutputMap, names: Sequence[str]) -> OutputMap:
    """The rows of ``omap`` for ``names``, in that order (InputError naming an unknown one)."""
    unknown = [n for n in names if n not in omap.names]
    if unknown:
        raise InputError("outputs", unknown[0], "be one of the car's outputs (" + ", ".join(omap.names) + ")")
    rows = [omap.names.index(n) for n in names]
    return OutputMap(omap.C[..., rows, :], omap.D[..., rows, :], omap.E[..., rows, :],
                     tuple(names), tuple(omap.units[i] for i in rows))


def _with_weightings(ss: "StateSpace", omap: OutputMap) -> tuple["StateSpace", OutputMap]:
    """The car with the ISO 2631-1 weighting filters of :data:`WEIGHTED_OUTPUTS` appended to its state
    (``vehicle_rms``'s construction), and the weighted outputs after the others.

    Driven by the car's own state and the road velocity, the filters are discretised exactly with it:
    the weighted traces are exact for the piecewise-linear road like every other output. The filters
    start at rest, as the car does; their sources are accelerations, which have no static part (E = 0).
    """
    from dataclasses import replace

    n0 = ss.A.shape[-1]
    a, b = ss.A, ss.B
    rows: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
    states = list(ss.states)
    for w, (src, weighting) in WEIGHTED_OUTPUTS.items():
        i = omap.names.index(src)
        if np.any(omap.E[..., i, :] != 0):  # pragma: no cover - accelerations never have one
            raise ValueError(f"{src} has a static part; it cannot drive a weighting filter")
        c_src = omap.C[..., i, :]
        pad = np.zeros(c_src.shape[:-1] + (a.shape[-1] - n0,))
        a, b, cw, dw = weighted_system(a, b, np.concatenate([c_src, pad], axis=-1), omap.D[..., i, :], weighting)
        states += [f"{w}-filter{j}" for j in range(a.shape[-1] - len(states))]
        rows.append((cw[..., 0, :], dw[..., 0, :]))
    n, batch = a.shape[-1], a.shape[:-2]

    def padded(c: NDArray[np.float64]) -> NDArray[np.float64]:
        c = np.broadcast_to(c, batch + c.shape[-2:])
        return np.concatenate([c, np.zeros(c.shape[:-1] + (n - c.shape[-1],))], axis=-1)

    big_c = np.concatenate([padded(omap.C)] + [padded(cw[..., None, :]) for cw, _ in rows], axis=-2)
    big_d = np.concatenate([np.broadcast_to(omap.D, batch + omap.D.shape[-2:])]
                           + [np.broadcast_to(dw[..., None, :], batch + (1, omap.D.shape[-1])) for _, dw in rows], axis=-2)
    big_e = np.concatenate([np.broadcast_to(omap.E, batch + omap.E.shape[-2:]), np.zeros(batch + (len(rows), omap.E.shape[-1]))], axis=-2)
    units = tuple(omap.units[omap.names.index(src)] for src, _ in WEIGHTED_OUTPUTS.values())
    weighted = replace(ss, A=a, B=b, C=padded(ss.C), states=tuple(states))
    return weighted, OutputMap(big_c, big_d, big_e, omap.names + SEAT_WEIGHTED, omap.units + units)


def summary(result: SimulationResult, design: tuple[int, ...] = ()) -> dict[str, object]:
    """Peak and RMS (SI units, exact for the sampled traces) of one design, grouped for reports.

    Per-wheel quantities give the worst wheel's peak and RMS and, under ``per_wheel``, each wheel;
    a vehicle with a seat adds :data:`SEAT` (``seat_accel`` m/s², ``seat_travel`` m), the ISO 2631-1
    weighted :data:`SEAT_WEIGHTED` (m/s², rad/s²) and ``seat_comfort_av`` (m/s², RMS only: the
    vibration total value of the weighted RMS values, with its ISO 2631-1 Annex C label).
    """
    from ..models.vehicle import CORNERS

    out: dict[str, object] = {}
    peak, rms = result.peak[design], result.rms[design]
    for name in SINGLE + SEAT + SEAT_WEIGHTED:
        if name in result.names:
            i = result.index(name)
            out[name] = {"peak": peak[i], "rms": rms[i], "unit": result.units[i]}
    if all(w in result.names for w in SEAT_WEIGHTED):
        # ISO 2631-1 §8.2.3: a_v = √(Σ k² a_w²) from the weighted RMS of the sampled traces
        av = float(vibration_total_value({SEAT_AXES[w]: rms[result.index(w)] for w in SEAT_WEIGHTED}))
        out[COMFORT_OUTPUT] = {"rms": av, "unit": "m/s²", "comfort": comfort_reaction(av) if np.isfinite(av) else "n/a"}
    per_wheel: dict[str, dict[str, object]] = {c: {} for c in CORNERS}
    for group in GROUPED:
        names = [f"{group}_{c}" for c in CORNERS]
        if names[0] not in result.names:
            continue
        idx = [result.index(n) for n in names]
        pk, rm = peak[idx], rms[idx]
        worst = int(np.nanargmax(pk)) if np.any(np.isfinite(pk)) else 0
        out[group] = {"peak": np.max(pk), "rms": np.max(rm), "worst_wheel": CORNERS[worst], "unit": result.units[idx[0]]}
        for c, p_, r_ in zip(CORNERS, pk, rm):
            per_wheel[c][group] = {"peak": p_, "rms": r_}
    out["per_wheel"] = per_wheel
    return out
