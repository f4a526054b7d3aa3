"""Benchmark: transient-event metrics (mounttune.simulate.events.event_metrics) on 10 000 designs.

Designs: the seed-low car with the suspended motor, a 100 × 100 grid of k3 (8e3–1.28e5 N/m) ×
c3 (250–4000 N·s/m), log-spaced. Events, at the Event defaults (dt = 1 ms, the run from the sample
before the road moves to DECAY_S = 1 s after its last change; lift-off, bump/rebound stops at
±0.08 m, motor end-stops at ±0.015 m, event_tol 1e-8 s), all five quantities:

* ``jump`` (headline): the seed's §V jump at 20 m/s, 1551 samples (6.00–7.55 s);
* ``pothole``: a 50 mm × 0.6 m (1 − cos) pothole at 15 m/s, 1042 samples.

Per event (wall-clock; the 10 000-design run once, the baseline best of 2):
  seconds_10000              event_metrics on the 10 000 designs (one engine run)
  designs_per_s_10000        10 000 / seconds_10000
  seconds_1000, designs_per_s_1000
                             baseline measured in the same run: the same call on 1000 of the designs
                             (every 10th), so the ratio is like for like on a shared machine
  throughput_ratio           designs_per_s_10000 / designs_per_s_1000 (> 1: the large batch
                             spreads the engine's per-sample overhead over more designs)
  reference_seconds_per_design
                             the independent reference of tests/test_events.py (solve_ivp LSODA,
                             rtol 1e-10, events), one design (seed §IV nominal mount)
  speedup_vs_reference       reference_seconds_per_design / (seconds_10000 / 10 000)
  max_rel_diff_vs_reference  largest difference, over the five quantities, between the batch and
                             the reference for the nominal design (relative; airborne time in s)
  max_rel_diff_1000_vs_10000 the same designs in both runs (the engine's bisection depth depends
                             on the stiffest design of a run, so they may differ in the last digits)
  all_finite                 every quantity finite for every design
  load_average_1min          os.getloadavg() before the event's runs: the machine has 2 cores and
                             is shared, so absolute times vary with it; the ratios much less

Usage: python benchmarks/bench_events.py [--json]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np
from _harness import (  # benchmarks/_harness.py (the script's folder is on sys.path)
    emit,
    timed,
)

from mounttune.models.quarter import preset
from mounttune.road.profiles import Jump, Pothole
from mounttune.simulate.events import EVENT_QUANTITIES, Event, event_metrics

# the baseline is the tests' independent reference (numpy/scipy only)
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_events import (
    corner,
    integrate,
    jump_formula,
    pothole_formula,
    reference_quantities,
)

N = 10_000
TARGET_S = 30.0


def _designs() -> tuple[np.ndarray, np.ndarray]:
    k3, c3 = np.meshgrid(np.geomspace(8e3, 1.28e5, 100), np.geomspace(250.0, 4000.0, 100))
    return k3.ravel(), c3.ravel()


def _case(event: Event, formula: object) -> dict[str, object]:
    k3, c3 = _designs()
    load = os.getloadavg()[0]
    small = preset("seed-low", "suspended", k3=k3[::10], c3=c3[::10])
    small_s, small_out = timed(event_metrics, small, event, repeat=2)
    big_s, big_out = timed(event_metrics, preset("seed-low", "suspended", k3=k3, c3=c3), event, repeat=1)
    diff = max(
        float(np.max(np.abs(big_out[q][::10] - small_out[q]) / np.maximum(np.abs(small_out[q]), 1e-300)))
        for q in EVENT_QUANTITIES
    )
    # the independent reference, one design (the nominal mount), on its own grid from t = 0
    nominal = preset("seed-low", "suspended")
    model = corner(nominal)
    t, _ = event.samples()
    ts = np.arange(round(t[-1] / event.step) + 1) * event.step
    ref_s, ref = timed(lambda: reference_quantities(model, integrate(model, ts, formula(ts))), repeat=1)  # type: ignore[operator]
    one = event_metrics(nominal, event)
    ref_diff = max(
        abs(float(one[q]) - ref[q]) if q == "airborne_time" else abs(float(one[q]) - ref[q]) / abs(ref[q])
        for q in EVENT_QUANTITIES if ref[q]
    )
    return {
        "event": event.describe(),
        "designs": N,
        "seconds_10000": big_s,
        "designs_per_s_10000": N / big_s,
        "seconds_1000": small_s,
        "designs_per_s_1000": (N // 10) / small_s,
        "throughput_ratio": (N / big_s) / ((N // 10) / small_s),
        "reference_seconds_per_design": ref_s,
        "speedup_vs_reference": ref_s / (big_s / N),
        "max_rel_diff_vs_reference": ref_diff,
        "max_rel_diff_1000_vs_10000": diff,
        "all_finite": bool(all(np.all(np.isfinite(v)) for v in big_out.values())),
        "ranges": {q: [float(np.min(v)), float(np.max(v))] for q, v in big_out.items()},
        "units": dict(EVENT_QUANTITIES),
        "load_average_1min": load,
        "meets_target": big_s <= TARGET_S,
    }


def main() -> dict[str, object]:
    jump = _case(Event("jump", Jump(), 20.0), lambda t: jump_formula(t))
    hole = _case(Event("pothole", Pothole(depth=0.05, length=0.6), 15.0), lambda t: pothole_formula(t, 15.0, 0.05, 0.6))
    return {
        "case": "event metrics (5 quantities) of 10 000 seed-low suspended-motor designs (k3 × c3 grid); headline: the seed's jump",
        "seconds_10000": jump["seconds_10000"],
        "designs_per_s_10000": jump["designs_per_s_10000"],
        "throughput_ratio_vs_1000": jump["throughput_ratio"],
        "speedup_vs_reference": jump["speedup_vs_reference"],
        "events": {"jump": jump, "pothole": hole},
        "targets": {"seconds_10000": f"<= {TARGET_S:g} (2-core machine)"},
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    emit(main(), args.json)
