"""Throughput of mounttune's exact RMS against the naive per-design path and grid quadrature.

Measures, in one run on one core (BLAS threads pinned to 1):

* ``designs_per_s``: exact RMS of contact force and body acceleration of the 3-DOF suspended-motor
  quarter car, batches of 1e5 random designs (mounttune.metrics.rms: transfer polynomials +
  Åström's H2 recursion, vectorised over designs), best wall time of 3; ``designs_per_cpu_s`` the
  same by the process's CPU time (the machine is shared: wall time depends on the others' load);
* ``kernel_designs_per_s``: the same variances through ``exact_variance`` (no RMS wrapper), and
  ``problem_designs_per_s``: the same designs through ``QuarterCarProblem.evaluate`` (a study with
  the six parameters as variables and the two outputs as objectives, no constraints);
* ``naive_designs_per_s``: per design, build the matrices and the state space, solve the Lyapunov
  equation with scipy.linalg.solve_continuous_lyapunov, read the two outputs;
* ``grid_designs_per_s``: frequency-grid quadrature (trapezoid rule on 2000 log-spaced frequencies
  over 0.01–1000 Hz, vectorised over designs) — an approximate method, with its error reported;
* ``max_rel_error``: of the exact path against the scipy path, over the designs the naive path ran;
* ``one_design_us``: one design per call (µs per call, the best of several rounds of many calls),
  through ``rms``, ``exact_variance`` and ``QuarterCarProblem.evaluate``, against, interleaved in
  the same rounds, one ``scipy.linalg.solve_continuous_lyapunov`` of the same 6-state system
  (matrices built beforehand), the whole naive path for that design, and python-control's
  ``control.norm(sys, 2)`` of the same two-output system (skipped, with a note, if ``control`` is
  not installed: ``pip install control``, or the project's ``bench`` extra);
* with ``--baseline-src DIR``: ``designs_per_s`` and the one-design ``rms`` call of another source
  tree (the code before a change), each tree in fresh processes, interleaved ``--repeat`` times.

Prints JSON with ``--json``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Callable  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as la  # noqa: E402
from _harness import (  # benchmarks/_harness.py (the script's folder is on sys.path)
    emit,
    timed,
)

from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import parse_study
from mounttune.metrics.exact import exact_variance
from mounttune.metrics.response import frequency_response
from mounttune.metrics.rms import rms
from mounttune.models.quarter import preset
from mounttune.road.spectrum import RoadSpectrum

OUTPUTS = ["contact_force", "body_accel"]
ROAD = RoadSpectrum.iso("C", 20.0)
RANGES = {"k1": (1.2e5, 4e5), "k2": (1e4, 4e4), "c2": (500.0, 4000.0), "m3": (10.0, 40.0), "k3": (5e3, 2e5), "c3": (50.0, 5000.0)}
ROOT = Path(__file__).resolve().parents[1]


def random_designs(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {k: np.exp(rng.uniform(np.log(lo), np.log(hi), n)) for k, (lo, hi) in RANGES.items()}


def exact(designs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    res = rms(preset("seed-low", "suspended", **designs), ROAD, OUTPUTS)
    return res.values


def kernel(designs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return exact_variance(preset("seed-low", "suspended", **designs), ROAD, OUTPUTS)


def problem() -> QuarterCarProblem:
    """The study of the benchmark: the six parameters as variables, the two outputs as objectives."""
    variables = {k: {"low": lo, "high": hi} for k, (lo, hi) in RANGES.items()}
    return QuarterCarProblem(parse_study({"variables": variables, "objectives": OUTPUTS, "constraints": {}}))


def state_space(p: dict[str, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (6, 6), B (6, 1), C (2, 6) of one design written out by hand: states x − x0 and ẋ, input ẋ0."""
    m = np.diag([p["m1"], p["m2"], p["m3"]])
    k = np.array([[p["k1"] + p["k2"] + p["k3"], -p["k2"], -p["k3"]], [-p["k2"], p["k2"], 0.0], [-p["k3"], 0.0, p["k3"]]])
    c = np.array([[p["c1"] + p["c2"] + p["c3"], -p["c2"], -p["c3"]], [-p["c2"], p["c2"], 0.0], [-p["c3"], 0.0, p["c3"]]])
    minv = np.linalg.inv(m)
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ k, -minv @ c]])
    b = np.concatenate([-np.ones(3), minv @ np.array([p["c1"], 0.0, 0.0])])[:, None]
    # k1·(x1 − x0) and the ẍ2 row (no direct term: the body has no damper to the road)
    return a, b, np.vstack([[p["k1"], 0, 0, 0, 0, 0], a[4]])


def design(designs: dict[str, np.ndarray], i: int) -> dict[str, float]:
    base = preset("seed-low", "suspended")
    return {k: float(getattr(base, k)) for k in ("m1", "m2", "c1")} | {k: float(v[i]) for k, v in designs.items()}


def naive_one(p: dict[str, float]) -> np.ndarray:
    a, b, c = state_space(p)
    gram = la.solve_continuous_lyapunov(a, -b @ b.T)
    return np.sqrt(0.5 * ROAD.white_velocity_psd * np.einsum("ij,jk,ik->i", c, gram, c))


def naive(designs: dict[str, np.ndarray], count: int) -> dict[str, np.ndarray]:
    """Per design: the 6-state matrices written out by hand, scipy's Lyapunov solver, two outputs."""
    out = {n: np.empty(count) for n in OUTPUTS}
    for i in range(count):
        out["contact_force"][i], out["body_accel"][i] = naive_one(design(designs, i))
    return out


def grid(designs: dict[str, np.ndarray], count: int, points: int = 2000) -> dict[str, np.ndarray]:
    f = np.geomspace(0.01, 1000.0, points)
    sub = {k: v[:count] for k, v in designs.items()}
    fr = frequency_response(preset("seed-low", "suspended", **sub), f, amplitude=1.0, outputs=OUTPUTS)
    psd = ROAD.displacement_psd(f)
    return {n: np.sqrt(np.trapezoid(fr.amplitude[n] ** 2 * psd, f, axis=-1)) for n in OUTPUTS}


def cpu_seconds(fn: Callable[..., Any], *args: Any, repeat: int = 3) -> float:
    """Best process CPU time (s) of ``repeat`` calls: what the call costs this process, less
    sensitive than wall time to the other processes sharing the machine's two cores."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn(*args)
        best = min(best, time.process_time() - t0)
    return best


def per_call_us(calls: dict[str, Callable[[], Any]], count: int, rounds: int) -> dict[str, float]:
    """µs per call of each function: the best over ``rounds`` of the mean of ``count`` calls, the
    functions interleaved within each round (so that they share the machine's load)."""
    best = {name: float("inf") for name in calls}
    for _ in range(rounds):
        for name, fn in calls.items():
            t0 = time.perf_counter()
            for _ in range(count):
                fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / count * 1e6)
    return best


def one_design(designs: dict[str, np.ndarray], prob: QuarterCarProblem, count: int, rounds: int) -> dict[str, Any]:
    """One design per call: mounttune's three paths and the baselines, interleaved."""
    p = design(designs, 0)
    car = preset("seed-low", "suspended", **{k: p[k] for k in RANGES})
    x = np.array([[p[v.name] for v in prob.variables]])
    a, b, c = state_space(p)
    q = -b @ b.T
    calls: dict[str, Callable[[], Any]] = {
        "rms": lambda: rms(car, ROAD, OUTPUTS),
        "exact_variance": lambda: exact_variance(car, ROAD, OUTPUTS),
        "problem_evaluate": lambda: prob.evaluate(x),
        "scipy_lyapunov_solve": lambda: la.solve_continuous_lyapunov(a, q),
        "scipy_naive_path": lambda: naive_one(p),
    }
    out: dict[str, Any] = {}
    level = 0.5 * ROAD.white_velocity_psd
    ours = rms(car, ROAD, OUTPUTS).values
    total = float(ours["contact_force"] ** 2 + ours["body_accel"] ** 2)
    try:
        import control
    except ImportError:
        out["control_note"] = "python-control not installed (pip install control): control.norm comparison skipped"
    else:
        sys_ = control.ss(a, b, c, np.zeros((2, 1)))
        calls["control_norm_2"] = lambda: control.norm(sys_, 2)
        # ‖G‖₂² of the two-output system is the sum of the two outputs' H2 norms squared
        out["control_rel_error"] = abs(level * float(control.norm(sys_, 2)) ** 2 / total - 1.0)
        out["control_version"] = control.__version__
    out["us_per_call"] = per_call_us(calls, count, rounds)
    out["calls_per_round"] = count
    out["rounds"] = rounds
    return out


BASELINE_CODE = """
import sys, time
sys.path.insert(0, sys.argv[1])
from bench_rms import ROAD, OUTPUTS, random_designs
from mounttune.metrics.rms import rms
from mounttune.models.quarter import preset
d = random_designs(int(sys.argv[2]), seed=1)
car = preset("seed-low", "suspended", **d)
rms(preset("seed-low", "suspended", **random_designs(1000, seed=2)), ROAD, OUTPUTS)
best = float("inf")
for _ in range(3):
    t = time.perf_counter(); rms(car, ROAD, OUTPUTS); best = min(best, time.perf_counter() - t)
one = preset("seed-low", "suspended", **{k: float(v[0]) for k, v in d.items()})
rms(one, ROAD, OUTPUTS)
b1 = float("inf")
for _ in range(5):
    t = time.perf_counter()
    for _ in range(100):
        rms(one, ROAD, OUTPUTS)
    b1 = min(b1, (time.perf_counter() - t) / 100)
print(int(sys.argv[2]) / best, b1 * 1e6)
"""


def before_after(baseline_src: str, batch: int, repeat: int) -> dict[str, Any]:
    """``designs_per_s`` and the one-design ``rms`` (µs) of this tree and of ``baseline_src``, each in
    fresh processes, interleaved ``repeat`` times."""
    trees = {"after": str(ROOT / "src"), "before": baseline_src}
    runs: dict[str, dict[str, list[float]]] = {k: {"designs_per_s": [], "one_design_rms_us": []} for k in trees}
    for _ in range(repeat):
        for label, src in trees.items():
            env = dict(os.environ, PYTHONPATH=src)
            r = subprocess.run([sys.executable, "-c", BASELINE_CODE, str(Path(__file__).parent), str(batch)],
                               env=env, capture_output=True, text=True, check=True)
            rate, one = map(float, r.stdout.split()[-2:])
            runs[label]["designs_per_s"].append(rate)
            runs[label]["one_design_rms_us"].append(one)
    best = {k: {"designs_per_s": max(v["designs_per_s"]), "one_design_rms_us": min(v["one_design_rms_us"])} for k, v in runs.items()}
    return {
        "runs": runs,
        "best": best,
        "batch_speedup": best["after"]["designs_per_s"] / best["before"]["designs_per_s"],
        "one_design_speedup": best["before"]["one_design_rms_us"] / best["after"]["one_design_rms_us"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--batch", type=int, default=100_000)
    ap.add_argument("--naive", type=int, default=2_000, help="designs run through the naive path")
    ap.add_argument("--grid", type=int, default=10_000, help="designs run through grid quadrature")
    ap.add_argument("--calls", type=int, default=200, help="one-design calls per round")
    ap.add_argument("--rounds", type=int, default=7, help="rounds of one-design calls (the best counts)")
    ap.add_argument("--baseline-src", help="also measure the source tree DIR (before a change) in fresh processes")
    ap.add_argument("--repeat", type=int, default=3, help="interleaved runs per tree with --baseline-src")
    args = ap.parse_args()
    load_start = list(os.getloadavg())
    designs = random_designs(args.batch, seed=1)
    exact(random_designs(1000, seed=2))  # warm-up
    prob = problem()
    X = np.column_stack([designs[v.name] for v in prob.variables])
    prob.evaluate(X[:1000])
    t_exact, fast = timed(exact, designs)
    cpu_exact = cpu_seconds(exact, designs)
    t_kernel, var = timed(kernel, designs)
    t_problem, ev = timed(prob.evaluate, X)
    t_naive, slow = timed(naive, designs, args.naive, repeat=1)
    t_grid, approx = timed(grid, designs, args.grid, repeat=1)
    rel = max(float(np.max(np.abs(fast[n][: args.naive] / slow[n] - 1.0))) for n in OUTPUTS)
    grid_err = max(float(np.max(np.abs(approx[n] / fast[n][: args.grid] - 1.0))) for n in OUTPUTS)
    # the three mounttune paths give the same numbers (the problem's objectives are the RMS values)
    same = max(float(np.max(np.abs(np.sqrt(var[n]) / fast[n] - 1.0))) for n in OUTPUTS)
    same = max(same, max(float(np.max(np.abs(ev.F[:, j] / fast[n] - 1.0))) for j, n in enumerate(prob.objectives)))
    rate = args.batch / t_exact
    one = one_design(designs, prob, args.calls, args.rounds)
    us = one["us_per_call"]
    result: dict[str, Any] = {
        "designs_per_s": rate,
        "batch": args.batch,
        "seconds_per_batch": t_exact,
        "designs_per_cpu_s": args.batch / cpu_exact,
        "kernel_designs_per_s": args.batch / t_kernel,
        "problem_designs_per_s": args.batch / t_problem,
        "paths_max_rel_difference": same,
        "naive_designs_per_s": args.naive / t_naive,
        "speedup_vs_naive": rate / (args.naive / t_naive),
        "grid_designs_per_s": args.grid / t_grid,
        "speedup_vs_grid": rate / (args.grid / t_grid),
        "grid_max_rel_error": grid_err,
        "max_rel_error": rel,
        "one_design": one,
        "targets": {
            "designs_per_s >= 4e6": rate >= 4e6,
            "one design (rms) <= 300 us": us["rms"] <= 300.0,
            "one design (rms) < one scipy Lyapunov solve": us["rms"] < us["scipy_lyapunov_solve"],
            "one design (rms) < control.norm(sys, 2)": us["rms"] < us["control_norm_2"] if "control_norm_2" in us else None,
        },
        "outputs": OUTPUTS,
        "machine": f"{platform.machine()}, {os.cpu_count()} cpus, python {platform.python_version()}, numpy {np.__version__}",
        "loadavg_start": load_start,
    }
    if args.baseline_src:
        result["before_after"] = before_after(args.baseline_src, args.batch, args.repeat)
    result["loadavg_end"] = list(os.getloadavg())
    emit(result, args.json)


if __name__ == "__main__":
    main()
