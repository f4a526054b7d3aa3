"""Study metrics of the whole vehicle: its outputs, per-wheel aggregates and derived values.

A vehicle study may name as objective or constraint (SI units):

* any output of :meth:`mounttune.models.vehicle.VehicleSpec.outputs` by its own name
  (``cg_accel`` m/s², ``pitch_accel`` rad/s², ``contact_force_fl`` N, ``motor_rattle_rr`` m, ...):
  the metric list is read from the vehicle's outputs, so an output added to the vehicle model
  is a study metric without any change here;
* with a seat (:class:`mounttune.models.vehicle.Seat`): its outputs ``seat_accel`` (m/s²) and
  ``seat_travel`` (cushion deflection, m) and the ISO 2631-1 weighted outputs that
  :func:`~mounttune.metrics.vehicle_rms.vehicle_rms` adds (``seat_accel_wk`` m/s²,
  ``pitch_accel_we`` and ``roll_accel_we`` rad/s², the vibration total value ``seat_comfort_av``
  m/s²), all exact (:data:`SEAT_METRICS`);
* for every quantity the vehicle has at all four corners (``<q>_fl`` … ``<q>_rr``):
  ``<q>_worst``, the largest of the four wheels' RMS values, and ``<q>_mean``, the arithmetic mean
  of the four RMS values (e.g. ``contact_force_worst``, ``suspension_travel_worst``);
* ``dynamic_load_ratio_<c>`` = RMS ``contact_force_<c>`` / static load of wheel c (–), with its
  ``_worst`` and ``_mean`` over the wheels;
* ``mount_sag`` = m_motor·g / k3 of the softer axle's mount (m; static; suspended motor only).

Every value is exact when the RMS values are (:func:`mounttune.metrics.vehicle_rms.vehicle_rms`).
The arithmetic (``ops``) is numpy or casadi, so the same definitions serve symbolic use.

Examples
--------
>>> metric_sources("contact_force_worst")
('contact_force_fl', 'contact_force_fr', 'contact_force_rl', 'contact_force_rr')
>>> import numpy as np
>>> rms = {f"contact_force_{c}": np.array([v]) for c, v in zip(CORNERS, (1.0, 4.0, 2.0, 3.0))}
>>> float(metric_value("contact_force_worst", rms, {}, None, "suspended", np)[0])
4.0
>>> float(metric_value("contact_force_mean", rms, {}, None, "suspended", np)[0])
2.5
"""

from __future__ import annotations

from typing import Any, Mapping, Protocol

from ..models.quarter import G
from ..models.vehicle import CORNERS, VehicleSpec
from ..units import WHEEL_AGGREGATES
from .vehicle_rms import COMFORT_OUTPUT, WEIGHTED_OUTPUTS

__all__ = ["AGGREGATES", "metric_names", "metric_pieces", "piece_count", "metric_sources", "metric_value", "rms_outputs", "SEAT_METRICS"]


AGGREGATES: dict[str, str] = WHEEL_AGGREGATES  # suffix -> what it means
_PER_WHEEL_DERIVED = ("dynamic_load_ratio",)


class CornerValues(Protocol):
    """What :func:`metric_value` reads of a vehicle: a :class:`VehicleSpec`, or symbolic corner values."""

    @property
    def m_motor(self) -> Any: ...

    def corner_value(self, name: str, corner: str) -> Any: ...


# the metrics a vehicle has only with a seat (the outputs of VehicleSpec.outputs and vehicle_rms)
SEAT_METRICS: tuple[str, ...] = ("seat_accel", "seat_travel", *WEIGHTED_OUTPUTS, COMFORT_OUTPUT)


def rms_outputs(spec: VehicleSpec, motor: str) -> list[str]:
    """Every output :func:`~mounttune.metrics.vehicle_rms.vehicle_rms` computes for ``spec``: the
    model's outputs and, with a seat, the ISO 2631-1 weighted ones and a_v."""
    outs = [o.name for o in spec.outputs(motor)]
    return outs + ([*WEIGHTED_OUTPUTS, COMFORT_OUTPUT] if spec.seat is not None else [])


def metric_names(spec: VehicleSpec, motor: str) -> list[str]:
    """Every metric name a study of ``spec`` with the ``motor`` position may use (module docstring)."""
    outs = rms_outputs(spec, motor)
    bases = [o[: -len("_fl")] for o in outs if o.endswith("_fl") and all(f"{o[:-3]}_{c}" in outs for c in CORNERS)]
    names = outs + [f"{q}_{a}" for q in bases for a in AGGREGATES]
    for q in _PER_WHEEL_DERIVED:
        names += [f"{q}_{c}" for c in CORNERS] + [f"{q}_{a}" for a in AGGREGATES]
    if motor == "suspended":
        names.append("mount_sag")
    return names


def metric_sources(name: str) -> tuple[str, ...]:
    """The vehicle outputs whose RMS values ``name`` needs (empty for the static ``mount_sag``)."""
    if name == "mount_sag":
        return ()
    base, _, suffix = name.rpartition("_")
    if base in _PER_WHEEL_DERIVED:
        corners = CORNERS if suffix in AGGREGATES else (suffix,)
        return tuple(f"contact_force_{c}" for c in corners)
    if suffix in AGGREGATES:
        return tuple(f"{base}_{c}" for c in CORNERS)
    return (name,)


def metric_value(
    name: str, rms: Mapping[str, Any], static_load: Mapping[str, Any], spec: CornerValues | None, motor: str, ops: Any
) -> Any:
    """The metric ``name`` from the RMS values of its sources (by output name) and the wheels' static
    loads (N, by corner); ``ops`` is numpy or casadi. NaN where it does not apply (``mount_sag``
    without a suspended motor). The maximum of :func:`metric_pieces`."""
    return _max(metric_pieces(name, rms, static_load, spec, motor, ops), ops)


def metric_pieces(
    name: str, rms: Mapping[str, Any], static_load: Mapping[str, Any], spec: CornerValues | None, motor: str, ops: Any
) -> list[Any]:
    """The metric ``name`` as smooth pieces whose maximum is its value (:func:`metric_value`).

    A ``_worst`` metric gives its four wheels' values, ``mount_sag`` its two axles'; every other
    metric is one piece. An optimiser with exact derivatives uses the pieces as an epigraph
    (:mod:`mounttune.optimizers.contract`) instead of the maximum, which has a kink where two are equal.

    >>> rms = {f"contact_force_{c}": float(v) for c, v in zip(CORNERS, (1, 4, 2, 3))}
    >>> metric_pieces("contact_force_worst", rms, {}, None, "suspended", None)
    [1.0, 4.0, 2.0, 3.0]
    >>> metric_pieces("contact_force_mean", rms, {}, None, "suspended", None)
    [2.5]
    """
    if name == "mount_sag":
        if motor != "suspended" or spec is None:
            return [float("nan")]
        return [spec.m_motor * G / spec.corner_value("k3", c) for c in ("fl", "rl")]
    base, _, suffix = name.rpartition("_")
    if base in _PER_WHEEL_DERIVED:
        corners = CORNERS if suffix in AGGREGATES else (suffix,)
        parts = [rms[f"contact_force_{c}"] / static_load[c] for c in corners]
    elif suffix in AGGREGATES:
        parts = [rms[f"{base}_{c}"] for c in CORNERS]
    else:
        return [rms[name]]
    if suffix == "mean":
        return [(parts[0] + parts[1] + parts[2] + parts[3]) / 4.0]
    return parts


def piece_count(name: str, motor: str) -> int:
    """How many pieces :func:`metric_pieces` gives for ``name`` on a vehicle with a known corner
    spec, without evaluating anything (to bound an epigraph before it is built).

    Parameters
    ----------
    name : str
        A vehicle metric name.
    motor : str
        The motor position (``mount_sag`` has its two axles' pieces only for a suspended motor).

    Returns
    -------
    int
        4 for a worst-of-wheels metric, 2 for ``mount_sag`` of a suspended motor, else 1.

    >>> piece_count("contact_force_worst", "suspended"), piece_count("mount_sag", "suspended"), piece_count("cg_accel", "suspended")
    (4, 2, 1)
    """
    if name == "mount_sag":
        return 2 if motor == "suspended" else 1
    base, _, suffix = name.rpartition("_")
    if suffix in AGGREGATES:
        return 1 if suffix == "mean" else len(CORNERS)
    return 1


def _max(parts: list[Any], ops: Any) -> Any:
    """Elementwise maximum (NaN propagates with numpy; casadi's fmax for expressions)."""
    if len(parts) == 1:
        return parts[0]
    fmax = getattr(ops, "maximum", None) or ops.fmax
    out = parts[0]
    for p in parts[1:]:
        out = fmax(out, p)
    return out
