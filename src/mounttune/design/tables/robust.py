"""The ``[robust]`` table: tolerances, load cases and the reduction over scenarios.

::

    [robust]
    mode = "worst"                         # or "mean": objectives as the weighted mean square
    tolerance = { k3 = 0.15, c3 = 0.20 }   # relative half-widths, by seed name
    samples = 0                            # quasi-random (Halton) points inside the box beside its corners and centre
    check_points = 9                       # dense check after the optimiser, per toleranced axis (odd)
    [[robust.cases]]                       # car variants, SI units; the nominal car is case 0
    name = "laden"
    m2 = 400.0
    weight = 1.0                           # in mode = "mean"

The scenarios and their use are in :mod:`mounttune.design.robust`.
"""

from __future__ import annotations

from typing import Any

from ...errors import InputError
from ...models.quarter import QuarterCar
from ...optimizers.contract import Variable
from ...units import check_parameter
from ..robust import DENSE_POINTS, MODES, LoadCase, RobustSpec
from ._common import integer, keys, number, string, table, tolerances

__all__ = ["MAX_CASES", "MAX_SAMPLES", "parse_robust", "VEHICLE_CASE_KEYS"]

MAX_SAMPLES = 4096  # quasi-random interior points of the box
MAX_CASES = 64
MAX_TOLERANCED = 8  # 2^8 = 256 corners; the dense check at 9 points per axis would be 9^8 = 4.3e7 per design
ROBUST_KEYS = ("mode", "tolerance", "samples", "check_points", "cases")
CASE_KEYS = ("name", "weight")


# a vehicle study's load cases set body and corner masses (SI units; the body is not batched, so
# each case is one vehicle); its tolerances are on its design variables
VEHICLE_CASE_KEYS = ("sprung_mass", "pitch_inertia", "roll_inertia", "m_wheel", "m_motor")


def parse_robust(value: Any, variables: tuple[Variable, ...], car: QuarterCar, model: str = "quarter") -> RobustSpec:
    """Validate the ``[robust]`` table of a study (see the module docstring).

    Parameters
    ----------
    value : Any
        The table as parsed from TOML.
    variables : tuple of Variable
        The study's design variables (a case must not set one; a tolerance may name one).
    car : QuarterCar
        The study car (the parameters it has: a tolerance or case value must name one of them).
    model : str
        ``"quarter"`` or ``"vehicle"`` (tolerances on the design variables only; cases set
        :data:`VEHICLE_CASE_KEYS`).

    Returns
    -------
    RobustSpec

    Examples
    --------
    >>> from mounttune.models.quarter import preset
    >>> from mounttune.optimizers.contract import Variable
    >>> spec = parse_robust({"tolerance": {"k3": 0.15}, "cases": [{"name": "laden", "m2": 400.0}]},
    ...                     (Variable("k3", 5e3, 5e5),), preset("seed-low", "suspended"))
    >>> spec.mode, [c.name for c in spec.cases], spec.cases[1].values
    ('worst', ['nominal', 'laden'], {'m2': 400.0})
    >>> parse_robust({"mode": "best"}, (), preset("seed-low", "suspended"))
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: robust.mode must be one of worst, mean, got 'best'
    """
    t = table("robust", value)
    keys("robust", t, ROBUST_KEYS)
    mode = string("robust.mode", t.get("mode", "worst"))
    if mode not in MODES:
        raise InputError("robust.mode", mode, "be one of " + ", ".join(MODES))
    names = tuple(v.name for v in variables)
    if model == "vehicle":
        params = names + VEHICLE_CASE_KEYS
        tolerance = tolerances("robust.tolerance", t.get("tolerance", {}), names, "the study's design variables (a vehicle study)")
    else:
        params = tuple(car.parameter_names())
        tolerance = tolerances("robust.tolerance", t.get("tolerance", {}), params, "the study car's parameters")
    if sum(1 for v in tolerance.values() if v > 0) > MAX_TOLERANCED:
        raise InputError("robust.tolerance", sorted(tolerance), f"tolerance at most {MAX_TOLERANCED} names (the box has 2^d corners)")
    samples = integer("robust.samples", t.get("samples", 0), minimum=0)
    if samples > MAX_SAMPLES:
        raise InputError("robust.samples", samples, f"be at most {MAX_SAMPLES}")
    check_points = integer("robust.check_points", t.get("check_points", DENSE_POINTS), minimum=3)
    if check_points % 2 == 0:
        raise InputError("robust.check_points", check_points, "be odd (the grid then holds the box's corners and centre)")
    raw_cases = t.get("cases", [])
    if not isinstance(raw_cases, list):
        raise InputError("robust.cases", raw_cases, "be an array of tables ([[robust.cases]])")
    if len(raw_cases) > MAX_CASES:
        raise InputError("robust.cases", f"{len(raw_cases)} cases", f"be at most {MAX_CASES}")
    cases = [LoadCase("nominal")]
    for i, raw in enumerate(raw_cases):
        where = f"robust.cases[{i}]"
        c = table(where, raw)
        keys(where, c, CASE_KEYS + params)
        if "name" not in c:
            raise InputError(f"{where}.name", None, "be given (a name for the case)")
        name = string(f"{where}.name", c["name"]).strip()
        if not name or name in [k.name for k in cases]:
            raise InputError(f"{where}.name", c["name"], "be a non-empty name unlike the other cases' (and not 'nominal', the study car)")
        weight = number(f"{where}.weight", c.get("weight", 1.0), positive=True)
        values: dict[str, float] = {}
        for key, v in c.items():
            if key in CASE_KEYS:
                continue
            if key in names:
                raise InputError(f"{where} key", key, "not be a design variable (a case sets car parameters; the optimiser sets the variables)")
            values[key] = check_parameter(key, v, f"{where}.{key}")
        if not values:
            raise InputError(where, name, "set at least one car parameter (" + ", ".join(p for p in params if p not in names) + ")")
        cases.append(LoadCase(name, values, weight))
    return RobustSpec(mode, tolerance, samples, tuple(cases), check_points)
