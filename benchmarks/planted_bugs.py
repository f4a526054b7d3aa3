"""Planted-bug round: realistic single-line slips in the physics added since the architecture issue.

One command (from the repository root, with the worktree's venv; ~10–20 min on 2 cores):

    .venv/bin/python benchmarks/planted_bugs.py            # every mutation, JSON to benchmarks/planted_bugs.json
    .venv/bin/python benchmarks/planted_bugs.py --only B05 O12 --timeout 300   # a few
    .venv/bin/python benchmarks/planted_bugs.py --list

Each mutation is (id, file under src/mounttune, exact old text, new text, the test files to run, what
slip it is). The script copies ``src``, ``tests`` and ``studies`` to a temporary directory once,
checks the listed test files pass there unmutated (the baseline), then for each mutation writes the
mutated file *in the copy*, runs only its test files with ``pytest -x -q`` (``PYTHONPATH`` = the
copy's ``src``, so the copy is what is imported) under a timeout, and restores the file. The
worktree is never written, so a killed round leaves no mutated source behind (at most a stale
directory under the system temp dir). A mutation is *killed* when pytest fails (or times out),
*survived* when it passes; a mutation whose old text is not found exactly once is *stale* (the
source moved on: update the list). Survivors that are equivalent (no observable change) are listed
with the reason in ``EQUIVALENT``.

Ids ``Bnn`` are the blind spots of issue 24 (each killed by tests/test_blind_*.py); ``Onn`` the rest
of the round. Results are written as JSON beside this script (``planted_bugs.json``).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

AXLES = "tests/test_blind_axles.py"
POINTS = "tests/test_blind_points.py"
MISC = "tests/test_blind_misc.py"
# node subsets of the slow files (each whole file takes 1–7 min on this shared machine)
MOUNTS_K = ("tests/test_mounts.py::test_realisation_matches_dynamic_stiffness", "tests/test_mounts.py::test_gm_mount_exact_rms_matches_quadrature_with_its_stiffness",
            "tests/test_mounts.py::test_inerter_series_exact_rms_matches_lyapunov")
MOUNTS_FIT = ("tests/test_mounts.py::test_known_generalised_maxwell_recovered_from_noisy_data", "tests/test_mounts.py::test_kelvin_voigt_fitted_from_its_own_stiffness_comes_back",
              "tests/test_mounts.py::test_fitted_coefficients_are_the_bounded_least_squares_optimum_on_their_support")
NONSMOOTH = ("tests/test_nonsmooth.py::test_quarter_car_matches_solve_ivp_with_events", "tests/test_nonsmooth.py::test_dropped_wheel_lands_at_the_ballistic_time",
             "tests/test_nonsmooth.py::test_energy_is_never_created_across_a_switch", "tests/test_nonsmooth.py::test_vehicle_matches_solve_ivp_with_events")
EVENTS = ("tests/test_events.py::test_reference_agreement", "tests/test_events.py::test_each_quantity_fails_on_a_factor_of_2_a_lag_or_a_swap",
          "tests/test_events.py::test_end_stop_force_is_zero_until_the_rattle_space_is_reached", "tests/test_events.py::test_event_defaults_and_window")
ROBUST = ("tests/test_robust.py::test_scenarios_are_centre_corners_and_halton_points_in_every_case",
          "tests/test_robust.py::test_robust_constraints_are_the_worst_of_independently_computed_scenarios",
          "tests/test_robust.py::test_mean_mode_objectives_are_the_weighted_mean_square_and_constraints_still_the_worst",
          "tests/test_robust.py::test_dense_check_grid_holds_centre_corners_and_finds_an_interior_worst",
          "tests/test_robust.py::test_dense_check_agrees_with_the_independent_worst_on_its_grid")
SEMIACTIVE = ("tests/test_semiactive.py::test_passive_limit_equals_exact_h2_within_the_stated_error",
              "tests/test_semiactive.py::test_companion_of_a_passive_design_is_the_design",
              "tests/test_semiactive.py::test_limits_json_semi_active_front_lies_on_or_above_the_active_limit")
VEHICLE_RMS = ("tests/test_vehicle_rms.py::test_exact_equals_spectral_quadrature", "tests/test_vehicle_rms.py::test_front_rear_order_and_cross_term_matter",
               "tests/test_vehicle_rms.py::test_decoupled_vehicle_equals_four_quarter_cars", "tests/test_vehicle_rms.py::test_road_holding_per_wheel")
LIMITS = ("tests/test_limits.py::test_limit_point_equals_independent_riccati_and_lyapunov", "tests/test_limits.py::test_hypervolume_fraction_and_distances_are_bracketed",
          "tests/test_limits.py::test_whole_default_grid_lies_on_or_above_the_limit", "tests/test_limits.py::test_limits_command_json")
VEHICLE_STUDIES = ("tests/test_vehicle_studies.py::test_front_equal_rear_study_gives_the_uniform_vehicles_rms",
                   "tests/test_vehicle_studies.py::test_worst_and_mean_aggregates_by_hand",
                   "tests/test_vehicle_studies.py::test_symbolic_objectives_and_gradient_equal_numeric_values_and_a_finite_difference",
                   "tests/test_vehicle_studies.py::test_worst_wheel_pieces_are_the_wheels_and_their_max_is_the_numeric_value")


@dataclass(frozen=True)
class Mutation:
    id: str
    file: str  # under src/mounttune
    old: str
    new: str
    tests: tuple[str, ...]
    slip: str
    before: tuple[str, ...] = ()  # the suite's tests of that code before issue 24 (``--before``: the slip survived them)


M = Mutation
MUTATIONS: tuple[Mutation, ...] = (
    # ----- blind spots of issue 24 -------------------------------------------------------------------
    M("B01", "models/nonsmooth.py", 'out += _corner_elements(net, f"_{c}", c, loads[c], ns, names)',
      'out += _corner_elements(net, f"_{c}", c, loads["fl"], ns, names)', (AXLES,),
      "front/rear: every wheel's lift-off uses the front-left static load", ("tests/test_nonsmooth.py::test_vehicle_matches_solve_ivp_with_events", "tests/test_nonsmooth.py::test_vehicle_batch_equals_single_designs", "tests/test_vehicle.py")),
    M("B02", "models/vehicle.py", 'return {c: -np.asarray(self.corner_value("k1", c)) * q[..., names.index(f"w_{c}")] for c in CORNERS}',
      'return {c: -np.asarray(self.k1) * q[..., names.index(f"w_{c}")] for c in CORNERS}', (AXLES,),
      "front/rear: static loads from the shared tyre stiffness instead of each axle's", ("tests/test_vehicle.py",)),
    M("B03", "metrics/vehicle_symbolic.py", 'tyres = {c: (names.index(f"w_{c}"), float(spec.corner_value("k1", c))) for c in CORNERS}',
      'tyres = {c: (names.index(f"w_{c}"), float(spec.corner_value("k1", "fl"))) for c in CORNERS}', (AXLES,),
      "front/rear: the symbolic (IPOPT) static loads use the front tyre on every wheel", VEHICLE_STUDIES),
    M("B04", "design/vehicle_problem.py", "axle = f\"{name}_{'front' if corner[0] == 'f' else 'rear'}\"\n        if axle in self.values:",
      "axle = f\"{name}_front\"\n        if axle in self.values:", (AXLES,),
      "front/rear: the symbolic corners read the front axle's design variable on every corner", VEHICLE_STUDIES),
    M("B05", "design/vehicle_problem.py", "self._points = [(p.speed, p.spectrum().white_velocity_psd / self._spectra[p.speed].white_velocity_psd) for p in study.road]",
      "self._points = [(p.speed, self._spectra[p.speed].white_velocity_psd / p.spectrum().white_velocity_psd) for p in study.road]", (AXLES,),
      "operating points: the vehicle's road-level ratio inverted", ("tests/test_vehicle_studies.py::test_operating_points_at_two_speeds_use_their_own_delay", *VEHICLE_STUDIES)),
    M("B06", "design/vehicle_problem.py", "C[:, j] = c.sigma * np.max(vals, axis=0)", "C[:, j] = c.sigma * np.mean(vals, axis=0)", (AXLES,),
      "operating points: a vehicle constraint at the mean point instead of the worst", ("tests/test_vehicle_studies.py::test_operating_points_at_two_speeds_use_their_own_delay", *VEHICLE_STUDIES)),
    M("B07", "design/semiactive.py", "worst = np.argmax(stack, axis=0)", "worst = np.argmin(stack, axis=0)", (POINTS,),
      "operating points: semi-active constraints at the mildest point", SEMIACTIVE),
    M("B08", "design/semiactive.py", "worst = max(sp.white_velocity_psd for sp in spectra) / spectra[0].white_velocity_psd",
      "worst = sum(sp.white_velocity_psd for sp in spectra) / len(spectra) / spectra[0].white_velocity_psd", (POINTS,),
      "operating points: the passive points' mount force at the mean level instead of the worst", SEMIACTIVE),
    M("B09", "design/semiactive.py", "ms, se, worst, worst_se = _combine(study, ests, rep)", "ms, se, worst, worst_se = _combine(study, ests, sel)", (POINTS,),
      "selection bias: the semi-active front reported on the seeds it was chosen on", SEMIACTIVE),
    M("B10", "design/limits.py", "wmean, worst = float(np.sum(w * ratios)), float(np.max(ratios))",
      "wmean, worst = float(np.sum(w * ratios)), float(np.sum(w * ratios))", (POINTS,),
      "operating points: the limit front's bounds at the weighted-mean point instead of the worst", LIMITS),
    M("B11", "optimizers/optuna/worker.py", "seed + total + 7919 * worker", "seed + 7919 * worker", (MISC,),
      "resumption: a resumed study replays its random stream", ("tests/test_optimize.py::test_optuna_interrupted_and_rerun_keeps_earlier_trials", "tests/test_optimize.py::test_optuna_same_seed_same_trials_other_seed_other_trials")),
    M("B12", "simulate/validity.py", 'travel = np.abs(result.trace(_name("suspension_travel", c))[design])',
      'travel = result.trace(_name("suspension_travel", c))[design]', (MISC,),
      "one-sided check: suspension travel flagged in bump only", ("tests/test_nonsmooth.py::test_cli_validity_flags_and_nonlinear_summary",)),
    M("B13", "design/robust.py", "u = np.array(list(itertools.product(np.linspace(-1.0, 1.0, points), repeat=d))) if d else np.zeros((1, 0))",
      "u = np.array(list(itertools.product(np.linspace(-1.0, 1.0, points + 1), repeat=d))) if d else np.zeros((1, 0))", (MISC,),
      "grid: the robustness check's grid loses its centre (the nominal design)", ROBUST),
    M("B14", "design/robust.py", "rows = [np.zeros(d)]", "rows = []", (MISC,),
      "grid: the robust scenarios lose the centre (scenario 0 no longer the nominal design)", ROBUST),
    M("B15", "models/mount_fit.py", "return np.asarray(10.0 ** (np.arange(lo, hi + 1) / per_decade), dtype=np.float64)",
      "return np.asarray(10.0 ** (np.arange(lo, hi) / per_decade), dtype=np.float64)", (MISC,),
      "grid: the mount fit's relaxation grid stops at the data's top frequency (off by one)", MOUNTS_FIT),
    M("B16", "design/limits.py", "corners.append([a[0], v[1]])", "corners.append([v[0], a[1]])", (MISC,),
      "geometry: the tangent polygon's corner from the wrong coordinates", LIMITS),
    M("B17", "design/limits.py", "v = np.linalg.solve(M, [J[k], J[k + 1]])", "v = np.linalg.solve(M, [J[k + 1], J[k]])", (MISC,),
      "geometry: the tangent vertex from a swapped pair of supporting values", LIMITS),
    M("B18", "review/claims.py", "flags = [s < factor * d, s < factor * i]", "flags = [s < d / factor, s < i / factor]", (MISC,),
      "claim threshold: 'at least 20 % below' coded as 'at most 25 % above'", ("tests/test_compare_paper.py::test_paper_claims_verdicts_match_an_independent_recomputation", "tests/test_seed_findings.py")),
    M("B19", "review/claims.py", "ok = abs(d - 120.0) <= 0.25 * 120.0", "ok = abs(d - 120.0) <= 0.25 * d", (MISC,),
      "claim threshold: ±25 % of the measured difference instead of the paper's", ("tests/test_compare_paper.py::test_paper_claims_verdicts_match_an_independent_recomputation", "tests/test_seed_findings.py")),
    # ----- the rest of the round ---------------------------------------------------------------------
    M("O01", "models/mounts.py", "        out = k0 + c0 * s\n        for k, c in elements:", "        out = k0 - c0 * s\n        for k, c in elements:",
      MOUNTS_K, "sign: the generalised Maxwell mount's parallel dashpot"),
    M("O02", "models/mounts.py", "return np.asarray(k3 + c3 * b * s**2 / (c3 + b * s), dtype=complex)",
      "return np.asarray(k3 + c3 * b * s / (c3 + b * s), dtype=complex)", MOUNTS_K,
      "wrong power: the series inerter's dynamic stiffness"),
    M("O03", "models/mounts.py", "sc = c3 / self.low_frequency_damping", "sc = c3 / (self.c0 + self.low_frequency_damping)", MOUNTS_K,
      "factor: the generalised Maxwell mount's damping scale counts c0 twice"),
    M("O04", "models/mount_fit.py", "c0 = float(y_si[1] / (2 * np.pi * f[0])) if parallel_damper else 0.0",
      "c0 = float(y_si[1] / (2 * np.pi)) if parallel_damper else 0.0", MOUNTS_FIT,
      "wrong unit: the fitted dashpot not divided by its column's reference frequency"),
    M("O05", "models/mount_fit.py", "sel = (f_all >= lo) & (f_all <= hi)", "sel = (f_all > lo) & (f_all <= hi)", (MISC, *MOUNTS_FIT),
      "< for <=: the fit drops the data's lowest frequency"),
    M("O06", "models/nonsmooth.py", "                -w, np.broadcast_to(t, shape + (n,)).copy(), full(1.0), (), holds,",
      "                w, np.broadcast_to(t, shape + (n,)).copy(), full(1.0), (), holds,", NONSMOOTH,
      "sign: the lift-off switching function's static load"),
    M("O07", "models/nonsmooth.py", "ns.rattle_stop_rate * k3, (), k3, f\"mount_force{suffix}\")", "ns.stop_rate * k3, (), k3, f\"mount_force{suffix}\")",
      (MISC, *NONSMOOTH, *EVENTS), "wrong parameter: the motor end-stops take the suspension stops' rate"),
    M("O08", "models/nonsmooth.py", "DEFAULT_RATTLE_SPACE = 0.015", "DEFAULT_RATTLE_SPACE = 0.15", (*NONSMOOTH, *EVENTS),
      "wrong unit: rattle space 15 cm instead of 15 mm"),
    M("O09", "simulate/events.py", "value = np.maximum(np.max(force[:, stops], axis=1), 0.0) + 0.0 if stops else np.full(m, np.nan)",
      "value = np.maximum(np.max(force[:, stops[:1]], axis=1), 0.0) + 0.0 if stops else np.full(m, np.nan)", EVENTS,
      "off by one: the end-stop force of one end-stop only"),
    M("O10", "simulate/nonsmooth.py", "        hmat[:, i, -1] = flat(el.hc, ())", "        hmat[:, i, -1] = -flat(el.hc, ())", NONSMOOTH,
      "sign: the engine's constant part of every switching function"),
    M("O11", "metrics/vehicle_exact.py", "return [Track((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)), Track((0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]",
      "return [Track((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)), Track((0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0))]", VEHICLE_RMS,
      "swapped pair: the right track's rear wheel on the left rear input"),
    M("O12", "road/coherence.py", "return np.exp(-self.rho * self.track_width * n)", "return np.exp(-self.rho * n)", ("tests/test_vehicle_coherent.py",),
      "wrong unit: the coherence's decay without the track width"),
    M("O13", "metrics/comfort.py", '"rx": 0.63, "ry": 0.40', '"rx": 0.40, "ry": 0.63', ("tests/test_comfort.py", "tests/test_vehicle_seat.py::test_weighted_seat_outputs_equal_hand_model_quadrature"),
      "swapped pair: ISO 2631-1 roll and pitch seat-surface factors"),
    M("O14", "metrics/comfort.py", "labels = [name for lo, hi, name in COMFORT_RANGES if lo <= aw < hi]",
      "labels = [name for lo, hi, name in COMFORT_RANGES if lo < aw <= hi]", ("tests/test_comfort.py",),
      "< for <=: the ISO 2631-1 comfort ranges closed on the wrong side"),
    M("O15", "metrics/comfort.py", "row[j + 1] = (b1 - b2 * a1) / w0", "row[j + 1] = (b1 + b2 * a1) / w0", ("tests/test_comfort.py", "tests/test_vehicle_seat.py::test_weighted_seat_outputs_equal_hand_model_quadrature"),
      "sign: the weighting filter's state-space output row"),
    M("O16", "metrics/vehicle_metrics.py", "return [(parts[0] + parts[1] + parts[2] + parts[3]) / 4.0]",
      "return [(parts[0] + parts[1] + parts[2] + parts[2]) / 4.0]", VEHICLE_STUDIES,
      "off by one: the wheel mean counts the rear-left wheel twice"),
    M("O17", "metrics/vehicle_metrics.py", 'return [spec.m_motor * G / spec.corner_value("k3", c) for c in ("fl", "rl")]',
      'return [spec.m_motor * G / spec.corner_value("k3", c) for c in ("fl", "fr")]', (AXLES,),
      "front/rear: the mount sag of the front axle only"),
    M("O18", "metrics/vehicle_rms.py", 'out["lift_off_probability"] = np.max([out[f"lift_off_probability_{c}"] for c in CORNERS], axis=0)',
      'out["lift_off_probability"] = np.mean([out[f"lift_off_probability_{c}"] for c in CORNERS], axis=0)', (AXLES, *VEHICLE_RMS),
      "max for mean: the vehicle's lift-off probability"),
    M("O19", "metrics/vehicle_symbolic.py", "gravity = -G * np.diag(mass) * heave", "gravity = G * np.diag(mass) * heave", (AXLES,),
      "sign: the symbolic static loads' gravity"),
    M("O20", "design/vehicle_problem.py", "delays = [self.vehicle.wheelbase / speed for speed, _ in self._points]",
      "delays = [self.vehicle.lf / speed for speed, _ in self._points]", VEHICLE_STUDIES,
      "wrong length: the symbolic problem's wheelbase delay from lf"),
    M("O21", "design/robust.py", "    Cw = np.max(C, axis=0)\n    if sc.spec.mode", "    Cw = np.mean(C, axis=0)\n    if sc.spec.mode", ROBUST,
      "max for mean: robust constraints over the scenarios"),
    M("O22", "design/robust.py", "return 1.0 + self.spec.tolerance[name] * self.units[:, names.index(name)]",
      "return 1.0 + 0.5 * self.spec.tolerance[name] * self.units[:, names.index(name)]", ROBUST,
      "factor of 2: the tolerance box's half-width"),
    M("O23", "design/semiactive.py", "c = 0.5 * (np.asarray(law.c_sky, dtype=float) + np.asarray(law.c_gnd, dtype=float))",
      "c = (np.asarray(law.c_sky, dtype=float) + np.asarray(law.c_gnd, dtype=float))", SEMIACTIVE,
      "factor of 2: the passive companion's damping"),
    M("O24", "design/semiactive.py", "    se_rms = worst_se / (2.0 * rms)\n", "    se_rms = worst_se / rms\n", (POINTS, *SEMIACTIVE),
      "factor of 2: the constraints' RMS errors from the mean-square errors"),
    M("O25", "review/decision.py", "pct = 100.0 * (best - v) / abs(v) if v != 0 else math.inf", "pct = 100.0 * (best - v) / abs(best) if v != 0 else math.inf",
      ("tests/test_decision.py",), "wrong reference: a better baseline's percentage of the front's value"),
    M("O26", "review/transients.py", 'limits: dict[str, float | None] = {"motor_rattle": space, "suspension_travel": clearance, "contact_force_total": load}',
      'limits: dict[str, float | None] = {"motor_rattle": clearance, "suspension_travel": space, "contact_force_total": load}', ("tests/test_transients.py",),
      "swapped pair: the transient check's rattle space and clearance"),
    M("O27", "review/transients.py", 'return f"{show(1e3 * t)} ms" if np.isfinite(t) else "n/a"', 'return f"{show(1e6 * t)} ms" if np.isfinite(t) else "n/a"',
      ("tests/test_transients.py",), "wrong unit: the airborne time in µs labelled ms"),
    M("O28", "simulate/validity.py", '"time_beyond_s": float(np.count_nonzero(over) * dt),', '"time_beyond_s": float((np.count_nonzero(over) - 1) * dt),',
      (MISC,), "off by one: the time beyond a limit one sample short"),
    M("O29", "simulate/validity.py", '"tyre_tension": _beyond(t, ft > w, ft, w)}', '"tyre_tension": _beyond(t, ft > -w, ft, w)}', (MISC,),
      "sign: the tyre-tension check against minus the static load"),
    M("O30", "metrics/validity.py", "over = [v > c[3] for v, c in zip(flat, checks)]", "over = [v >= c[3] for v, c in zip(flat, checks)]",
      ("tests/test_validity_warnings.py",), "<= for <: a spectral warning at the limit itself"),
    M("O31", "metrics/validity.py", "SIGMA_FACTOR = 3.0", "SIGMA_FACTOR = 2.0", ("tests/test_validity_warnings.py",),
      "wrong factor: 2σ instead of 3σ against the clearance"),
    M("O32", "review/claims.py", "flags = [ai < 0.75 * hi, ad < 0.75 * hd, rel <= 0.10]", "flags = [ai < 0.75 * hi, ad < 0.75 * hi, rel <= 0.10]",
      (MISC,), "copy-paste: the detached drop measured against the integral's Table II peak"),
    M("O33", "review/claims.py", "low_ok = all(v < 15.0 for (c, _), v in hop.items() if c == \"seed-low\")",
      "low_ok = all(v <= 15.0 for (c, _), v in hop.items() if c == \"seed-low\")", (MISC,),
      "< for <=: the wheel hop at exactly 15 Hz"),
    M("O34", "optimizers/optuna/worker.py", "k = min(batch, missing) if stop_after is None else min(batch, missing, stop_after - new)",
      "k = batch if stop_after is None else min(batch, missing, stop_after - new)", (MISC, "tests/test_optimize.py::test_optuna_interrupted_and_rerun_keeps_earlier_trials"),
      "clip bound: the last batch not cut to the trials still missing"),
    M("O36", "simulate/validity.py", '"first_s": float(t[np.argmax(over)]) if hit else None,', '"first_s": float(t[np.argmax(over) + 1]) if hit else None,',
      (MISC,), "one-sample lag: the first time beyond a limit"),
    M("O35", "metrics/vehicle_coherent.py", "``H_L = H_fl + H_rl e^{−jωτ}``", "``H_L = H_fl + H_rl e^{+jωτ}``", (AXLES,),
      "docstring only (control: an equivalent mutation that must survive)"),
)

# survivors with no observable effect, and why (ids of MUTATIONS)
EQUIVALENT: dict[str, str] = {
    "O35": "a docstring: no behaviour changes (a control that the round reports survivors at all)",
}


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float) -> tuple[int | None, str, float]:
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
        return p.returncode, p.stdout + p.stderr, time.perf_counter() - t0
    except subprocess.TimeoutExpired as exc:
        out = (exc.stdout or b"") if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        return None, str(out), time.perf_counter() - t0


def _failed_tests(output: str) -> list[str]:
    return [line.split(" ", 1)[1].split(" - ")[0] for line in output.splitlines() if line.startswith(("FAILED ", "ERROR "))]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="*", help="mutation ids to run (default: all)")
    ap.add_argument("--timeout", type=float, default=400.0, help="seconds per pytest run (a timeout counts as killed)")
    ap.add_argument("--json", type=Path, default=Path(__file__).with_name("planted_bugs.json"), help="where to write the results")
    ap.add_argument("--list", action="store_true", help="print the mutations and exit")
    ap.add_argument("--no-baseline", action="store_true", help="skip the unmutated run of the listed test files")
    ap.add_argument("--before", action="store_true", help="run the blind-spot mutations against the tests that existed before "
                    "issue 24 instead (they should survive: that is what made them blind spots); JSON to planted_bugs_before.json")
    args = ap.parse_args(argv)
    chosen = [m for m in MUTATIONS if not args.only or m.id in args.only]
    if args.before:
        chosen = [replace(m, tests=m.before) for m in chosen if m.before]
        if args.json == Path(__file__).with_name("planted_bugs.json"):
            args.json = Path(__file__).with_name("planted_bugs_before.json")
    if args.list:
        for m in chosen:
            print(f"{m.id}  {m.file:32s} {m.slip}")
        return 0
    results: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory(prefix="mounttune-planted-") as tmp:
        work = Path(tmp)
        for d in ("src", "tests", "studies"):
            shutil.copytree(ROOT / d, work / d, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache"))
        for f in ("pyproject.toml",):
            shutil.copy2(ROOT / f, work / f)
        env = {**os.environ, "PYTHONPATH": str(work / "src"), "PYTHONDONTWRITEBYTECODE": "1"}
        pytest = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-o", "addopts="]
        if not args.no_baseline:
            files = sorted({t for m in chosen for t in m.tests})
            rc, out, secs = _run(pytest + files, work, env, args.timeout * 3)
            print(f"baseline: {len(files)} test files, rc {rc}, {secs:.0f} s", flush=True)
            if rc != 0:
                print(out[-3000:])
                print("the unmutated tests fail: the round would mean nothing", file=sys.stderr)
                return 1
        t_all = time.perf_counter()
        for m in chosen:
            path = work / "src" / "mounttune" / m.file
            text = path.read_text()
            count = text.count(m.old)
            if count != 1:
                results.append({"id": m.id, "file": m.file, "slip": m.slip, "status": "stale", "found": count})
                print(f"{m.id} STALE (old text found {count} times)", flush=True)
                continue
            try:
                path.write_text(text.replace(m.old, m.new))
                rc, out, secs = _run(pytest + list(m.tests), work, env, args.timeout)
            finally:
                path.write_text(text)
            status = "killed" if rc != 0 else "survived"
            failed = _failed_tests(out)
            entry: dict[str, object] = {"id": m.id, "file": m.file, "slip": m.slip, "tests": list(m.tests), "status": status,
                                        "seconds": round(secs, 1), "failed": failed[:3], "timeout": rc is None}
            if status == "survived" and m.id in EQUIVALENT:
                entry["equivalent"] = EQUIVALENT[m.id]
            results.append(entry)
            print(f"{m.id} {status:8s} {secs:6.1f} s  {m.file}: {m.slip}" + (f"  [{failed[0]}]" if failed else ""), flush=True)
        total = time.perf_counter() - t_all
    counts = {s: sum(r["status"] == s for r in results) for s in ("killed", "survived", "stale")}
    summary = {
        "planted": len(results), **counts,
        "survivors": [{"id": r["id"], "equivalent": r.get("equivalent")} for r in results if r["status"] == "survived"],
        "seconds": round(total, 1), "timeout_s": args.timeout, "python": sys.version.split()[0],
        "date": time.strftime("%Y-%m-%d %H:%M", time.gmtime()), "load_average_at_end": os.getloadavg()[0],
        "results": results,
    }
    args.json.write_text(json.dumps(summary, indent=1, ensure_ascii=False) + "\n")
    print(json.dumps({k: v for k, v in summary.items() if k != "results"}, ensure_ascii=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
