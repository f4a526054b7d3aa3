"""Where a linear time simulation leaves the range in which its model holds, and what the non-smooth run did.

:func:`linear_validity` reads a linear :class:`~mounttune.simulate.engine.SimulationResult` (with its
traces) and the static wheel loads and reports, per wheel, three violated assumptions:

``tyre_tension``   the dynamic tyre force Ft = k1(x1 − x0) + c1(ẋ1 − ẋ0) (``contact_force_total``,
                   positive when the tyre unloads) exceeds the static load W: the linear tyre would
                   pull the wheel down, a real one leaves the road;
``travel``         |suspension travel| beyond the bump/rebound clearance (m, from the static position);
``rattle``         |motor rattle| beyond the rattle space (m, suspended motor only).

Each gives whether it happens, the first sample time (s), the time spent beyond (s, sample count ×
Δt: exact for the sampled trace, not interpolated between samples) and the peak ratio to the limit.
:func:`element_summary` gives, for a non-smooth run, the time airborne, the number of lift-offs and
the peak stop forces per wheel (from the :class:`~mounttune.simulate.nonsmooth.NonSmoothResult`).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..models.nonsmooth import DEFAULT_CLEARANCE, DEFAULT_RATTLE_SPACE
from .engine import SimulationResult
from .nonsmooth import NonSmoothResult

__all__ = ["element_summary", "linear_validity"]


def _corners(result: SimulationResult) -> list[str]:
    """Wheel suffixes present in the outputs: ``["fl", "fr", "rl", "rr"]``, or ``[""]`` for a quarter car."""
    found = [n[len("contact_force_total_") :] for n in result.names if n.startswith("contact_force_total_")]
    return found or [""]


def _name(base: str, corner: str) -> str:
    return f"{base}_{corner}" if corner else base


def _beyond(t: np.ndarray, over: np.ndarray, value: np.ndarray, limit: float) -> dict[str, Any]:
    dt = float(t[1] - t[0])
    hit = bool(np.any(over))
    return {
        "violated": hit,
        "first_s": float(t[np.argmax(over)]) if hit else None,
        "time_beyond_s": float(np.count_nonzero(over) * dt),
        "peak_over_limit": float(np.max(value) / limit),
    }


def linear_validity(
    result: SimulationResult,
    static_loads: Mapping[str, Any],
    *,
    clearance: float = DEFAULT_CLEARANCE,
    rattle_space: float = DEFAULT_RATTLE_SPACE,
    design: tuple[int, ...] = (),
) -> dict[str, dict[str, Any]]:
    """Per wheel, whether and when the linear model's assumptions are violated (see the module docstring).

    Parameters
    ----------
    result : a linear run with traces kept (all samples are checked, not only ``t >= t_from``).
    static_loads : static tyre load per wheel suffix (N), e.g. ``VehicleSpec.static_wheel_loads``
        (``{"": W}`` for a quarter car); arrays over designs are indexed by ``design``.
    clearance : bump/rebound clearance (m), default the default study's 0.08 m.
    rattle_space : motor rattle space (m), default the default study's 0.015 m.
    design : index of the design in the batch.

    Returns
    -------
    dict
        ``{wheel: {"tyre_tension": {...}, "travel": {...}[, "rattle": {...}], "static_load_N": W}}``
        with ``violated``, ``first_s``, ``time_beyond_s`` and ``peak_over_limit`` (–) in each.
    """
    if result.traces is None:
        raise ValueError("linear_validity needs the traces (keep_traces=True)")
    t = result.t
    out: dict[str, dict[str, Any]] = {}
    for c in _corners(result):
        w = float(np.asarray(static_loads[c])[design]) if np.ndim(static_loads[c]) else float(static_loads[c])
        ft = result.trace(_name("contact_force_total", c))[design]
        entry: dict[str, Any] = {"static_load_N": w, "tyre_tension": _beyond(t, ft > w, ft, w)}
        travel = np.abs(result.trace(_name("suspension_travel", c))[design])
        entry["travel"] = {**_beyond(t, travel > clearance, travel, clearance), "limit_m": clearance}
        rattle_name = _name("motor_rattle", c)
        if rattle_name in result.names:
            rattle = np.abs(result.trace(rattle_name)[design])
            entry["rattle"] = {**_beyond(t, rattle > rattle_space, rattle, rattle_space), "limit_m": rattle_space}
        out[c or "wheel"] = entry
    return out


def element_summary(run: NonSmoothResult, design: int = 0) -> dict[str, dict[str, Any]]:
    """Per wheel: time airborne (s), lift-offs, first lift-off (s), and per stop its contacts and peak force (N).

    ``design`` is the flat index of the design in the batch. Times are exact to the run's
    ``event_tolerance`` per switch; peak forces are taken over the samples of the statistics window.
    """
    active = np.asarray(run.active_time).reshape(-1, len(run.elements))[design]
    count = np.asarray(run.engagements).reshape(-1, len(run.elements))[design]
    first = np.asarray(run.first_on).reshape(-1, len(run.elements))[design]
    peak = np.asarray(run.peak_force).reshape(-1, len(run.elements))[design]
    out: dict[str, dict[str, Any]] = {}
    for i, (name, kind, corner) in enumerate(zip(run.elements, run.kinds, run.corners)):
        entry = out.setdefault(corner or "wheel", {})
        if kind == "liftoff":
            entry["time_airborne_s"] = float(active[i])
            entry["liftoffs"] = int(count[i])
            entry["first_liftoff_s"] = float(first[i]) if np.isfinite(first[i]) else None
        else:
            key = name[: -len(corner) - 1] if corner else name
            entry[key] = {
                "contacts": int(count[i]),
                "time_on_s": float(active[i]),
                "peak_force_N": float(peak[i]),
                "first_s": float(first[i]) if np.isfinite(first[i]) else None,
            }
    return out
