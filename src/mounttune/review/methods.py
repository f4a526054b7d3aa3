"""How every number a report shows is obtained, and the facts its captions state.

:data:`METHODS` is the one place the reports' method sentences are written (exact H2, the limit's
LQ solve, simulation, …); the constants below are the models' own (re-exported so that the report
layer renders from this stage only).
"""

from __future__ import annotations

from ..metrics.derived import DERIVED
from ..metrics.exact import EXACT
from ..metrics.vehicle_exact import EXACT_DELAY
from ..models.quarter import PRESET_NOTES
from ..models.vehicle import PRESET_NOTES as VEHICLE_PRESET_NOTES
from ..road.profiles import JUMP_RAMP, SINE_AMPLITUDE
from .limit import LIMIT_WEIGHTS

__all__ = ["JUMP_RAMP", "METHODS", "PRESET_NOTES", "SINE_AMPLITUDE", "VEHICLE_NOTE", "VEHICLE_PRESET_NOTES", "is_rms"]

VEHICLE_NOTE = VEHICLE_PRESET_NOTES["small-ev"].split(";")[0]  # the small-EV vehicle in one clause


def is_rms(name: str) -> bool:
    """Whether a metric is an RMS value (not a derived one such as a load ratio or the mount sag)."""
    return name not in DERIVED


METHODS = {
    "h2": f"{EXACT}: closed-form H2 integral of the rational transfer function under white road "
    "velocity (ISO 8608, w = 2); agrees with a Lyapunov solution to ~1e-12 relative",
    "front": "the optimiser's front is a finite sample of the true Pareto set; every value on it is exact H2",
    "limit": "exact: the best linear full-state feedback force between motor and hub (LQ, Riccati) under the study's "
    f"variance constraints and an RMS force budget (the largest RMS mount force on this front), for {LIMIT_WEIGHTS} weights; "
    "the same computation as `mounttune limits`",
    "semi_active": "approximate: the clipped skyhook/groundhook mount damper simulated on seeded ISO "
    "random roads, each objective ± its 1σ batch-means error (control variate: a passive companion's exact H2), designs selected "
    "on other seeds than those reported; the same computation as `mounttune limits` (its JSON's semi_active block)",
    "limit_hv": "passive hypervolume / the limit's, same reference point; the limit's hypervolume bracketed by chords "
    "between computed points (reachable, used for the fraction) and tangent lines (a bound)",
    "limit_distance": "per design and objective: how many percent lower the limit gets that objective with the other no "
    "worse, [chord, tangent] values of the limit front between computed points",
    "hypervolume": "exact area dominated by the stored front and bounded by the reference point (2-D sweep)",
    "robust": "worst case over a dense grid of the tolerance box (corners and centre included), exact H2 at every sample; "
    "a lower bound of the worst case over the continuous box",
    "frf": "steady-state amplitude |H(j2πf)|·A, the transfer polynomials evaluated at each frequency (exact to rounding)",
    "vehicle": "exact discretisation of the linear 11/7-DOF vehicle for the piecewise-linear interpolant of the road "
    "sampled every 1 ms; peak and RMS exact for the sampled traces (a peak between samples may be missed)",
    "liftoff": "Φ(−F_static/σ) for a Gaussian dynamic tyre load of exact-H2 RMS σ: exact under the Gaussian model",
    "comfort": "ISO 2631-1 Annex C label of the exact-H2 Wk-weighted RMS body acceleration a_w",
    "vehicle_comfort": "ISO 2631-1 Annex C label of the seat's vibration total value a_v = √(a_wz² + 0.63²a_w,rx² + 0.40²a_w,ry²) "
    "(Wk on the seat's vertical, We on roll and pitch acceleration; exact: the weighting filters appended to the vehicle's state "
    "space; axes z, rx, ry of the standard's twelve, so a lower bound of its a_v)",
    "vehicle_h2": f"{EXACT_DELAY}: the whole vehicle's exact variance under white road velocity with the front–rear "
    "delay τ = wheelbase/speed (Gramian, cross-Gramian and e^(Aτ) in the eigenbasis; rounding error estimated per design)",
}
