"""The reports' response evidence: frequency responses and whole-vehicle runs of named designs.

Computed once here and drawn by :mod:`mounttune.report` (which renders only). A design enters as a
:class:`ResponseSubject`: its label, whether it is a chosen design or a baseline, its quarter car
(for the frequency responses) and its vehicle (for the jump and sine runs), each possibly a batch
whose first row is the design itself and whose other rows sample its tolerance box (the shaded
envelope of the figures).

How the numbers are obtained: frequency responses are the transfer polynomials evaluated at each
frequency (exact to rounding); vehicle runs are the exact discretisation of the linear vehicle for
the piecewise-linear interpolant of the road sampled every :data:`VEHICLE_DT` (peaks between
samples may be missed).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from ..metrics.response import frequency_response
from ..models.quarter import QuarterCar
from ..models.vehicle import VehicleSpec
from ..road.profiles import Jump, RoadProfile, Sine
from ..simulate.engine import SimulationResult
from ..simulate.vehicle_run import simulate_vehicle

__all__ = [
    "FRF_OUTPUTS", "FRF_POINTS", "FrequencyCurves", "ResponseSubject", "RoadRun", "Trace", "VEHICLE_DT",
    "VEHICLE_OUTPUTS", "VEHICLE_ROADS", "frequency_curves", "vehicle_runs",
]

FRF_OUTPUTS = ("body_accel", "contact_force", "suspension_travel", "motor_rattle")
FRF_POINTS = 300
FRF_BAND_HZ = (0.5, 30.0)
VEHICLE_DT = 1e-3  # s
VEHICLE_OUTPUTS = ("cg_accel", "contact_force_fl", "motor_rattle_fl")
# (figure id, road, plotted window in s)
VEHICLE_ROADS: tuple[tuple[str, RoadProfile, tuple[float, float]], ...] = (
    ("fig-jump", Jump(), (5.5, 8.5)), ("fig-sine10", Sine(10.0), (4.0, 5.0)), ("fig-sine15", Sine(15.0), (4.0, 5.0)),
)

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ResponseSubject:
    """A design whose responses a report shows.

    Attributes
    ----------
    label : str
        Its name in the report.
    kind : str
        ``"chosen"`` (drawn solid) or ``"baseline"`` (dashed).
    motor : str
        ``"integral"``, ``"detached"`` or ``"suspended"``.
    car : QuarterCar, optional
        The quarter car for the frequency responses (scalar parameters).
    box_car : QuarterCar, optional
        The same car over samples of its tolerance box (parameters of shape (n,)): the envelope.
    vehicle : VehicleSpec, optional
        The vehicle for the time runs, possibly a batch shared by several subjects (simulated once).
    vehicle_rows : slice
        This subject's rows of ``vehicle``: the first is the design, the others its tolerance box's
        samples (one row: no envelope).
    """

    label: str
    kind: str
    motor: str
    car: QuarterCar | None = None
    box_car: QuarterCar | None = None
    vehicle: VehicleSpec | None = None
    vehicle_rows: slice = field(default_factory=lambda: slice(0, 1))


@dataclass(frozen=True)
class FrequencyCurves:
    """Steady-state amplitudes per subject: ``curves[i] = {"label", "kind", "amplitude": {output: (F,)},
    "band": {output: ((F,), (F,))}}`` (band only with a tolerance box), at ``freqs_hz`` (F,)."""

    freqs_hz: Array
    outputs: tuple[str, ...]
    curves: list[dict[str, Any]]


@dataclass(frozen=True)
class Trace:
    """One design's traces on one road: ``trace[output]`` (T,), ``band[output]`` ((T,), (T,)) over its
    box rows, and the peak |y| and RMS of the design itself per output (NaN where it has no such output)."""

    label: str
    kind: str
    trace: dict[str, Array]
    band: dict[str, tuple[Array, Array]] = field(default_factory=dict)
    peak: dict[str, float] = field(default_factory=dict)
    rms: dict[str, float] = field(default_factory=dict)

    def as_plot(self) -> dict[str, Any]:
        """The mapping the trace figure draws."""
        out: dict[str, Any] = {"label": self.label, "kind": self.kind, "trace": self.trace}
        if self.band:
            out["band"] = self.band
        return out


@dataclass(frozen=True)
class RoadRun:
    """Every subject over one road: the road heights ``road`` (4, T) at ``t`` (T,) s."""

    figure_id: str
    road: RoadProfile
    window: tuple[float, float]
    speed: float
    t: Array
    road_heights: Array
    traces: list[Trace]


def frequency_curves(subjects: Sequence[ResponseSubject], points: int = FRF_POINTS) -> FrequencyCurves | None:
    """Frequency responses of the subjects with a quarter car (None when there is none).

    Parameters
    ----------
    subjects : sequence of ResponseSubject
        In drawing order.
    points : int
        Log-spaced frequencies over 0.5–30 Hz.

    Returns
    -------
    FrequencyCurves or None
    """
    with_car = [s for s in subjects if s.car is not None]
    if not with_car:
        return None
    freqs = np.geomspace(*FRF_BAND_HZ, points)
    outputs = tuple(o for o in FRF_OUTPUTS if any(o in s.car.output_names() for s in with_car if s.car is not None))
    curves = []
    for s in with_car:
        assert s.car is not None
        outs = [o for o in outputs if o in s.car.output_names()]
        fr = frequency_response(s.car, freqs, outputs=outs)
        curve: dict[str, Any] = {"label": s.label, "kind": s.kind, "amplitude": {o: np.ravel(fr.amplitude[o]) for o in outs}}
        if s.box_car is not None:
            fb = frequency_response(s.box_car, freqs, outputs=outs)
            curve["band"] = {o: (fb.amplitude[o].min(axis=0), fb.amplitude[o].max(axis=0)) for o in outs}
        curves.append(curve)
    return FrequencyCurves(freqs, outputs, curves)


def _trace(label: str, kind: str, result: SimulationResult, rows: slice) -> Trace:
    """One design's traces and peaks from a batched run; ``rows``: its rows (the first is the design)."""
    trace: dict[str, Array] = {}
    band: dict[str, tuple[Array, Array]] = {}
    for out in VEHICLE_OUTPUTS:
        if out not in result.names:
            continue
        y = result.trace(out)
        y = y.reshape(-1, y.shape[-1])
        trace[out] = y[rows.start]
        if rows.stop - rows.start > 1:
            band[out] = (y[rows].min(axis=0), y[rows].max(axis=0))
    pk = result.peak.reshape(-1, len(result.names))[rows.start]
    rm = result.rms.reshape(-1, len(result.names))[rows.start]
    peak = {o: float(pk[result.index(o)]) if o in result.names else float("nan") for o in VEHICLE_OUTPUTS}
    rms = {o: float(rm[result.index(o)]) if o in result.names else float("nan") for o in VEHICLE_OUTPUTS}
    return Trace(label, kind, trace, band, peak, rms)


def vehicle_runs(subjects: Sequence[ResponseSubject], speed: float) -> list[RoadRun]:
    """The subjects' vehicles over the jump and the two sine roads of :data:`VEHICLE_ROADS`.

    Subjects that share one vehicle object (a batch of designs, each its own ``vehicle_rows``) are
    simulated together, once per road.

    Parameters
    ----------
    subjects : sequence of ResponseSubject
        Those with a ``vehicle``, in drawing order.
    speed : float
        Driving speed (m/s).

    Returns
    -------
    list of RoadRun
        One per road (empty without subjects).
    """
    with_vehicle = [s for s in subjects if s.vehicle is not None]
    if not with_vehicle:
        return []
    runs = []
    for fid, road, window in VEHICLE_ROADS:
        done: dict[int, SimulationResult] = {}
        traces = []
        for s in with_vehicle:
            assert s.vehicle is not None
            if id(s.vehicle) not in done:
                # only the drawn outputs (a motor rattle where the motor has its own mass): 3 of 29
                outs = [o for o in VEHICLE_OUTPUTS if s.motor == "suspended" or not o.startswith("motor_")]
                done[id(s.vehicle)] = simulate_vehicle(s.vehicle, s.motor, road, speed, dt=VEHICLE_DT, outputs=outs).result
            traces.append(_trace(s.label, s.kind, done[id(s.vehicle)], s.vehicle_rows))
        first = next(iter(done.values()))
        runs.append(RoadRun(fid, road, window, speed, first.t, first.road, traces))
    return runs
