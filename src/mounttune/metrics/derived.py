"""Metrics derived from RMS values and static quantities: road holding and mount sag.

Every derived metric is defined once here and used by the ``rms`` command, the study parser (which
names a study may use) and the problem (objectives and constraints, numpy or casadi arithmetic).

* ``dynamic_load_ratio`` = RMS ``contact_force`` / static wheel load (dimensionless; exact when the
  RMS is exact);
* ``lift_off_probability`` = Φ(−F_static/σ): a zero-mean Gaussian dynamic tyre load of standard
  deviation σ falls below −F_static, the tyre leaves the road (dimensionless). Gaussian because the
  model is linear and the road Gaussian; it says nothing about what happens after lift-off;
* ``mount_sag`` = m3·g/k3, the static deflection of the motor mount (m, suspended motor only).

Examples
--------
>>> f"{float(lift_off_probability(1.0, 3.0)):.10e}"  # σ = F_static/3: Φ(−3), tables: 1.3498980316e-03
'1.3498980316e-03'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..models.quarter import G, QuarterCar

__all__ = ["DERIVED", "DerivedMetric", "dynamic_load_ratio", "lift_off_probability", "mount_sag"]


def dynamic_load_ratio(sigma: Any, static_load: Any) -> Any:
    """RMS dynamic tyre load σ (N) over the static wheel load (N); any arithmetic (numpy, casadi)."""
    return sigma / static_load


def lift_off_probability(sigma: ArrayLike, static_load: ArrayLike) -> NDArray[np.float64]:
    """Φ(−F_static/σ) = ½·erfc(F_static/(σ√2)) for σ (N) and F_static (N), elementwise.

    σ = 0 gives 0; σ = inf gives ½ (the limit of a load with unbounded spread); NaN stays NaN.
    """
    s = np.asarray(sigma, dtype=float)
    f = np.asarray(static_load, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.asarray(f / (s * math.sqrt(2.0)), dtype=np.float64)
    return np.asarray(0.5 * _erfc(x), dtype=np.float64)


_SMALL = 10_000  # elements: below, math.erfc per element beats importing scipy.special (≈0.5 s)


def _erfc(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """erfc elementwise: the C library's (``math.erfc``) for small arrays, scipy's (Cephes) for large.

    Both are accurate to a few ulp (the tests compare them over the range a lift-off probability
    spans); importing scipy.special costs more than a report's few hundred designs take per element.
    """
    if x.size <= _SMALL:
        with np.errstate(invalid="ignore"):  # NaN in, NaN out
            return np.asarray(_ERFC_EACH(x), dtype=np.float64)
    from scipy.special import erfc  # here, not at the top: scipy.special is most of `mounttune rms --json`'s start-up

    return np.asarray(erfc(x), dtype=np.float64)


_ERFC_EACH = np.frompyfunc(math.erfc, 1, 1)


def mount_sag(car: QuarterCar) -> Any:
    """Static deflection of the motor mount m3·g/k3 (m); NaN for a car without a suspended motor."""
    if car.motor != "suspended":
        return float("nan")
    return car.m3 * G / car.k3


@dataclass(frozen=True)
class DerivedMetric:
    """A study metric computed from RMS outputs (``sources``) and the car's static quantities.

    ``value(car, rms)`` takes the RMS values of ``sources`` by name (numpy or casadi) and returns
    the metric; ``motors`` lists the structures it applies to.
    """

    name: str
    sources: tuple[str, ...]
    motors: tuple[str, ...]
    value: Callable[[QuarterCar, Mapping[str, Any]], Any]


DERIVED: dict[str, DerivedMetric] = {
    "dynamic_load_ratio": DerivedMetric(
        "dynamic_load_ratio", ("contact_force",), ("integral", "detached", "suspended"),
        lambda car, rms: dynamic_load_ratio(rms["contact_force"], car.static_load),
    ),
    "mount_sag": DerivedMetric("mount_sag", (), ("suspended",), lambda car, rms: mount_sag(car)),
}
