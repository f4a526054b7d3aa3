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
    [robust]     mode = "worst" | "mean", tolerance = {k3 = 0.15, ...}, samples, check_points, and
                 [[robust.cases]] name = "laden", m2 = 400.0, weight = 1.0 (design/tables/robust.py)
    [[events]]   name = "jump", road = "jump" | "pothole" | "file.csv", speed = 20.0: metrics
                 <name>.peak_motor_rattle, .end_stop_force, ... (design/tables/events.py)

Everything is validated when loaded; the first problem raises :class:`~mounttune.errors.InputError`
naming the key, echoing the value and stating the rule (the CLI prints it as one line, exit 2).
Each table has its parser in ``mounttune.design.tables`` (``car``, ``road``, ``metrics``,
``variables``, ``optimizer``, ``baselines``, ``report``); :func:`mounttune.parse_study` runs them in order.

Metrics (SI units): every RMS output of the quarter car (``contact_force`` N, ``body_accel`` m/s²,
``body_accel_wk`` m/s², ``suspension_travel`` m, ``motor_rattle`` m, ``mount_force`` N, ...) and the
derived ``dynamic_load_ratio`` (RMS contact force / static wheel load, –) and ``mount_sag``
(static mount deflection m3·g/k3, m). With several operating points an objective is the RMS of the
weighted mean square, sqrt(Σ wᵢ σᵢ² / Σ wᵢ); a constraint must hold at every operating point.

Vehicle studies (``[car] model = "vehicle"``, ``docs/vehicle.md``): ``vehicle``, ``preset``, ``motor``,
``tracks``, corner values shared or per axle, and an optional ``seat`` (a preset name such as
``"driver"`` or a ``[car.seat]`` table with ``preset``, ``k``, ``c``, ``mass``, ``x``, ``y``, read by
``mounttune.models.vehicle.seat_from_table``), which adds the seat metrics
(``mounttune.metrics.vehicle_metrics.SEAT_METRICS``, ISO 2631-1 comfort at the seat).

Mounts (suspended motor only; ``docs/mounts.md``): ``[car.mount]`` is a layout and its coefficients
(``layout = "kelvin-voigt" | "generalised-maxwell" | "inerter-parallel" | "inerter-series"``, as
``mounttune.models.mounts.mount_from_table`` reads them), or ``mount = "file.toml"`` in ``[car]``
names a mount file (as ``mounttune fit-mount --out`` writes it; the path is relative to the study
file). k3 and c3 stay the design parameters: for a generalised Maxwell mount they scale its
stiffnesses and dampings (the "stiffness scale" and "damping scale"); when ``[car]`` sets neither,
the mount's nominal values (k3 = k0, c3 = c0 + Σc_i) reproduce it as written. An inerter's b3 (kg)
is the mount's ``b3`` unless ``[car]`` sets ``b3``; with an inerter layout ``[variables.b3]`` makes it
a design variable (the series layout needs b3 > 0, so its bounds must be > 0).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..metrics.vehicle_metrics import SEAT_METRICS
from ..metrics.vehicle_metrics import metric_names as vehicle_metric_names
from ..models.quarter import QuarterCar
from ..models.vehicle import AXLE_FIELDS, AXLES, VehicleSpec
from ..optimizers.contract import Settings, Variable
from ..simulate.events import Event
from ..units import axle_parameter
from .tables._common import keys, number, string, table
from .tables.baselines import BASELINE_KINDS, Baseline, parse_baselines
from .tables.car import parse_car, parse_vehicle_car, vehicle_file_named
from .tables.metrics import (
    Constraint,
    check_finite_metrics,
    check_finite_vehicle_metrics,
    check_seat_metrics,
    metric_names,
    parse_constraints,
    parse_objectives,
)
from .tables.optimizer import parse_optimizer
from .tables.report import DEFAULT_TOLERANCE, parse_report_tolerance  # noqa: F401 (DEFAULT_TOLERANCE: report/compare.py)
from .inputs import InputFile, recording
from .robust import RobustSpec
from .tables.events import event_metric_names, parse_events
from .tables.robust import parse_robust
from .tables.road import OperatingPoint, parse_road
from .tables.variables import DESIGN_VARIABLES, parse_variables, parse_vehicle_variables

# importable from here as before: report/compare.py reads its designs file with these
from .tables._common import keys as _keys, number as _float, string as _str, table as _table  # noqa: F401
from .tables.road import parse_point as _point  # noqa: F401

__all__ = [
    "Baseline", "BASELINE_KINDS", "check_name", "check_seed", "Constraint", "DESIGN_VARIABLES", "load_study",
    "metric_names", "NAME_MAX_BYTES", "OperatingPoint", "parse_study", "SEED_LIMIT", "Study", "TOP_KEYS",
    "vehicle_file_named",
]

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
    name = string(field, value)
    if not name or any(ch in name for ch in "/\\") or name in (".", ".."):
        raise InputError(field, name, "be a non-empty name without path separators")
    if any(ord(ch) < 32 or ord(ch) == 127 for ch in name):
        raise InputError(field, name, "not contain control characters (it names the results folder)")
    if len(name.encode("utf-8")) > NAME_MAX_BYTES:
        raise InputError(field, f"a name of {len(name.encode('utf-8'))} bytes", f"be at most {NAME_MAX_BYTES} bytes long (it names the results folder)")
    return name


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
    # the [robust] table: tolerances and load cases every design is evaluated over (None: nominal only)
    robust: RobustSpec | None = None
    # the [[events]] tables: transient events whose peaks are metrics <event>.<quantity>
    events: tuple[Event, ...] = ()
    # the files the study read besides itself (mount, vehicle, road profiles), with their contents' sha256
    inputs: tuple[InputFile, ...] = ()

    @property
    def model(self) -> str:
        """``"vehicle"`` or ``"quarter"``."""
        return "vehicle" if self.vehicle is not None else "quarter"

    @property
    def variable_names(self) -> tuple[str, ...]:
        """Names of the design variables, in the study's order."""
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
        """The road as front.json records it: the first point's class and speed, and every point when there are several."""
        first = self.road[0]
        out: dict[str, Any] = {"class": first.road_class, "speed": first.speed}
        if len(self.road) > 1:
            out["points"] = [p.as_dict() for p in self.road]
        return out


# ----- parsing ------------------------------------------------------------------------------------
TOP_KEYS = (
    "name", "description", "seed", "car", "road", "objectives", "constraints", "variables", "optimizer",
    "baselines", "reference_point", "report", "robust", "events",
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
    >>> study = load_study(str(resources.files("mounttune") / "studies" / "default.toml"))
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
        The study's tables as ``tomllib.loads`` returns them.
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
    with recording() as inputs:  # the files it reads besides itself, with their contents' sha256
        study = _parse_study(data, default_name, path)
    return replace(study, inputs=tuple(inputs))


def _parse_study(data: Mapping[str, Any], default_name: str, path: Path | None) -> Study:
    keys("study", data, TOP_KEYS)
    name = check_name("name", data.get("name", default_name))
    description = string("description", data.get("description", ""))
    seed = check_seed("seed", data.get("seed", 0))
    car_table = table("car", data.get("car", {}))
    model = string("car.model", car_table.get("model", "quarter"))
    if model not in ("quarter", "vehicle"):
        raise InputError("car.model", model, "be quarter or vehicle")
    road = parse_road(table("road", data.get("road", {"class": "C", "speed": 20.0})))
    vehicle: VehicleSpec | None = None
    tracks = "independent"
    if model == "vehicle":
        car, label, vehicle, tracks = parse_vehicle_car(car_table, path)
        metrics = vehicle_metric_names(vehicle, car.motor)
        default_objectives = ["contact_force_worst", "cg_accel"]
    else:
        car, label = parse_car(car_table, path)
        metrics = metric_names(car.motor)
        default_objectives = ["contact_force", "body_accel"]
    if vehicle is not None:  # a seat metric without a seat: say how to add the seat
        metrics += [m for m in SEAT_METRICS if m not in metrics]
    events: tuple[Event, ...] = ()
    if "events" in data:
        if vehicle is not None:
            raise InputError("events", "a vehicle study", "be in a quarter-car study (events in vehicle studies are not supported yet: "
                             "a whole-vehicle run per design and scenario is too slow for a study; `mounttune simulate` runs one)")
        events = parse_events(data["events"], path, _rattle_space(data.get("constraints", {})), car.motor)
        metrics = metrics + event_metric_names(events)
    objectives = parse_objectives(data.get("objectives", default_objectives), metrics)
    constraints = parse_constraints(table("constraints", data.get("constraints", {})), metrics)
    if vehicle is not None:
        check_seat_metrics(objectives, constraints, vehicle)
        check_finite_vehicle_metrics(objectives, constraints, vehicle, car.motor, road, tracks)
        variables = parse_vehicle_variables(table("variables", data.get("variables", {})), car.motor)
    else:
        check_finite_metrics(objectives, constraints, car)
        variables = parse_variables(table("variables", data.get("variables", {})), car)
    optimizer, settings = parse_optimizer(table("optimizer", data.get("optimizer", {})), objectives)
    baselines = parse_baselines(table("baselines", data.get("baselines", {})), variables, car)
    reference = _reference_point(data.get("reference_point"), objectives, baselines)
    robust = parse_robust(data["robust"], variables, car, model) if "robust" in data else None
    report = table("report", data.get("report", {}))
    if robust is not None and "tolerance" not in report:  # the report's box is the robust one's, on the variables
        report = {**report, "tolerance": {k: v for k, v in robust.tolerance.items() if k in {x.name for x in variables}}}
    tolerance = parse_report_tolerance(report, variables)
    return Study(
        name, description, car, label, road, objectives, constraints, variables, optimizer, settings, seed,
        baselines, reference, path, tolerance, vehicle, tracks, robust, events,
    )


def _rattle_space(constraints: Any) -> float | None:
    """The rattle space (m) a study's constraints state: the limit of a constraint on motor_rattle
    (a 3σ bound is the space the motor has), None without one; read before the constraints are
    validated (the events' metrics must be known first), so anything odd is left to that check."""
    if not isinstance(constraints, dict):
        return None
    for c in constraints.values():
        if isinstance(c, dict) and c.get("metric") == "motor_rattle" and isinstance(c.get("max"), (int, float)) and not isinstance(c.get("max"), bool):
            return float(c["max"]) if c["max"] > 0 else None
    return None


def _reference_point(ref: Any, objectives: tuple[str, ...], baselines: tuple[Baseline, ...]) -> tuple[float, ...] | str | None:
    """The top-level ``reference_point``: a baseline's name, one number per objective, or None."""
    if isinstance(ref, str):
        names = [b.name for b in baselines]
        if ref not in names:
            raise InputError("reference_point", ref, "name one of the study's baselines (" + ", ".join(names) + ") or list one number per objective")
        return ref
    if ref is not None:
        if not isinstance(ref, list) or len(ref) != len(objectives):
            raise InputError("reference_point", ref, f"be a list of {len(objectives)} numbers, one per objective, or a baseline's name")
        return tuple(number(f"reference_point[{i}]", v) for i, v in enumerate(ref))
    return None
