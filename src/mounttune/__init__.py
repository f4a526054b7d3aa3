"""mounttune: tuning the mount of an in-wheel motor.

Quarter-car and whole-vehicle ride models of the three in-wheel-motor structures of Yu et al.
(integral, detached, suspended), exact road-spectrum response metrics, optimisation studies and
Pareto fronts. SI units everywhere inside. The layout and the layering rule are in
``docs/architecture.md``; this module is the facade a notebook user needs.

Examples
--------
>>> import numpy as np
>>> from mounttune import RoadSpectrum, preset, rms
>>> car = preset("seed-low", "suspended", k3=np.array([20000.0, 32000.0]))
>>> res = rms(car, RoadSpectrum.iso("C", 20.0), ["contact_force", "body_accel"])
>>> res.method["contact_force"]
'exact H2'
>>> res.values["contact_force"].shape
(2,)
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

from .design.problem import QuarterCarProblem
from .design.study import Study, load_study, parse_study
from .errors import InputError, MounttuneError
from .metrics.comfort import comfort_reaction
from .metrics.exact import exact_variance, h2_integral
from .metrics.response import FrequencyResponse, frequency_response, modes
from .metrics.rms import RmsResult, rms
from .models.network import Network, Output, StateSpace, Term, Transfer
from .models.quarter import MOTOR_POSITIONS, PRESETS, CarSpec, QuarterCar, preset
from .models.vehicle import VehicleSpec, load_vehicle, vehicle_preset
from .optimize import optimize
from .optimize.front import Front
from .optimize.pareto import compare_baseline, default_reference_point, hypervolume, knee_point, non_dominated
from .road.profiles import Jump, MeasuredRoad, RandomRoad, Sine, parse_road
from .road.spectrum import ISO_BAND, ISO_CLASSES, RoadSpectrum
from .simulate.engine import SimulationResult, simulate_network
from .simulate.vehicle_run import VehicleRun, simulate_vehicle

try:
    __version__: str = _version("mounttune")
except PackageNotFoundError:  # pragma: no cover - running from a source tree that was never installed
    __version__ = "0+unknown"

__all__ = [
    "CarSpec",
    "FrequencyResponse",
    "Front",
    "ISO_BAND",
    "ISO_CLASSES",
    "InputError",
    "Jump",
    "MOTOR_POSITIONS",
    "MeasuredRoad",
    "MounttuneError",
    "Network",
    "Output",
    "PRESETS",
    "QuarterCar",
    "QuarterCarProblem",
    "RandomRoad",
    "RmsResult",
    "RoadSpectrum",
    "SimulationResult",
    "Sine",
    "StateSpace",
    "Study",
    "Term",
    "Transfer",
    "VehicleRun",
    "VehicleSpec",
    "__version__",
    "comfort_reaction",
    "compare_baseline",
    "default_reference_point",
    "exact_variance",
    "frequency_response",
    "h2_integral",
    "hypervolume",
    "knee_point",
    "load_study",
    "load_vehicle",
    "modes",
    "non_dominated",
    "optimize",
    "parse_road",
    "parse_study",
    "preset",
    "rms",
    "simulate_network",
    "simulate_vehicle",
    "vehicle_preset",
]
