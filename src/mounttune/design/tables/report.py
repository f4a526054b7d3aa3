"""The ``[report]`` table: ``[report.tolerance]``, the relative tolerance box of the robustness check."""

from __future__ import annotations

from typing import Any

from ...optimizers.contract import Variable
from ...units import axle_parameter
from ._common import keys, tolerances

__all__ = ["DEFAULT_TOLERANCE", "parse_report_tolerance"]


# the report's robustness box when a study gives no [report.tolerance]: rubber mounts vary with
# temperature, ageing and production; ±15 % stiffness and ±20 % damping are typical spreads
DEFAULT_TOLERANCE: dict[str, float] = {"k3": 0.15, "c3": 0.20}


def parse_report_tolerance(t: dict[str, Any], variables: tuple[Variable, ...]) -> dict[str, float]:
    """The ``[report]`` table: ``tolerance`` = {design variable: relative tolerance in [0, 1)}.

    Without ``[report.tolerance]`` the defaults of :data:`DEFAULT_TOLERANCE` apply to those of its
    variables the study tunes (none, if it tunes neither k3 nor c3).
    """
    keys("report", t, ("tolerance",))
    names = [v.name for v in variables]
    if "tolerance" not in t:  # k3_front, k3_rear take k3's default
        shared = {k: v for k, v in DEFAULT_TOLERANCE.items() if k in names}
        return shared | {n: DEFAULT_TOLERANCE[n.rpartition("_")[0]] for n in names if axle_parameter(n) and n.rpartition("_")[0] in DEFAULT_TOLERANCE}
    return tolerances("report.tolerance", t["tolerance"], names, "the study's variables")
