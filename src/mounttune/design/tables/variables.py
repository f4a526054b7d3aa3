"""The ``[variables.<name>]`` tables: the design variables, their bounds (SI units) and scale."""

from __future__ import annotations

from typing import Any

from ...errors import InputError
from ...models.quarter import QuarterCar
from ...optimizers.contract import Variable
from ...units import PARAMETERS, axle_parameter
from ._common import keys, number, string, table

__all__ = ["DESIGN_VARIABLES", "parse_variables", "parse_vehicle_variables", "VEHICLE_VARIABLES"]


DESIGN_VARIABLES: tuple[str, ...] = ("k3", "c3", "k1", "k2", "c2", "m3", "b3")

# a vehicle study's design variables: the shared value (both axles) or one axle's
VEHICLE_VARIABLES: tuple[str, ...] = tuple(
    f"{p}{suffix}" for p in ("k3", "c3", "k2", "c2") for suffix in ("", "_front", "_rear")
)


def parse_vehicle_variables(t: dict[str, Any], motor: str) -> tuple[Variable, ...]:
    """Design variables of a vehicle study: k3, c3, k2, c2 shared (both axles) or per axle."""
    allowed = tuple(v for v in VEHICLE_VARIABLES if motor == "suspended" or not v.startswith(("k3", "c3")))
    if not t:
        raise InputError("variables", t, "name at least one design variable of the vehicle (" + ", ".join(allowed) + ")")
    for name in t:
        if name not in allowed:
            raise InputError("variables key", name, f"be one of {', '.join(allowed)} for a vehicle study with the {motor} motor")
        base = name.rpartition("_")[0] if axle_parameter(name) else name
        if base in t and base != name:
            raise InputError("variables key", name, f"not be given together with {base} (which sets both axles)")
    return _variable_list(t, allowed)


def parse_variables(t: dict[str, Any], car: QuarterCar) -> tuple[Variable, ...]:
    if not t:
        raise InputError("variables", t, "name at least one design variable (" + ", ".join(DESIGN_VARIABLES) + ")")
    used = car.parameter_names()
    for name in t:
        if name not in DESIGN_VARIABLES:
            raise InputError("variables key", name, "be one of " + ", ".join(DESIGN_VARIABLES))
        if name not in used:
            raise InputError("variables key", name, f"be a parameter of the {car.motor} motor ({', '.join(used)})")
    return _variable_list(t, DESIGN_VARIABLES)


def _variable_list(t: dict[str, Any], allowed: tuple[str, ...]) -> tuple[Variable, ...]:
    """The ``[variables.<name>]`` tables (names already checked) as Variables, in the file's order."""
    out = []
    for name, v in t.items():
        v = table(f"variables.{name}", v)
        keys(f"variables.{name}", v, ("low", "high", "scale"))
        if "low" not in v or "high" not in v:
            raise InputError(f"variables.{name}", v, "give both low and high")
        param = PARAMETERS.get(name) or axle_parameter(name)
        zero_ok = param.zero_allowed if param is not None else False
        lo = number(f"variables.{name}.low", v["low"], positive=not zero_ok, nonnegative=zero_ok)
        hi = number(f"variables.{name}.high", v["high"], positive=True)
        if not lo < hi:
            raise InputError(f"variables.{name}", f"low={lo:g}, high={hi:g}", "have low < high")
        if param is not None:  # the bounds lie in the parameter's plausible range (as every car value does)
            for end, value in (("low", lo), ("high", hi)):
                if not param.low <= value <= param.high:
                    raise InputError(f"variables.{name}.{end}", value, param.rule)
        scale = string(f"variables.{name}.scale", v.get("scale", "log"))
        if scale not in ("log", "linear"):
            raise InputError(f"variables.{name}.scale", scale, "be log or linear")
        if scale == "log" and lo <= 0:
            raise InputError(f"variables.{name}.low", lo, "be > 0 for a log scale")
        out.append(Variable(name, lo, hi, scale))
    return tuple(out)
