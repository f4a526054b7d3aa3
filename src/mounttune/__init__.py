"""mounttune: tuning the mount of an in-wheel motor.

Quarter-car and whole-vehicle ride models of the three in-wheel-motor structures of Yu et al.
(integral, detached, suspended), exact road-spectrum response metrics, optimisation studies and
Pareto fronts. SI units everywhere inside.
"""

from .errors import InputError, MounttuneError
from .metrics.response import FrequencyResponse, frequency_response
from .metrics.rms import RmsResult, rms
from .models.quarter import MOTOR_POSITIONS, PRESETS, CarSpec, QuarterCar, preset
from .road.spectrum import ISO_CLASSES, RoadSpectrum

__all__ = [
    "CarSpec",
    "FrequencyResponse",
    "ISO_CLASSES",
    "InputError",
    "MOTOR_POSITIONS",
    "MounttuneError",
    "PRESETS",
    "QuarterCar",
    "RmsResult",
    "RoadSpectrum",
    "frequency_response",
    "preset",
    "rms",
]

