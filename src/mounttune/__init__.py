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

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below are imported on first use (see __getattr__)
    __version__: str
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
    from .optimizers import optimize
    from .optimizers.front import Front
    from .report.plots import plot_front, plot_response
    from .review.results import Results, load_results
    from .optimizers.pareto import (
        compare_baseline,
        default_reference_point,
        hypervolume,
        knee_point,
        non_dominated,
    )
    from .road.profiles import Jump, MeasuredRoad, RandomRoad, Sine, parse_road
    from .road.spectrum import ISO_BAND, ISO_CLASSES, RoadSpectrum
    from .simulate.engine import SimulationResult, simulate_network
    from .simulate.vehicle_run import VehicleRun, simulate_vehicle

# Public name -> the module that defines it. Imported on first use (PEP 562), so that a command
# that needs little (``mounttune fit-mount``) does not pay for the whole package at start-up.
_LAZY: dict[str, str] = {
    "CarSpec": "mounttune.models.quarter",
    "FrequencyResponse": "mounttune.metrics.response",
    "Front": "mounttune.optimizers.front",
    "ISO_BAND": "mounttune.road.spectrum",
    "ISO_CLASSES": "mounttune.road.spectrum",
    "InputError": "mounttune.errors",
    "Jump": "mounttune.road.profiles",
    "MOTOR_POSITIONS": "mounttune.models.quarter",
    "MeasuredRoad": "mounttune.road.profiles",
    "MounttuneError": "mounttune.errors",
    "Network": "mounttune.models.network",
    "Output": "mounttune.models.network",
    "PRESETS": "mounttune.models.quarter",
    "QuarterCar": "mounttune.models.quarter",
    "QuarterCarProblem": "mounttune.design.problem",
    "RandomRoad": "mounttune.road.profiles",
    "Results": "mounttune.review.results",
    "RmsResult": "mounttune.metrics.rms",
    "RoadSpectrum": "mounttune.road.spectrum",
    "SimulationResult": "mounttune.simulate.engine",
    "Sine": "mounttune.road.profiles",
    "StateSpace": "mounttune.models.network",
    "Study": "mounttune.design.study",
    "Term": "mounttune.models.network",
    "Transfer": "mounttune.models.network",
    "VehicleRun": "mounttune.simulate.vehicle_run",
    "VehicleSpec": "mounttune.models.vehicle",
    "comfort_reaction": "mounttune.metrics.comfort",
    "compare_baseline": "mounttune.optimizers.pareto",
    "default_reference_point": "mounttune.optimizers.pareto",
    "exact_variance": "mounttune.metrics.exact",
    "frequency_response": "mounttune.metrics.response",
    "h2_integral": "mounttune.metrics.exact",
    "hypervolume": "mounttune.optimizers.pareto",
    "knee_point": "mounttune.optimizers.pareto",
    "load_study": "mounttune.design.study",
    "load_results": "mounttune.review.results",
    "load_vehicle": "mounttune.models.vehicle",
    "modes": "mounttune.metrics.response",
    "non_dominated": "mounttune.optimizers.pareto",
    "optimize": "mounttune.optimizers",
    "parse_road": "mounttune.road.profiles",
    "parse_study": "mounttune.design.study",
    "plot_front": "mounttune.report.plots",
    "plot_response": "mounttune.report.plots",
    "preset": "mounttune.models.quarter",
    "rms": "mounttune.metrics.rms",
    "simulate_network": "mounttune.simulate.engine",
    "simulate_vehicle": "mounttune.simulate.vehicle_run",
    "vehicle_preset": "mounttune.models.vehicle",
}


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value: Any = _installed_version()
    else:
        module = _LAZY.get(name)
        if module is None:
            raise AttributeError(f"module 'mounttune' has no attribute {name!r}")
        value = getattr(import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def _installed_version() -> str:
    """The package metadata's version; on first use, as ``importlib.metadata`` costs every command ≈ 60 ms."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mounttune")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree that was never installed
        return "0+unknown"


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY) | {"__version__"})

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
    "Results",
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
    "load_results",
    "load_study",
    "load_vehicle",
    "modes",
    "non_dominated",
    "optimize",
    "parse_road",
    "parse_study",
    "plot_front",
    "plot_response",
    "preset",
    "rms",
    "simulate_network",
    "simulate_vehicle",
    "vehicle_preset",
]
