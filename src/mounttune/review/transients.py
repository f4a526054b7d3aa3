"""The recommended design over the seed's jump: does a transient break the rattle space, the
suspension travel or tyre contact?

Two runs of the same exact piecewise-linear engine (:func:`mounttune.simulate.nonsmooth.simulate_nonsmooth`)
on the seed's §V jump (0.1 m, :class:`~mounttune.road.profiles.Jump`) at the study's first speed,
sampled every 1 ms (peaks between samples may be missed, by ≤ 0.07 % for the rattle: see
:mod:`mounttune.simulate.events`):

* **linear** (no one-sided element): the model the spectral metrics assume. Its peak motor rattle
  is compared with the rattle space (the motor_rattle constraint's limit) and its peak suspension
  travel with the travel clearance (the suspension_travel constraint's limit). Its peak dynamic
  tyre force is kept beside the static wheel load (above it the linear tyre pulls the wheel down:
  the real tyre lifts off) but not warned about: the seed's 0.1 m jump is a severe event that
  lifts the tyre off (the non-smooth run's airborne time says for how long).
* **non-smooth** (:class:`~mounttune.simulate.events.Event`'s default elements with the study's
  rattle space and clearance): what the car does with end-stops, bump stops and lift-off — the
  end-stop force and the airborne time, shown beside the linear peaks.

Each linear peak above its limit is a :class:`~mounttune.review.decision.TransientPeak` the
decision turns into a ``transient_limit`` warning; the non-smooth values go into its evidence.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design.study import Study
from ..models.nonsmooth import NonSmooth
from ..models.quarter import QuarterCar
from ..road.profiles import Jump
from ..simulate.events import Event, event_metrics
from ..simulate.nonsmooth import simulate_nonsmooth
from .decision import TransientPeak, decide
from .numbers import show

__all__ = ["JUMP_RUN", "TransientCheck", "decide_with_transients", "transient_check"]

JUMP_RUN = "seed jump (0.1 m)"
LINEAR_OUTPUTS = ("motor_rattle", "suspension_travel", "contact_force_total")


@dataclass(frozen=True)
class TransientCheck:
    """The recommended design over the jump (SI units).

    Attributes
    ----------
    linear : dict
        Peak motor rattle (m), suspension travel (m) and dynamic tyre force (N) of the linear run.
    limits : dict
        Rattle space (m), travel clearance (m), static wheel load (N); None where the study sets none.
    nonsmooth : dict
        ``event_metrics`` of the non-smooth run (:data:`~mounttune.simulate.events.EVENT_QUANTITIES`).
    peaks : list of TransientPeak
        The linear rattle and travel peaks with their limits (each above its limit is a warning).
    """

    linear: dict[str, float]
    limits: dict[str, float | None]
    nonsmooth: dict[str, float]
    peaks: list[TransientPeak]


def _milliseconds(t: float) -> str:
    """A short duration (s) in ms to 3 significant figures (``n/a`` when not finite)."""
    return f"{show(1e3 * t)} ms" if np.isfinite(t) else "n/a"


def _limit(study: Study, metric: str) -> float | None:
    found = [c.limit for c in study.constraints if c.metric == metric]
    return min(found) if found else None


def transient_check(study: Study, car: QuarterCar, design: str) -> TransientCheck | None:
    """Run the jump on ``car`` (one design) linear and non-smooth; None where it does not apply.

    Parameters
    ----------
    study : Study
        A quarter-car study (its constraints give the rattle space and the clearance).
    car : QuarterCar
        The design (scalar parameters), a suspended motor on a mount without massless nodes.
    design : str
        Its name in the warnings.

    Returns
    -------
    TransientCheck or None
        None for a vehicle study, a motor not on a mount, or a mount layout the engine lacks.
    """
    if study.vehicle is not None or car.motor != "suspended":
        return None
    net = car.network()
    if net.massless() or net.springless():
        return None
    space, clearance = _limit(study, "motor_rattle"), _limit(study, "suspension_travel")
    speed = study.road[0].speed
    linear_event = Event("jump", Jump(), speed)
    t, heights = linear_event.samples()
    outs = [o for o in car.outputs(net) if o.name in LINEAR_OUTPUTS]
    with np.errstate(all="ignore"):
        res = simulate_nonsmooth(net, outs, [], t, heights[None, :], keep_traces=False)
    peak = np.ravel(res.result.peak)
    linear = {o.name: float(peak[k]) for k, o in enumerate(outs)}
    load = float(np.ravel(car.static_load)[0])
    # the engine's outputs are deviations from the static position: contact_force_total is the dynamic tyre force
    nonsmooth_kw: dict[str, Any] = {}
    if space is not None:
        nonsmooth_kw["rattle_space"] = space
    if clearance is not None:
        nonsmooth_kw.update(bump_clearance=clearance, rebound_clearance=clearance)
    with np.errstate(all="ignore"):
        ns = event_metrics(car, Event("jump", Jump(), speed, nonsmooth=NonSmooth(**nonsmooth_kw)))
    nonsmooth = {k: float(np.ravel(v)[0]) for k, v in ns.items()}
    limits: dict[str, float | None] = {"motor_rattle": space, "suspension_travel": clearance, "contact_force_total": load}
    shown = {"motor_rattle": "motor rattle", "suspension_travel": "suspension travel"}
    also = {f"nonsmooth_{k}": v for k, v in nonsmooth.items()}
    note = ("with end-stops, bump stops and tyre lift-off (non-smooth run) the motor rattle peaks at "
            f"{show(nonsmooth['peak_motor_rattle'], 'm')}, the end-stop force at {show(nonsmooth['end_stop_force'], 'N')}, "
            f"the tyre is airborne for {_milliseconds(nonsmooth['airborne_time'])}")
    peaks = [
        TransientPeak(design, f"{JUMP_RUN}, linear", shown[q], linear[q], lim, "N" if q == "contact_force_total" else "m", also, note)
        for q, lim in limits.items() if lim is not None and q in shown and q in linear
    ]
    return TransientCheck(linear, limits, nonsmooth, peaks)


def decide_with_transients(study: Study, problem: Any, front: Any, report: Any) -> dict[str, Any]:
    """``decision.json``: :func:`~mounttune.review.decision.decide`, then the recommended design over
    the jump (:func:`transient_check`, quarter-car studies): its linear peaks above their limits are
    ``transient_limit`` warnings whose evidence holds the non-smooth run's numbers too.

    Parameters
    ----------
    study, problem, front, report
        As :func:`~mounttune.review.decision.decide`.

    Returns
    -------
    dict
        The decision as written to ``decision.json``.
    """
    decision = decide(study, problem, front, report)
    rec = decision.recommended
    check = None
    if rec is not None and study.vehicle is None:
        check = transient_check(study, study.car.with_(**rec.design), f"recommended ({rec.name}, rounded)")
    return (decision if check is None else decision.with_transients(check.peaks)).as_dict()
