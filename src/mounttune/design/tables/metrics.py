"""The ``objectives`` list and the ``[constraints.<name>]`` tables, and the checks on their metrics.

The metric names a study may use (:func:`metric_names` for a quarter car), the constraint
``sigma × metric ≤ max`` (:class:`Constraint`), and the checks that run once the car is known: a
metric must be finite under the study's white-velocity road, and a seat metric needs a seat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InputError
from ...metrics.comfort import WK_OUTPUT
from ...metrics.derived import DERIVED
from ...metrics.vehicle_metrics import SEAT_METRICS
from ...metrics.vehicle_metrics import metric_sources as vehicle_metric_sources
from ...metrics.vehicle_rms import vehicle_rms
from ...models.quarter import QuarterCar
from ...models.vehicle import VehicleSpec
from ...units import QUANTITIES
from ._common import keys, number, string, table
from .road import OperatingPoint

__all__ = [
    "check_finite_metrics", "check_finite_vehicle_metrics", "check_seat_metrics", "Constraint", "metric_names",
    "parse_constraints", "parse_objectives",
]


def metric_names(motor: str) -> list[str]:
    """Every metric name a study on the ``motor`` structure may use."""
    car = QuarterCar(motor, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    return car.output_names() + [WK_OUTPUT] + [d.name for d in DERIVED.values() if motor in d.motors]


@dataclass(frozen=True)
class Constraint:
    """``sigma × metric ≤ max`` at every operating point (SI units of the metric)."""

    name: str
    metric: str
    limit: float
    sigma: float = 1.0
    description: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {"metric": self.metric, "sigma": self.sigma, "max": self.limit, "description": self.description}


def parse_objectives(value: Any, metrics: list[str]) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise InputError("objectives", value, "be a non-empty list of metric names")
    out = []
    for v in value:
        v = string("objectives", v)
        if v not in metrics:
            raise InputError("objectives", v, "be one of " + ", ".join(metrics))
        if v in out:
            raise InputError("objectives", v, "be listed once")
        out.append(v)
    return tuple(out)


def parse_constraints(t: dict[str, Any], metrics: list[str]) -> tuple[Constraint, ...]:
    out = []
    for name, c in t.items():
        c = table(f"constraints.{name}", c)
        keys(f"constraints.{name}", c, ("metric", "max", "sigma", "description"))
        if "metric" not in c or "max" not in c:
            raise InputError(f"constraints.{name}", c, "give both metric and max")
        metric = string(f"constraints.{name}.metric", c["metric"])
        if metric not in metrics:
            raise InputError(f"constraints.{name}.metric", metric, "be one of " + ", ".join(metrics))
        limit = number(f"constraints.{name}.max", c["max"], positive=True)
        sigma = number(f"constraints.{name}.sigma", c.get("sigma", 1.0), positive=True)
        out.append(Constraint(name, metric, limit, sigma, string(f"constraints.{name}.description", c.get("description", ""))))
    return tuple(out)


def check_seat_metrics(objectives: tuple[str, ...], constraints: tuple[Constraint, ...], spec: VehicleSpec) -> None:
    """A seat metric needs a seat: say how to add one (before the generic unknown-metric message)."""
    if spec.seat is not None:
        return
    for where, metric in [("objectives", o) for o in objectives] + [(f"constraints.{c.name}.metric", c.metric) for c in constraints]:
        if metric in SEAT_METRICS:
            raise InputError(where, metric, 'name a metric of the vehicle: seat metrics need a seat, add seat = "driver" '
                             "(or a [car.seat] table with k, c, mass, x, y) to [car]")


def check_finite_vehicle_metrics(
    objectives: tuple[str, ...], constraints: tuple[Constraint, ...], spec: VehicleSpec, motor: str,
    road: tuple[OperatingPoint, ...], tracks: str,
) -> None:
    """Reject a vehicle metric whose RMS is infinite under the study's white-velocity road.

    Whether an output's variance is finite is structural (a direct road-velocity path through the
    tyre damper c1, or a non-stationary absolute angle such as the roll on independent tracks), so
    it is read off the nominal vehicle's exact RMS: any output inf there is inf for every design of
    the same structure (a stable nominal design is checked first). This holds for any output the
    vehicle model has, including ones added later.
    """
    uses = [("objectives", o) for o in objectives] + [(f"constraints.{c.name}.metric", c.metric) for c in constraints]
    sources = sorted({s for _, m in uses for s in vehicle_metric_sources(m)})
    if not sources:
        return
    with np.errstate(all="ignore"):
        res = vehicle_rms(spec, motor, road[0].spectrum(), sources, tracks)
    for where, metric in uses:
        bad = [s for s in vehicle_metric_sources(metric) if not math.isfinite(float(res.values[s]))]
        if bad:
            raise InputError(
                where, metric,
                f"be finite under the study's road: the RMS of {bad[0]} is infinite under white road velocity "
                f"(ISO 8608 w = 2, no band limit) for the nominal vehicle on {tracks} tracks (a direct road-velocity "
                f"path through the tyre damper c1, a non-stationary angle such as roll on independent tracks, or an "
                f"unstable nominal design); choose another metric (contact_force is the finite tyre spring force)",
            )


def check_finite_metrics(objectives: tuple[str, ...], constraints: tuple[Constraint, ...], car: QuarterCar) -> None:
    """Reject a metric that is infinite for every design under the study's road.

    A study's road is always white road velocity (ISO 8608, w = 2, no band: the exact H2 path), under
    which a quantity with a direct road-velocity path through the tyre damper c1 (``white_finite``
    False in :data:`mounttune.units.QUANTITIES`) has infinite RMS for every design; an optimiser could
    then only compare infinities (grid and scipy report nothing feasible, IPOPT fails, optuna never
    completes a trial). With c1 = 0 the path is gone and the metric is finite.
    """
    if car.c1 == 0:
        return
    uses = [("objectives", o) for o in objectives] + [(f"constraints.{c.name}.metric", c.metric) for c in constraints]
    for where, metric in uses:
        sources = DERIVED[metric].sources if metric in DERIVED else (metric,)
        if any(s in QUANTITIES and QUANTITIES[s].white_finite is False for s in sources):
            hint = " (contact_force is the finite tyre spring force)" if metric == "contact_force_total" else ""
            raise InputError(
                where, metric,
                f"be finite under the study's road: its RMS is infinite for every design under white road velocity "
                f"(ISO 8608 w = 2, no band limit), because the tyre damper c1 = {car.c1:g} N·s/m passes road velocity "
                f"straight through; a band-limited road would make it finite, but studies support only white-velocity "
                f"roads today, so choose another metric{hint} (`mounttune rms --iso-band` shows band-limited values)",
            )
