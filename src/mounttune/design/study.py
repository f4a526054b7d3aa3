"""Study files: what to tune, against what road, for which objectives, under which constraints.

A study is a TOML file (see ``studies/default.toml`` and ``docs/optimisation.md``)::

    name = "default"            # optional; defaults to the file's stem
    seed = 1
    [car]        preset = "seed-low", motor = "suspended", and any seed parameter to override (SI);
                 mount = "mount.toml" (a mount file, relative to the study file) or a [car.mount] table
    [road]       class = "C", speed = 20.0          (or points = [{class, speed, weight}, ...])
    objectives = ["contact_force", "body_accel"]   # metric names, all minimised
    [constraints.<name>]  metric = "motor_rattle", sigma = 3.0, max = 0.015
    [variables.<seed name>] low = ..., high = ..., scale = "log" | "linear"
    [optimizer]  method = "grid" | "ipopt" | "optuna" | "scipy"; settings in [optimizer.<method>]
    [baselines]  include = ["integral", "detached"]; [[baselines.designs]] name = "...", k3 = ...,
                 and optionally mount = { layout = "kelvin-voigt" } (the design with another mount)
    [report.tolerance]  k3 = 0.15, c3 = 0.20   # relative tolerance box of the report's robustness check

Everything is validated when loaded; the first problem raises :class:`~mounttune.errors.InputError`
naming the key, echoing the value and stating the rule (the CLI prints it as one line, exit 2).

Metrics (SI units): every RMS output of the quarter car (``contact_force`` N, ``body_accel`` m/s²,
``body_accel_wk`` m/s², ``suspension_travel`` m, ``motor_rattle`` m, ``mount_force`` N, ...) and the
derived ``dynamic_load_ratio`` (RMS contact force / static wheel load, –) and ``mount_sag``
(static mount deflection m3·g/k3, m). With several operating points an objective is the RMS of the
weighted mean square, sqrt(Σ wᵢ σᵢ² / Σ wᵢ); a constraint must hold at every operating point.

Vehicle studies (``[car] model = "vehicle"``, ``docs/vehicle.md``): ``vehicle``, ``preset``, ``motor``,
``tracks``, corner values shared or per axle, and an optional ``seat`` (a preset name such as
``"driver"`` or a ``[car.seat]`` table with ``preset``, ``k``, ``c``, ``mass``, ``x``, ``y``, read by
:func:`~mounttune.models.vehicle.seat_from_table`), which adds the seat metrics
(:data:`~mounttune.metrics.vehicle_metrics.SEAT_METRICS`, ISO 2631-1 comfort at the seat).

Mounts (suspended motor only; ``docs/mounts.md``): ``[car.mount]`` is a layout and its coefficients
(``layout = "kelvin-voigt" | "generalised-maxwell" | "inerter-parallel" | "inerter-series"``, as
:func:`~mounttune.models.mounts.mount_from_table` reads them), or ``mount = "file.toml"`` in ``[car]``
names a mount file (as ``mounttune fit-mount --out`` writes it; the path is relative to the study
file). k3 and c3 stay the design parameters: for a generalised Maxwell mount they scale its
stiffnesses and dampings (the "stiffness scale" and "damping scale"); when ``[car]`` sets neither,
the mount's nominal values (k3 = k0, c3 = c0 + Σc_i) reproduce it as written. An inerter's b3 (kg)
is the mount's ``b3`` unless ``[car]`` sets ``b3``; with an inerter layout ``[variables.b3]`` makes it
a design variable (the series layout needs b3 > 0, so its bounds must be > 0).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..metrics.comfort import WK_OUTPUT
from ..metrics.derived import DERIVED
from ..metrics.vehicle_exact import TRACKS
from ..metrics.vehicle_metrics import SEAT_METRICS
from ..metrics.vehicle_metrics import metric_names as vehicle_metric_names
from ..metrics.vehicle_metrics import metric_sources as vehicle_metric_sources
from ..metrics.vehicle_rms import vehicle_rms
from ..models.mounts import Mount, mount_from_table
from ..models.quarter import (
    MOTOR_POSITIONS,
    PRESETS,
    QuarterCar,
    preset,
)
from ..models.vehicle import (
    AXLE_FIELDS,
    AXLES,
    PRESET_NOTES,
    SEAT_PRESETS,
    Seat,
    VehicleSpec,
    load_vehicle,
    seat_from_table,
    vehicle_preset,
)
from ..optimizers.contract import Settings, Variable, get_optimizer, optimizer_names
from ..road.spectrum import ISO_CLASSES, RoadSpectrum
from ..units import PARAMETERS, QUANTITIES, axle_parameter

__all__ = [
    "Baseline", "BASELINE_KINDS", "check_name", "check_seed", "Constraint", "DESIGN_VARIABLES", "load_study",
    "metric_names", "NAME_MAX_BYTES", "OperatingPoint", "parse_study", "SEED_LIMIT", "Study", "TOP_KEYS",
    "vehicle_file_named",
]

DESIGN_VARIABLES: tuple[str, ...] = ("k3", "c3", "k1", "k2", "c2", "m3", "b3")
# a vehicle study's design variables: the shared value (both axles) or one axle's
VEHICLE_VARIABLES: tuple[str, ...] = tuple(
    f"{p}{suffix}" for p in ("k3", "c3", "k2", "c2") for suffix in ("", "_front", "_rear")
)
BASELINE_KINDS: tuple[str, ...] = ("integral", "detached", "nominal")
# the report's robustness box when a study gives no [report.tolerance]: rubber mounts vary with
# temperature, ageing and production; ±15 % stiffness and ±20 % damping are typical spreads
DEFAULT_TOLERANCE: dict[str, float] = {"k3": 0.15, "c3": 0.20}

SEED_LIMIT = 2**32  # numpy's SeedSequence-free legacy seeding, scipy and optuna all take 0 <= seed < 2**32
NAME_MAX_BYTES = 255  # a study name becomes a directory name (results/<name>): NAME_MAX of common file systems


def check_seed(field: str, value: Any) -> int:
    """``value`` if it is an integer with 0 ≤ value < 2³², else :class:`InputError` naming ``field``.

    The one seed rule of mounttune: the study parser (``seed``) and the command line (``--seed``)
    both use it, so a seed the optimisers' random generators reject never reaches them.

    Examples
    --------
    >>> check_seed("seed", 7)
    7
    >>> check_seed("--seed", -5)
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: --seed must be an integer with 0 <= seed < 2**32, got -5
    """
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < SEED_LIMIT:
        raise InputError(field, value, "be an integer with 0 <= seed < 2**32")
    return value


def check_name(field: str, value: Any) -> str:
    """``value`` if it can name a results folder: a non-empty string of at most 255 UTF-8 bytes,
    without path separators or control characters (NUL), other than ``.`` and ``..``."""
    name = _str(field, value)
    if not name or any(ch in name for ch in "/\\") or name in (".", ".."):
        raise InputError(field, name, "be a non-empty name without path separators")
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in name):
        raise InputError(field, name, "not contain control characters (it names the results folder)")
    if len(name.encode("utf-8")) > NAME_MAX_BYTES:
        raise InputError(field, f"a name of {len(name.encode('utf-8'))} bytes", f"be at most {NAME_MAX_BYTES} bytes long (it names the results folder)")
    return name


def metric_names(motor: str) -> list[str]:
    """Every metric name a study on the ``motor`` structure may use."""
    car = QuarterCar(motor, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    return car.output_names() + [WK_OUTPUT] + [d.name for d in DERIVED.values() if motor in d.motors]


@dataclass(frozen=True)
class OperatingPoint:
    """An ISO 8608 road class at a speed (m/s), with a weight in the robust mean square."""

    road_class: str
    speed: float
    weight: float = 1.0

    def spectrum(self) -> RoadSpectrum:
        return RoadSpectrum.iso(self.road_class, self.speed)

    def as_dict(self) -> dict[str, Any]:
        return {"class": self.road_class, "speed": self.speed, "weight": self.weight}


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


@dataclass(frozen=True)
class Baseline:
    """A design to compare the front with: the integral or detached motor, or listed values."""

    name: str
    kind: str  # "integral", "detached" or "design"
    values: dict[str, float] = field(default_factory=dict)
    mount: Mount | None = None  # a listed design's own mount layout (None: the study car's)


@dataclass(frozen=True)
class Study:
    """A validated study; see the module docstring. SI units throughout.

    Attributes
    ----------
    name, description : str
        Study name (the results folder) and free text.
    car : QuarterCar
        The study car at its nominal values; ``car_label`` says where they come from.
    road : tuple of OperatingPoint
        ISO 8608 class, speed (m/s) and weight of each operating point.
    objectives : tuple of str
        Metric names, all minimised.
    constraints : tuple of Constraint
        ``sigma × metric ≤ max`` at every operating point.
    variables : tuple of Variable
        Design variables with bounds (SI units) and scale.
    optimizer, settings, seed
        The default optimiser, every optimiser's typed settings, and the seed.
    baselines : tuple of Baseline
        Designs the front is compared with.

    Examples
    --------
    >>> study = parse_study({"variables": {"k3": {"low": 1e4, "high": 1e5}}})
    >>> study.name, study.car.motor, [b.name for b in study.baselines]
    ('study', 'suspended', ['integral', 'detached'])
    """

    name: str
    description: str
    car: QuarterCar
    car_label: str
    road: tuple[OperatingPoint, ...]
    objectives: tuple[str, ...]
    constraints: tuple[Constraint, ...]
    variables: tuple[Variable, ...]
    optimizer: str
    settings: dict[str, Settings]  # every registered optimiser's, from [optimizer.<method>] or defaults
    seed: int
    baselines: tuple[Baseline, ...]
    reference_point: tuple[float, ...] | str | None = None  # objective values, or a baseline's name
    path: Path | None = None
    # relative tolerance (dimensionless, ±) per design variable for the report's robustness box
    tolerance: dict[str, float] = field(default_factory=dict)
    # a vehicle study ([car] model = "vehicle"): the whole car at its nominal values, and its tracks;
    # ``car`` is then the quarter-car preset of its corners (for display)
    vehicle: VehicleSpec | None = None
    tracks: str = "independent"

    @property
    def model(self) -> str:
        """``"vehicle"`` or ``"quarter"``."""
        return "vehicle" if self.vehicle is not None else "quarter"

    @property
    def variable_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def fixed_params(self) -> dict[str, float]:
        """The model parameters that are not design variables, by seed name (SI units); for a
        vehicle study the vehicle's fields (and per-axle values as ``<field>_front``/``_rear``)
        and, with a seat, ``seat_k``, ``seat_c``, ``seat_mass``, ``seat_x``, ``seat_y``."""
        if self.vehicle is not None:
            v = self.vehicle
            tuned = {n.rpartition("_")[0] if axle_parameter(n) else n for n in self.variable_names}
            out = {k: float(getattr(v, k)) for k in ("sprung_mass", "pitch_inertia", "roll_inertia", "lf", "lr", "track", "m_wheel", "m_motor", *AXLE_FIELDS[1:])
                   if k not in tuned}
            out |= {f"{k}_{a}": float(x) for a in AXLES for k, x in getattr(v, a).items() if k not in tuned}
            if v.seat is not None:  # seat_k, seat_c, seat_mass, seat_x, seat_y (units.SEAT_PARAMETERS)
                out |= {f"seat_{k}": float(getattr(v.seat, k)) for k in ("k", "c", "mass", "x", "y")}
            return out
        used = self.car.parameter_names()
        return {k: float(self.car.value_of(k)) for k in used if k not in self.variable_names}

    def optimizer_settings(self, method: str | None = None) -> Settings:
        """The typed settings of optimiser ``method`` (default: the study's own)."""
        return self.settings[method or self.optimizer]

    def road_dict(self) -> dict[str, Any]:
        first = self.road[0]
        out: dict[str, Any] = {"class": first.road_class, "speed": first.speed}
        if len(self.road) > 1:
            out["points"] = [p.as_dict() for p in self.road]
        return out


# ----- parsing ------------------------------------------------------------------------------------
TOP_KEYS = (
    "name", "description", "seed", "car", "road", "objectives", "constraints", "variables", "optimizer",
    "baselines", "reference_point", "report",
)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; raise :class:`InputError` on any problem.

    Parameters
    ----------
    path : str or Path
        A TOML study file (layout in the module docstring and ``docs/optimisation.md``).

    Returns
    -------
    Study
        The validated study; its name defaults to the file's stem.

    Examples
    --------
    >>> from importlib import resources
    >>> study = load_study(str(resources.files("mounttune") / "data" / "default.toml"))
    >>> study.objectives, [v.name for v in study.variables]
    (('contact_force', 'body_accel'), ['k3', 'c3'])
    """
    p = Path(path)
    if not p.is_file():
        raise InputError("study", str(path), "be an existing TOML file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InputError("study", str(path), f"be valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise InputError("study", str(path), "be a UTF-8 text TOML file") from None
    return parse_study(data, default_name=p.stem, path=p)


def parse_study(data: Mapping[str, Any], default_name: str = "study", path: Path | None = None) -> Study:
    """Validate a study given as a dict (the parsed TOML).

    Parameters
    ----------
    data : mapping
        The study's tables as :func:`tomllib.loads` returns them.
    default_name : str
        Name used when ``data`` has no ``name``.
    path : Path, optional
        The file it came from (kept for provenance).

    Returns
    -------
    Study
        The validated study.

    Examples
    --------
    >>> parse_study({"objectives": ["nonsense"], "variables": {"k3": {"low": 1e4, "high": 1e5}}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mounttune.errors.InputError: objectives must be one of contact_force, ..., got 'nonsense'
    """
    _keys("study", data, TOP_KEYS)
    name = check_name("name", data.get("name", default_name))
    description = _str("description", data.get("description", ""))
    seed = check_seed("seed", data.get("seed", 0))
    car_table = _table("car", data.get("car", {}))
    model = _str("car.model", car_table.get("model", "quarter"))
    if model not in ("quarter", "vehicle"):
        raise InputError("car.model", model, "be quarter or vehicle")
    road = _road(_table("road", data.get("road", {"class": "C", "speed": 20.0})))
    vehicle: VehicleSpec | None = None
    tracks = "independent"
    if model == "vehicle":
        car, label, vehicle, tracks = _vehicle_car(car_table, path)
        metrics = vehicle_metric_names(vehicle, car.motor)
        default_objectives = ["contact_force_worst", "cg_accel"]
    else:
        car, label = _car(car_table, path)
        metrics = metric_names(car.motor)
        default_objectives = ["contact_force", "body_accel"]
    if vehicle is not None:  # a seat metric without a seat: say how to add the seat
        metrics += [m for m in SEAT_METRICS if m not in metrics]
    objectives = _objectives(data.get("objectives", default_objectives), metrics)
    constraints = _constraints(_table("constraints", data.get("constraints", {})), metrics)
    if vehicle is not None:
        _check_seat_metrics(objectives, constraints, vehicle)
        _check_finite_vehicle_metrics(objectives, constraints, vehicle, car.motor, road, tracks)
        variables = _vehicle_variables(_table("variables", data.get("variables", {})), car.motor)
    else:
        _check_finite_metrics(objectives, constraints, car)
        variables = _variables(_table("variables", data.get("variables", {})), car)
    optimizer, settings = _optimizer(_table("optimizer", data.get("optimizer", {})), objectives)
    baselines = _baselines(_table("baselines", data.get("baselines", {})), variables, car)
    ref = data.get("reference_point")
    reference: tuple[float, ...] | str | None = None
    if isinstance(ref, str):
        names = [b.name for b in baselines]
        if ref not in names:
            raise InputError("reference_point", ref, "name one of the study's baselines (" + ", ".join(names) + ") or list one number per objective")
        reference = ref
    elif ref is not None:
        if not isinstance(ref, list) or len(ref) != len(objectives):
            raise InputError("reference_point", ref, f"be a list of {len(objectives)} numbers, one per objective, or a baseline's name")
        reference = tuple(_float(f"reference_point[{i}]", v) for i, v in enumerate(ref))
    tolerance = _report_tolerance(_table("report", data.get("report", {})), variables)
    return Study(
        name, description, car, label, road, objectives, constraints, variables, optimizer, settings, seed,
        baselines, reference, path, tolerance, vehicle, tracks,
    )


def _report_tolerance(t: dict[str, Any], variables: tuple[Variable, ...]) -> dict[str, float]:
    """The ``[report]`` table: ``tolerance`` = {design variable: relative tolerance in [0, 1)}.

    Without ``[report.tolerance]`` the defaults of :data:`DEFAULT_TOLERANCE` apply to those of its
    variables the study tunes (none, if it tunes neither k3 nor c3).
    """
    _keys("report", t, ("tolerance",))
    names = [v.name for v in variables]
    if "tolerance" not in t:  # k3_front, k3_rear take k3's default
        shared = {k: v for k, v in DEFAULT_TOLERANCE.items() if k in names}
        return shared | {n: DEFAULT_TOLERANCE[n.rpartition("_")[0]] for n in names if axle_parameter(n) and n.rpartition("_")[0] in DEFAULT_TOLERANCE}
    tol = _table("report.tolerance", t["tolerance"])
    out: dict[str, float] = {}
    for key, value in tol.items():
        if key not in names:
            raise InputError("report.tolerance key", key, "be one of the study's variables (" + ", ".join(names) + ")")
        v = _float(f"report.tolerance.{key}", value, nonnegative=True)
        if not v < 1.0:
            raise InputError(f"report.tolerance.{key}", value, "be a relative tolerance >= 0 and < 1 (0.15 is ±15 %)")
        out[key] = v
    return out


def _keys(where: str, table: Mapping[str, Any], allowed: tuple[str, ...] | list[str]) -> None:
    for key in table:
        if key not in allowed:
            raise InputError(f"{where} key", key, "be one of " + ", ".join(allowed))


def _table(where: str, value: Any) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise InputError(where, value, "be a table")
    return value


def _str(where: str, value: Any) -> str:
    if not isinstance(value, str):
        raise InputError(where, value, "be a string")
    return value


def _int(where: str, value: Any, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(where, value, "be an integer")
    if minimum is not None and value < minimum:
        raise InputError(where, value, f"be an integer >= {minimum}")
    return value


def _float(where: str, value: Any, positive: bool = False, nonnegative: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(where, value, "be a number")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(where, value, "be a finite number")
    if positive and not v > 0:
        raise InputError(where, value, "be a number > 0")
    if nonnegative and not v >= 0:
        raise InputError(where, value, "be a number >= 0")
    return v


def _mount(value: Any, path: Path | None) -> tuple[Mount, str]:
    """The ``mount`` of ``[car]``: a table (``car.mount.<key>`` in messages) or a mount file's path
    relative to the study file (``car.mount = '<path>': <key in the file>`` in messages)."""
    if isinstance(value, dict):
        return mount_from_table(value, where="car.mount"), "[car.mount]"
    if not isinstance(value, str) or not value:
        raise InputError("car.mount", value, "be a [car.mount] table (layout and coefficients) or a mount file's path")
    file = Path(value) if path is None else path.parent / value
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else "not UTF-8"
        raise InputError("car.mount", value, f"name a readable mount file relative to the study file ({file}: {why})") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError("car.mount", value, f"name a valid TOML mount file ({exc})") from None
    try:
        return mount_from_table(table, where="mount"), value
    except InputError as exc:
        raise InputError(f"car.mount = {value!r}: {exc.field}", exc.value, exc.rule) from None


def _car(t: dict[str, Any], path: Path | None = None) -> tuple[QuarterCar, str]:
    if "seat" in t:
        raise InputError("car.seat", t["seat"], 'be given only for a vehicle study ([car] model = "vehicle"): the quarter car has no seat')
    _keys("car", t, ("model", "preset", "motor", "mount") + tuple(PARAMETERS))
    motor = _str("car.motor", t.get("motor", "suspended"))
    if motor not in MOTOR_POSITIONS:
        raise InputError("car.motor", motor, "be one of " + ", ".join(MOTOR_POSITIONS))
    overrides = {}
    for k in PARAMETERS:
        if k in t:
            zero_ok = PARAMETERS[k].zero_allowed
            overrides[k] = _float(f"car.{k}", t[k], positive=not zero_ok, nonnegative=zero_ok)
    mount: Mount | None = None
    nominal: dict[str, float] = {}
    if "mount" in t:
        if motor != "suspended":
            raise InputError("car.mount", t["mount"], f"be given only for a suspended motor (car.motor is {motor!r})")
        mount, source = _mount(t["mount"], path)
        # the study's own k3, c3 win; otherwise the values that reproduce the mount as written
        nominal = {k: v for k, v in mount.nominal().items() if k not in overrides}
    if "b3" in overrides:
        if mount is None or not mount.has_inerter:
            raise InputError("car.b3", overrides["b3"], "be given only with an inerter mount layout ([car.mount] layout inerter-parallel or inerter-series)")
        mount.check_inertance(overrides["b3"], "car.b3")
    if "preset" in t or not overrides:
        name = _str("car.preset", t.get("preset", "seed-low"))
        if name not in PRESETS:
            raise InputError("car.preset", name, "be one of " + ", ".join(PRESETS))
        car = preset(name, motor, **overrides)
        label = name + (" with " + ", ".join(f"{k}={v:g}" for k, v in overrides.items()) if overrides else "")
    else:
        needed = QuarterCar(motor, 1, 1, 1, 1, 1, 1, 1, 1, 1).parameter_names()
        missing = [k for k in needed if k not in overrides and k not in nominal]
        if missing:
            raise InputError(f"car.{missing[0]}", None, "be given when no preset is named")
        values: dict[str, Any] = {k: overrides.get(k, 0.0) for k in PARAMETERS if k != "b3"}
        car = QuarterCar(motor, **values, b3=overrides.get("b3"))  # b3 None: the mount's own inertance
        label = "explicit parameters"
    if mount is not None:
        car = replace(car, mount=mount).with_(**nominal)
        label += f"; {mount.layout} mount from {source}" + (
            " at " + ", ".join(f"{k}={v:g}" for k, v in nominal.items()) if nominal else ""
        )
    return car.validated(), label


def _road(t: dict[str, Any]) -> tuple[OperatingPoint, ...]:
    if "points" in t:
        _keys("road", t, ("points",))
        pts = t["points"]
        if not isinstance(pts, list) or not pts:
            raise InputError("road.points", pts, "be a non-empty list of {class, speed, weight} tables")
        out = []
        for i, p in enumerate(pts):
            p = _table(f"road.points[{i}]", p)
            _keys(f"road.points[{i}]", p, ("class", "speed", "weight"))
            out.append(_point(f"road.points[{i}]", p, weighted=True))
        return tuple(out)
    _keys("road", t, ("class", "speed"))
    return (_point("road", t, weighted=False),)


def _point(where: str, t: dict[str, Any], weighted: bool) -> OperatingPoint:
    cls = _str(f"{where}.class", t.get("class", "C"))
    if cls not in ISO_CLASSES:
        raise InputError(f"{where}.class", cls, "be one of " + ", ".join(ISO_CLASSES))
    speed = _float(f"{where}.speed", t.get("speed", 20.0), positive=True)
    weight = _float(f"{where}.weight", t.get("weight", 1.0), positive=True) if weighted else 1.0
    return OperatingPoint(cls, speed, weight)


def _objectives(value: Any, metrics: list[str]) -> tuple[str, ...]:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise InputError("objectives", value, "be a non-empty list of metric names")
    out = []
    for v in value:
        v = _str("objectives", v)
        if v not in metrics:
            raise InputError("objectives", v, "be one of " + ", ".join(metrics))
        if v in out:
            raise InputError("objectives", v, "be listed once")
        out.append(v)
    return tuple(out)


def _constraints(t: dict[str, Any], metrics: list[str]) -> tuple[Constraint, ...]:
    out = []
    for name, c in t.items():
        c = _table(f"constraints.{name}", c)
        _keys(f"constraints.{name}", c, ("metric", "max", "sigma", "description"))
        if "metric" not in c or "max" not in c:
            raise InputError(f"constraints.{name}", c, "give both metric and max")
        metric = _str(f"constraints.{name}.metric", c["metric"])
        if metric not in metrics:
            raise InputError(f"constraints.{name}.metric", metric, "be one of " + ", ".join(metrics))
        limit = _float(f"constraints.{name}.max", c["max"], positive=True)
        sigma = _float(f"constraints.{name}.sigma", c.get("sigma", 1.0), positive=True)
        out.append(Constraint(name, metric, limit, sigma, _str(f"constraints.{name}.description", c.get("description", ""))))
    return tuple(out)


VEHICLE_CAR_KEYS: tuple[str, ...] = ("model", "vehicle", "preset", "motor", "tracks", "seat") + tuple(
    f"{p}{suffix}" for p in AXLE_FIELDS[1:] for suffix in ("", "_front", "_rear")
)


def _vehicle_car(t: dict[str, Any], path: Path | None) -> tuple[QuarterCar, str, VehicleSpec, str]:
    """The ``[car]`` table of a vehicle study: the corner car (a quarter-car preset, for display), its
    label, the vehicle at its nominal values and the tracks (``correlated`` | ``independent``).

    ``vehicle`` is a preset (small-ev, decoupled) or a vehicle file (TOML, relative to the study
    file, :func:`~mounttune.models.vehicle.load_vehicle`); ``preset`` the quarter-car preset of the
    corners; corner values (k1 … c3, shared or ``_front``/``_rear``) override either.
    """
    _keys("car", t, VEHICLE_CAR_KEYS)
    motor = _str("car.motor", t.get("motor", "suspended"))
    if motor not in MOTOR_POSITIONS:
        raise InputError("car.motor", motor, "be one of " + ", ".join(MOTOR_POSITIONS))
    corner_preset = _str("car.preset", t.get("preset", "seed-low"))
    if corner_preset not in PRESETS:
        raise InputError("car.preset", corner_preset, "be one of " + ", ".join(PRESETS))
    tracks = _str("car.tracks", t.get("tracks", "independent"))
    if tracks not in TRACKS:
        raise InputError("car.tracks", tracks, "be one of " + ", ".join(TRACKS))
    overrides: dict[str, float] = {}
    for key in VEHICLE_CAR_KEYS[6:]:
        if key in t:
            base = key.rpartition("_")[0] if axle_parameter(key) else key
            zero_ok = PARAMETERS[base].zero_allowed
            overrides[key] = _float(f"car.{key}", t[key], positive=not zero_ok, nonnegative=zero_ok)
    name = _str("car.vehicle", t.get("vehicle", "small-ev"))
    if name in PRESET_NOTES:
        spec = vehicle_preset(name, corner_preset, motor)
        label = f"{name} body, {corner_preset} corners"
    elif name.endswith(".toml"):
        file = Path(name) if path is None else path.parent / name
        try:
            spec = load_vehicle(file, motor)
        except InputError as exc:
            raise InputError(f"car.vehicle = {name!r}: {exc.field}", exc.value, exc.rule) from None
        label = f"vehicle file {name}"
    else:
        raise InputError("car.vehicle", name, "be " + ", ".join(PRESET_NOTES) + " or a vehicle file (.toml, relative to the study file)")
    try:
        spec = spec.with_(**overrides)
    except InputError as exc:
        raise InputError(f"car.{exc.field}", exc.value, exc.rule) from None
    if overrides:
        label += " with " + ", ".join(f"{k}={v:g}" for k, v in overrides.items())
    label += f", {tracks} tracks"
    if "seat" in t:  # the study's seat replaces a vehicle file's [seat]
        spec = spec.with_(seat=_seat(t["seat"]))
    if spec.seat is not None:
        label += "; " + seat_label(spec.seat)
    car = preset(corner_preset, motor, **{k: v for k, v in overrides.items() if k in PARAMETERS})
    return car.validated(), label, spec, tracks


def vehicle_file_named(data: Mapping[str, Any]) -> str | None:
    """The vehicle file a study's ``[car]`` names, as written (a path relative to the study file).

    Parameters
    ----------
    data : mapping
        The study's tables as :func:`tomllib.loads` returns them (a study :func:`parse_study` accepts).

    Returns
    -------
    str or None
        ``car.vehicle`` when it names a vehicle file (the rule of :func:`_vehicle_car`), else None
        (a quarter-car study, a vehicle preset, no ``vehicle`` key).
    """
    car = data.get("car")
    if not isinstance(car, Mapping) or car.get("model") != "vehicle":
        return None
    name = car.get("vehicle", "small-ev")
    if isinstance(name, str) and name not in PRESET_NOTES and name.endswith(".toml"):
        return name
    return None


def _seat(value: Any) -> Seat:
    """``[car] seat``: a preset name (:data:`~mounttune.models.vehicle.SEAT_PRESETS`) or a
    ``[car.seat]`` table (the fields of a vehicle file's ``[seat]``)."""
    if isinstance(value, str):
        if value not in SEAT_PRESETS:
            raise InputError("car.seat", value, "be a seat preset (" + ", ".join(SEAT_PRESETS) + ") or a [car.seat] table (preset, k, c, mass, x, y)")
        return SEAT_PRESETS[value]
    return seat_from_table(value, "car.seat", "[car.seat]")


def seat_label(seat: Seat) -> str:
    """The seat's name and values (SI units), as the study's car label and report list it."""
    return (f"seat {seat.name}: k = {seat.k:.6g} N/m, c = {seat.c:.6g} N·s/m, occupant {seat.mass:g} kg "
            f"at x = {seat.x:g} m, y = {seat.y:g} m from the body's mass centre")


def _check_seat_metrics(objectives: tuple[str, ...], constraints: tuple[Constraint, ...], spec: VehicleSpec) -> None:
    """A seat metric needs a seat: say how to add one (before the generic unknown-metric message)."""
    if spec.seat is not None:
        return
    for where, metric in [("objectives", o) for o in objectives] + [(f"constraints.{c.name}.metric", c.metric) for c in constraints]:
        if metric in SEAT_METRICS:
            raise InputError(where, metric, 'name a metric of the vehicle: seat metrics need a seat, add seat = "driver" '
                             "(or a [car.seat] table with k, c, mass, x, y) to [car]")


def _check_finite_vehicle_metrics(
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


def _vehicle_variables(t: dict[str, Any], motor: str) -> tuple[Variable, ...]:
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


def _check_finite_metrics(objectives: tuple[str, ...], constraints: tuple[Constraint, ...], car: QuarterCar) -> None:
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


def _variables(t: dict[str, Any], car: QuarterCar) -> tuple[Variable, ...]:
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
        v = _table(f"variables.{name}", v)
        _keys(f"variables.{name}", v, ("low", "high", "scale"))
        if "low" not in v or "high" not in v:
            raise InputError(f"variables.{name}", v, "give both low and high")
        param = PARAMETERS.get(name) or axle_parameter(name)
        zero_ok = param.zero_allowed if param is not None else False
        lo = _float(f"variables.{name}.low", v["low"], positive=not zero_ok, nonnegative=zero_ok)
        hi = _float(f"variables.{name}.high", v["high"], positive=True)
        if not lo < hi:
            raise InputError(f"variables.{name}", f"low={lo:g}, high={hi:g}", "have low < high")
        scale = _str(f"variables.{name}.scale", v.get("scale", "log"))
        if scale not in ("log", "linear"):
            raise InputError(f"variables.{name}.scale", scale, "be log or linear")
        if scale == "log" and lo <= 0:
            raise InputError(f"variables.{name}.low", lo, "be > 0 for a log scale")
        out.append(Variable(name, lo, hi, scale))
    return tuple(out)


def _optimizer(t: dict[str, Any], objectives: tuple[str, ...]) -> tuple[str, dict[str, Settings]]:
    """The method and every optimiser's settings; each settings class validates its own table."""
    names = optimizer_names()
    _keys("optimizer", t, ("method",) + names)
    method = _str("optimizer.method", t.get("method", "grid"))
    get_optimizer(method, "optimizer.method")
    settings: dict[str, Settings] = {}
    for opt in names:
        where = f"optimizer.{opt}"
        settings[opt] = get_optimizer(opt).settings.from_mapping(_table(where, t.get(opt, {})), where)
        settings[opt].check_objectives(objectives, where)  # scipy's objective and weights name them
    return method, settings


def _baselines(t: dict[str, Any], variables: tuple[Variable, ...], car: QuarterCar) -> tuple[Baseline, ...]:
    _keys("baselines", t, ("include", "designs"))
    inc = t.get("include", ["integral", "detached"] if car.motor == "suspended" else [car.motor])
    if not isinstance(inc, list):
        raise InputError("baselines.include", inc, "be a list of " + ", ".join(BASELINE_KINDS))
    out = []
    for k in inc:
        k = _str("baselines.include", k)
        if k not in BASELINE_KINDS:
            raise InputError("baselines.include", k, "be one of " + ", ".join(BASELINE_KINDS))
        if k in MOTOR_POSITIONS and car.motor != "suspended" and k != car.motor:
            # the motor mass of a 2-DOF car is lumped into m1 or m2: the other structure is unknown
            raise InputError("baselines.include", k, f"be {car.motor} or nominal for a {car.motor}-motor study car (use a suspended-motor car to compare structures)")
        out.append(Baseline(k, k if k != "nominal" else "design", {}))
    designs = t.get("designs", [])
    if not isinstance(designs, list):
        raise InputError("baselines.designs", designs, "be a list of tables (name and design-variable values)")
    names = {v.name for v in variables}
    for i, d in enumerate(designs):
        d = _table(f"baselines.designs[{i}]", d)
        _keys(f"baselines.designs[{i}]", d, ("name", "mount") + tuple(sorted(names)))
        nm = _str(f"baselines.designs[{i}].name", d.get("name", f"design {i + 1}"))
        vals = {k: _float(f"baselines.designs[{i}].{k}", v, positive=True) for k, v in d.items() if k not in ("name", "mount")}
        mount = None
        if "mount" in d:
            if car.motor != "suspended":
                raise InputError(f"baselines.designs[{i}].mount", d["mount"], "be given only for a suspended-motor study car")
            mount = mount_from_table(_table(f"baselines.designs[{i}].mount", d["mount"]), where=f"baselines.designs[{i}].mount")
        out.append(Baseline(nm, "design", vals, mount))
    seen = set()
    for b in out:
        if b.name in seen:
            raise InputError("baselines", b.name, "have distinct names")
        seen.add(b.name)
    return tuple(out)


