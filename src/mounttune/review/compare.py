"""Named designs compared on one road without an optimisation (``mounttune compare``): the designs
file and every number its report shows.

A designs file (TOML, see ``studies/compare.toml``) lists named designs — a car preset, a motor
position and any parameter overrides by seed name (SI units) — and one ISO 8608 road::

    name = "compare"                 # optional; defaults to the file's stem
    description = "..."
    metrics = ["contact_force", "body_accel", ...]   # optional, see DEFAULT_METRICS
    baselines = ["integral", "detached"]             # optional: the designs the others are compared with
    [road]       class = "C", speed = 20.0
    [tolerance]  k3 = 0.15, c3 = 0.20                 # optional relative tolerance box (default as here)
    [[designs]]  name = "...", car = "seed-low", motor = "suspended", k3 = 32000.0, c3 = 1000.0, note = "..."

Everything is validated when loaded, like a study file (the same rules and message format): the
first problem raises :class:`~mounttune.errors.InputError` naming the key (``designs[2].k3``),
echoing the value and stating the rule.

:func:`review_comparison` computes every number the report shows with the same functions as
``mounttune rms`` (exact H2 under white road velocity), ``mounttune response`` and ``mounttune
simulate`` (the small-EV whole vehicle with the design at every corner);
:mod:`mounttune.report.compare` renders it.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..design.study import (
    DEFAULT_TOLERANCE,
    OperatingPoint,
    _float,
    _keys,
    _point,
    _str,
    _table,
    metric_names,
)
from ..errors import InputError
from ..metrics.comfort import WK_OUTPUT, comfort_reaction
from ..metrics.derived import DERIVED
from ..metrics.rms import rms
from ..models.quarter import (
    MOTOR_POSITIONS,
    PRESETS,
    CarSpec,
    QuarterCar,
    preset,
)
from ..models.vehicle import PRESET_NOTES as VEHICLE_NOTES
from ..models.vehicle import VehicleSpec, small_ev_body
from ..units import PARAMETERS, check_parameter, unit_of
from .decision import WARNING_KINDS, Decision, DecisionWarning, unlike_designs
from .numbers import show_apart
from .responses import FrequencyCurves, ResponseSubject, RoadRun, frequency_curves, vehicle_runs
from .results import study_sha256
from .robustness import box_samples

__all__ = [
    "Comparison", "DEFAULT_METRICS", "DESIGN_KEYS", "NamedDesign", "TOLERANCE_KEYS", "TOP_KEYS",
    "ComparisonEvidence", "comfort_reaction", "compare_decision", "design_metrics", "fixed_parameters", "load_designs", "parse_designs", "review_comparison", "vehicle_spec",
]

MAX_DESIGNS = 32  # designs per comparison: its review runs each on the whole vehicle (~1.5 s per design, 73 s for 33)
TOP_KEYS = ("name", "description", "metrics", "baselines", "road", "tolerance", "designs")
# a named design is a preset car with the Kelvin–Voigt mount (no mount layout), so no b3
DESIGN_PARAMETERS: tuple[str, ...] = tuple(k for k in PARAMETERS if k != "b3")
DESIGN_KEYS = ("name", "car", "motor", "note") + DESIGN_PARAMETERS
DEFAULT_METRICS = ("contact_force", "body_accel", "body_accel_wk", "suspension_travel", "motor_rattle", "dynamic_load_ratio")
TOLERANCE_KEYS = ("k1", "c1", "k2", "c2", "k3", "c3")  # stiffness and damping (the vehicle model takes these per corner)
MOUNT_ONLY = ("m3", "k3", "c3")


@dataclass(frozen=True)
class NamedDesign:
    """One design of a comparison: a preset car with its motor and parameter overrides (SI units)."""

    name: str
    preset: str
    motor: str
    overrides: dict[str, float]
    car: QuarterCar
    note: str = ""

    @property
    def label(self) -> str:
        over = ", ".join(f"{k} = {v:g}" for k, v in self.overrides.items())
        return f"{self.preset}, {self.motor} motor" + (f", {over}" if over else "")


@dataclass(frozen=True)
class Comparison:
    """A validated designs file; see the module docstring."""

    name: str
    description: str
    road: OperatingPoint
    metrics: tuple[str, ...]
    baselines: tuple[str, ...]
    tolerance: dict[str, float]
    designs: tuple[NamedDesign, ...]
    path: Path | None = None
    text: str = ""
    sha256: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def load_designs(path: str | Path) -> Comparison:
    """Read and validate a designs file; raise :class:`InputError` (one line) on any problem."""
    p = Path(path)
    if not p.is_file():
        raise InputError("DESIGNS.toml", str(path), "be an existing TOML file")
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8")
        data = tomllib.loads(text)
    except UnicodeDecodeError:
        raise InputError("DESIGNS.toml", str(path), "be a UTF-8 text TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError("DESIGNS.toml", str(path), f"be valid TOML ({exc})") from None
    comp = parse_designs(data, default_name=p.stem, path=p)
    return replace(comp, text=text, sha256=study_sha256(raw))


def parse_designs(data: Mapping[str, Any], default_name: str = "compare", path: Path | None = None) -> Comparison:
    """Validate a designs file given as a dict (the parsed TOML)."""
    _keys("designs file", data, TOP_KEYS)
    name = _str("name", data.get("name", default_name))
    if not name or any(ch in name for ch in "/\\") or name in (".", ".."):
        raise InputError("name", name, "be a non-empty name without path separators")
    description = _str("description", data.get("description", ""))
    road_t = _table("road", data.get("road", {"class": "C", "speed": 20.0}))
    _keys("road", road_t, ("class", "speed"))
    road = _point("road", road_t, weighted=False)
    raw = data.get("designs")
    if not isinstance(raw, list) or not raw:
        raise InputError("designs", raw, "be a non-empty list of [[designs]] tables")
    if len(raw) > MAX_DESIGNS:  # checked before any work: the review costs ~1.5 s per design (vehicle runs)
        raise InputError("designs", f"{len(raw)} designs", f"hold at most {MAX_DESIGNS} designs (each is reviewed with its own "
                         "whole-vehicle runs, about 1.5 s per design; split the comparison into several files)")
    designs = tuple(_design(i, d) for i, d in enumerate(raw))
    names = [d.name for d in designs]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise InputError(f"designs[{i}].name", n, "be distinct from the other designs' names")
    allowed = sorted(set().union(*(metric_names(m) for m in MOTOR_POSITIONS)), key=lambda m: (m not in DEFAULT_METRICS, m))
    mt = data.get("metrics", list(DEFAULT_METRICS))
    if not isinstance(mt, list) or not mt:
        raise InputError("metrics", mt, "be a non-empty list of metric names")
    metrics: list[str] = []
    for k, m in enumerate(mt):
        m = _str(f"metrics[{k}]", m)
        if m not in allowed:
            raise InputError(f"metrics[{k}]", m, "be one of " + ", ".join(allowed))
        if m in metrics:
            raise InputError(f"metrics[{k}]", m, "be listed once")
        metrics.append(m)
    default_base = [d.name for d in designs if d.motor in ("integral", "detached")] or [names[0]]
    bl = data.get("baselines", default_base)
    if not isinstance(bl, list):
        raise InputError("baselines", bl, "be a list of design names")
    for k, b in enumerate(bl):
        if _str(f"baselines[{k}]", b) not in names:
            raise InputError(f"baselines[{k}]", b, "name one of the designs (" + ", ".join(names) + ")")
    tol_t = _table("tolerance", data.get("tolerance", dict(DEFAULT_TOLERANCE)))
    tolerance: dict[str, float] = {}
    for key, value in tol_t.items():
        if key not in TOLERANCE_KEYS:
            raise InputError("tolerance key", key, "be one of " + ", ".join(TOLERANCE_KEYS))
        v = _float(f"tolerance.{key}", value, nonnegative=True)
        if not v < 1.0:
            raise InputError(f"tolerance.{key}", value, "be a relative tolerance >= 0 and < 1 (0.15 is ±15 %)")
        tolerance[key] = v
    return Comparison(name, description, road, tuple(metrics), tuple(dict.fromkeys(bl)), tolerance, designs, path)


def _design(i: int, d: Any) -> NamedDesign:
    where = f"designs[{i}]"
    d = _table(where, d)
    _keys(where, d, DESIGN_KEYS)
    if "name" not in d:
        raise InputError(f"{where}.name", None, "be given (a name for the design)")
    name = _str(f"{where}.name", d["name"]).strip()
    if not name:
        raise InputError(f"{where}.name", d["name"], "be a non-empty string")
    car_name = _str(f"{where}.car", d.get("car", "seed-low"))
    if car_name not in PRESETS:
        raise InputError(f"{where}.car", car_name, "be one of " + ", ".join(PRESETS))
    motor = _str(f"{where}.motor", d.get("motor", "suspended"))
    if motor not in MOTOR_POSITIONS:
        raise InputError(f"{where}.motor", motor, "be one of " + ", ".join(MOTOR_POSITIONS))
    overrides: dict[str, float] = {}
    for k in DESIGN_PARAMETERS:
        if k not in d:
            continue
        if k in MOUNT_ONLY and motor != "suspended":
            raise InputError(f"{where}.{k}", d[k], f"be given only for a suspended motor (the {motor} motor has no mount)")
        zero_ok = PARAMETERS[k].zero_allowed
        overrides[k] = check_parameter(k, _float(f"{where}.{k}", d[k], positive=not zero_ok, nonnegative=zero_ok), f"{where}.{k}")
    note = _str(f"{where}.note", d.get("note", ""))
    car = preset(car_name, motor, **overrides).validated()
    return NamedDesign(name, car_name, motor, overrides, car, note)


# ----- numbers ------------------------------------------------------------------------------------
def design_metrics(car: QuarterCar, point: OperatingPoint, metrics: tuple[str, ...]) -> dict[str, NDArray[np.float64]]:
    """Each metric (SI units) of ``car`` (any batch) at ``point``, plus a_w and the lift-off probability.

    Exact H2 RMS values from :func:`mounttune.metrics.rms.rms` (as ``mounttune rms``); derived metrics
    from :data:`mounttune.metrics.derived.DERIVED`. A metric the structure lacks is NaN.
    """
    have = set(car.output_names()) | {WK_OUTPUT}
    outputs = sorted({m for m in metrics if m in have} | {"contact_force", WK_OUTPUT})
    for m in metrics:
        if m in DERIVED:
            outputs = sorted(set(outputs) | set(DERIVED[m].sources))
    res = rms(car, point.spectrum(), outputs)
    shape = np.shape(res.values["contact_force"])
    out: dict[str, NDArray[np.float64]] = {}
    for m in metrics:
        if m in DERIVED:
            val = DERIVED[m].value(car, res.values) if car.motor in DERIVED[m].motors else math.nan
        else:
            val = res.values[m] if m in res.values else math.nan
        out[m] = np.broadcast_to(np.asarray(val, dtype=float), shape)
    out["aw"] = np.asarray(res.values[WK_OUTPUT], dtype=float)
    out["lift_off"] = np.asarray(res.road_holding()["lift_off_probability"], dtype=float)
    return out


def vehicle_spec(design: NamedDesign) -> VehicleSpec:
    """The small-EV vehicle with ``design``'s quarter car at every corner (as ``mounttune simulate``).

    Without overrides this is ``vehicle_preset("small-ev", preset, motor)``: the body is four corner
    bodies (inertias from the small-EV rules) and a detached motor sits on the body at each corner.
    Mass overrides are read in the quarter car's terms: the integral motor's m1 is wheel + motor, the
    detached motor's m2 is body + motor (the preset's motor mass), the suspended motor's m3 the motor.
    """
    base = PRESETS[design.preset](design.motor)
    car = design.car
    m1, m2, m3 = float(car.m1), float(car.m2), float(car.m3)
    if design.motor == "integral":
        corner = CarSpec(m1 - base.m_motor if m1 > base.m_motor else m1, base.m_motor if m1 > base.m_motor else 0.0, m2,
                         float(car.k1), float(car.c1), float(car.k2), float(car.c2))
    elif design.motor == "detached":
        corner = CarSpec(m1, base.m_motor if m2 > base.m_motor else 0.0, m2 - base.m_motor if m2 > base.m_motor else m2,
                         float(car.k1), float(car.c1), float(car.k2), float(car.c2))
    else:
        corner = CarSpec(m1, m3, m2, float(car.k1), float(car.c1), float(car.k2), float(car.c2), float(car.k3), float(car.c3))
    return VehicleSpec.from_corner(corner, small_ev_body(4.0 * corner.m_body), name=f"small-ev/{design.name}",
                                   source=VEHICLE_NOTES["small-ev"])


def _robust(design: NamedDesign, comp: Comparison) -> dict[str, Any] | None:
    """The design's metrics over its tolerance box (None when no toleranced parameter applies)."""
    names = tuple(k for k in comp.tolerance if k in design.car.parameter_names() and comp.tolerance[k] > 0)
    if not names:
        return None
    x = np.array([float(design.car.value_of(k)) for k in names])
    rows, corners, coarse, n = box_samples(x, names, comp.tolerance)
    car = design.car.with_(**{k: rows[:, j] for j, k in enumerate(names)})
    vals = design_metrics(car, comp.road, comp.metrics)
    F = np.column_stack([vals[m] for m in comp.metrics])
    return {"names": names, "X": rows, "F": F, "corners": corners, "coarse": coarse, "points": n, "car": car}


@dataclass(frozen=True)
class ComparisonEvidence:
    """Everything the compare report shows, computed once (SI units).

    Attributes
    ----------
    comparison : Comparison
    values : dict
        Design name → metric → its value (plus ``aw`` and ``lift_off``), exact H2.
    robust : dict
        Design name → its metrics over the tolerance box (:func:`_robust`).
    frequency : FrequencyCurves or None
    runs : list of RoadRun
        The small-EV vehicle with each design at every corner over the jump and sine roads.
    """

    comparison: Comparison
    values: dict[str, dict[str, float]]
    robust: dict[str, dict[str, Any]]
    frequency: FrequencyCurves | None
    runs: list[RoadRun]


def review_comparison(comp: Comparison) -> ComparisonEvidence:
    """Compute every number the compare report shows (as ``mounttune rms``, ``response`` and ``simulate``)."""
    values: dict[str, dict[str, float]] = {}
    robust: dict[str, dict[str, Any]] = {}
    for d in comp.designs:
        v = design_metrics(d.car, comp.road, comp.metrics)
        values[d.name] = {k: float(np.ravel(a)[0]) for k, a in v.items()}
        rb = _robust(d, comp)
        if rb is not None:
            robust[d.name] = rb
    freq, runs = [], []
    for d in comp.designs:
        kind = "baseline" if d.name in comp.baselines else "chosen"
        box = None
        spec, n = vehicle_spec(d), 1
        if d.name in robust:
            rb = robust[d.name]
            box = rb["car"].with_(**{k: rb["X"][rb["coarse"], j] for j, k in enumerate(rb["names"])})
            sel = np.concatenate([[0], rb["corners"]])
            spec = spec.with_(**{k: rb["X"][sel, j] for j, k in enumerate(rb["names"])})
            n = len(sel)
        freq.append(ResponseSubject(d.name, kind, d.motor, car=d.car, box_car=box))
        runs.append(ResponseSubject(d.name, kind, d.motor, vehicle=spec, vehicle_rows=slice(0, n)))
    return ComparisonEvidence(comp, values, robust, frequency_curves(freq), vehicle_runs(runs, comp.road.speed))


def fixed_parameters(design: NamedDesign) -> dict[str, float]:
    """The parameters a comparison should hold equal (kg): the motor's mass wherever it sits (inside
    m1 for the integral motor, inside m2 for the detached one, m3 on a mount) and the corner's total
    mass m1 + m2 + m3."""
    car = design.car
    total = float(car.m1) + float(car.m2) + (float(car.m3) if design.motor == "suspended" else 0.0)
    return {"m_motor": float(vehicle_spec(design).corner_value("m_motor", "fl")), "corner mass m1 + m2 + m3": total}


def compare_decision(ev: ComparisonEvidence) -> dict[str, Any]:
    """``decision.json`` of a comparison (the layout of :class:`~mounttune.review.decision.Decision`).

    A comparison has no objectives to trade, so it recommends no design; its warnings are
    ``unlike_designs`` (the designs differ in a parameter other than the mount, so their
    differences are not the mount's alone) and ``baseline_better`` (a baseline lower than every
    other design on a metric).
    """
    comp = ev.comparison
    warnings = unlike_designs({d.name: fixed_parameters(d) for d in comp.designs}, units={"corner mass m1 + m2 + m3": "kg"})
    others = [d.name for d in comp.designs if d.name not in comp.baselines]
    for m in comp.metrics:
        vals = [ev.values[n][m] for n in others if math.isfinite(ev.values[n][m])]
        if not vals:
            continue
        best = min(vals)
        for b in comp.baselines:
            v = ev.values[b][m]
            if math.isfinite(v) and v < best:
                shown_v, shown_best = show_apart(v, best, unit_of(m))
                warnings.append(DecisionWarning(
                    "baseline_better", b, f"The {b} baseline's {m} ({shown_v}) is lower than every compared design's (best {shown_best}).",
                    {"baseline": v, "best_design": best}))
    order = {k: i for i, k in enumerate(WARNING_KINDS)}
    rules = (
        "A comparison recommends no design: it has no objectives to trade (run `mounttune pareto` for a recommendation).",
        "Warnings: compared designs that differ in the motor's mass or the corner's total mass (m1 + m2 + m3; relative "
        "difference above 1e-9), and a baseline lower than every other design on a metric.",
    )
    return Decision(None, tuple(sorted(warnings, key=lambda w: order[w.kind])), rules).as_dict()
