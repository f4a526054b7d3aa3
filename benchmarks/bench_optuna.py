"""Benchmark of the optuna path at the storage's floor (issue 21); prints JSON (``--json``) or a table.

Cases, each run in a fresh process (``PYTHONPATH`` = this tree's ``src``, or ``--baseline-src``:
another source tree, the code before a change), interleaved ``--repeat`` times so that both see the
same machine load; the load average is recorded at the start, per case and at the end:

* ``journal``: 2000 trials of the default study (``studies/default.toml``: NSGA-II, population and
  batch 50, seed 1) on a fresh journal file in a temporary folder, ``optimize(...)`` timed in the
  process; the journal's records are counted (its lines: optuna writes one JSON record per line)
  and so are the ``fsync`` calls (``os.fsync`` wrapped in the process);
* ``memory``: the same on optuna's in-memory store (the same worker loop, no file);
* ``own_loop``: the floor of any optuna run on this objective — optuna's own batched ask/tell loop
  written from its public API (ask 50, evaluate them together, ``set_constraint``, tell), in memory;
* ``evaluate``: the objective alone, 40 batches of 50 designs drawn at random within the bounds;
* ``vehicle``: ``mounttune pareto studies/vehicle.toml --out DIR --json`` as a whole process (1000
  journal trials, report, decision), the wall clock of the subprocess.

With ``--baseline-src`` the journal, memory and vehicle cases also run on the other tree, and the
fronts are compared: the default study's candidates (designs, objectives, constraints in trial
order) and the vehicle study's ``front.csv``, byte for byte. Derived figures: journal / memory (the
storage's cost over no storage), records and ``fsync`` calls per trial, the sampler's own cost per
trial ((own_loop − evaluate) / 2000: optuna's NSGA-II, not mounttune's code), mounttune's loop over
optuna's own (memory − own_loop), and speed-ups over the baseline tree (ratios of medians).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _harness import emit  # benchmarks/_harness.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "studies" / "default.toml"
VEHICLE = ROOT / "studies" / "vehicle.toml"
TRIALS = 2000

# one case in a fresh process: argv = case, study file, output folder; prints one JSON line
CASE = r"""
import json, os, sys, time
from pathlib import Path
import numpy as np
case, study_file, out = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
trials = int(sys.argv[4])
fsyncs = [0]
real_fsync = os.fsync
def counting_fsync(fd):
    fsyncs[0] += 1
    return real_fsync(fd)
os.fsync = counting_fsync
from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import load_study
p = QuarterCarProblem(load_study(study_file))
settings = {"trials": trials, "population": 50, "batch": 50}
result = {}
if case in ("journal", "memory"):
    from mounttune.optimizers import optimize
    t = time.perf_counter()
    front = optimize(p, "optuna", settings, seed=1, results_dir=out if case == "journal" else None, study_name="bench")
    result["wall_s"] = time.perf_counter() - t
    c = front.candidates
    np.savez(out / "candidates.npz", X=c.X, F=c.F, C=c.C)
    if case == "journal":
        result["records"] = (out / "optuna.journal").read_bytes().count(b"\n")
    result["fsyncs"] = fsyncs[0]
    result["complete"] = len(c.X)
elif case == "own_loop":
    import optuna, warnings
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    limits = np.asarray(p.limits, dtype=float)
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        sampler = optuna.samplers.NSGAIISampler(population_size=50, seed=1, crossover=optuna.samplers.nsgaii.SBXCrossover())
    study = optuna.create_study(directions=["minimize"] * len(p.objectives), sampler=sampler)
    done = 0
    while done < trials:
        asked = [study.ask() for _ in range(min(50, trials - done))]
        X = np.array([[a.suggest_float(v.name, v.low, v.high, log=v.log) for v in p.variables] for a in asked])
        ev = p.evaluate(X)
        for a, f, c in zip(asked, np.asarray(ev.F), np.asarray(ev.C)):
            for name, value, limit in zip(p.constraint_names, c, limits):
                a.set_constraint(name, float((value - limit) / abs(limit)))
            study.tell(a, [float(x) for x in f])
        done += len(asked)
    result["wall_s"] = time.perf_counter() - t
elif case == "evaluate":
    rng = np.random.default_rng(0)
    lo = np.array([v.low for v in p.variables]); hi = np.array([v.high for v in p.variables])
    batches = [lo * (hi / lo) ** rng.random((50, len(lo))) for _ in range(trials // 50)]
    t = time.perf_counter()
    for X in batches:
        p.evaluate(X)
    result["wall_s"] = time.perf_counter() - t
print(json.dumps(result))
"""


def run_case(case: str, src: Path, trials: int) -> dict[str, Any]:
    """One case in a fresh process importing mounttune from ``src``: its timings and counts."""
    env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg")
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="mt-bench-optuna-") as tmp:
        out = Path(tmp)
        if case == "vehicle":
            exe = [sys.executable, "-m", "mounttune", "pareto", str(VEHICLE), "--out", str(out / "vehicle"), "--json"]
            t = time.perf_counter()
            p = subprocess.run(exe, env=env, capture_output=True, text=True, cwd=tmp)
            wall = time.perf_counter() - t
            if p.returncode != 0:
                raise RuntimeError(f"vehicle ({src}): exit status {p.returncode}: {p.stderr[-2000:]}")
            journal = out / "vehicle" / "optuna.journal"
            records = journal.read_bytes().count(b"\n")
            provenance = json.loads(p.stdout)["provenance"]
            complete, optimiser = provenance["evaluations"], provenance["wall_time_s"]
            return {"wall_s": wall, "optimiser_s": optimiser, "records": records, "complete": complete, "front_csv": (out / "vehicle" / "front.csv").read_text(), "loadavg_1min_at_start": load}
        p = subprocess.run([sys.executable, "-c", CASE, case, str(DEFAULT), str(out), str(trials)], env=env, capture_output=True, text=True, cwd=tmp)
        if p.returncode != 0:
            raise RuntimeError(f"{case} ({src}): exit status {p.returncode}: {p.stderr[-2000:]}")
        result: dict[str, Any] = json.loads(p.stdout.strip().splitlines()[-1])
        if (out / "candidates.npz").exists():
            import numpy as np

            with np.load(out / "candidates.npz") as z:
                result["candidates"] = {k: z[k].tolist() for k in ("X", "F", "C")}
        result["loadavg_1min_at_start"] = load
        return result


def _summary(values: list[float]) -> dict[str, Any]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "runs": values}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions of every case (interleaved)")
    ap.add_argument("--trials", type=int, default=TRIALS, help="trials of the default-study cases (default 2000)")
    ap.add_argument("--baseline-src", help="also run the journal, memory and vehicle cases importing mounttune from this src tree")
    ap.add_argument("--no-vehicle", action="store_true", help="skip the vehicle study (its run takes ~15-40 s per tree)")
    ap.add_argument("--vehicle-only", action="store_true", help="only the vehicle study (more repetitions of the noisiest case)")
    args = ap.parse_args()
    import optuna

    trees = {"after": ROOT / "src"}
    if args.baseline_src:
        trees["before"] = Path(args.baseline_src).resolve()
    default_cases = () if args.vehicle_only else ("memory", "journal")
    vehicle_cases = () if args.no_vehicle else ("vehicle",)
    cases = [] if args.vehicle_only else [("own_loop", "after"), ("evaluate", "after")]
    for case in default_cases + vehicle_cases:
        cases += [(case, label) for label in trees]
    out: dict[str, Any] = {
        "cpus": os.cpu_count(),
        "loadavg_start": list(os.getloadavg()),
        "python": platform.python_version(),
        "optuna": optuna.__version__,
        "study": "studies/default.toml (NSGA-II, population and batch 50, seed 1)",
        "trials": args.trials,
        "repeat": args.repeat,
        "baseline_src": args.baseline_src,
    }
    t_all = time.perf_counter()
    runs: dict[str, list[dict[str, Any]]] = {}
    for _ in range(args.repeat):
        for case, label in cases:
            runs.setdefault(f"{case}/{label}", []).append(run_case(case, trees[label], args.trials))
    out["loadavg_end"] = list(os.getloadavg())
    out["bench_wall_s"] = time.perf_counter() - t_all
    wall = {k: _summary([r["wall_s"] for r in v]) for k, v in runs.items()}
    med = {k: v["median"] for k, v in wall.items()}
    out["wall_s"] = wall
    out["loadavg_1min_at_case_start"] = {k: [r["loadavg_1min_at_start"] for r in v] for k, v in runs.items()}
    n = args.trials
    targets: dict[str, bool] = {}
    if not args.vehicle_only:
        out["ms_per_trial"] = {k: 1000 * med[k] / n for k in med if not k.startswith("vehicle")}
        out["journal_records_per_trial"] = {label: runs[f"journal/{label}"][0]["records"] / n for label in trees}
        out["journal_fsyncs_per_trial"] = {label: runs[f"journal/{label}"][0]["fsyncs"] / n for label in trees}
        out["journal_over_memory"] = med["journal/after"] / med["memory/after"]
        # pairs of one repetition (run back to back): the spread of the ratio under the machine's load
        out["journal_over_memory_per_repeat"] = [j["wall_s"] / m["wall_s"] for j, m in zip(runs["journal/after"], runs["memory/after"])]
        out["sampler_ms_per_trial"] = 1000 * (med["own_loop/after"] - med["evaluate/after"]) / n  # optuna's NSGA-II itself
        out["evaluate_ms_per_trial"] = 1000 * med["evaluate/after"] / n
        out["loop_over_own_loop_memory"] = med["memory/after"] / med["own_loop/after"]  # mounttune's worker loop vs optuna's own
        targets["journal<=2x_memory"] = bool(out["journal_over_memory"] <= 2.0)
        targets["journal_records_per_trial<=1.5"] = bool(out["journal_records_per_trial"]["after"] <= 1.5)
    if vehicle_cases:
        out["vehicle_journal_records_per_trial"] = {label: runs[f"vehicle/{label}"][0]["records"] / runs[f"vehicle/{label}"][0]["complete"] for label in trees}
        # the optimiser's own wall time inside the vehicle run (its provenance): the part this path controls
        out["vehicle_optimiser_s"] = {label: _summary([r["optimiser_s"] for r in runs[f"vehicle/{label}"]]) for label in trees}
    if "before" in trees:
        compared = default_cases + vehicle_cases
        out["speedup_vs_baseline"] = {case: med[f"{case}/before"] / med[f"{case}/after"] for case in compared}
        out["speedup_vs_baseline_per_repeat"] = {case: [b["wall_s"] / a["wall_s"] for a, b in zip(runs[f"{case}/after"], runs[f"{case}/before"])] for case in compared}
        if default_cases:
            out["default_candidates_identical_to_baseline"] = {k: runs["journal/after"][0]["candidates"][k] == runs["journal/before"][0]["candidates"][k] for k in ("X", "F", "C")}
            out["default_memory_candidates_identical_to_baseline"] = all(
                runs["memory/after"][0]["candidates"][k] == runs["memory/before"][0]["candidates"][k] for k in ("X", "F", "C")
            )
        if vehicle_cases:
            out["vehicle_optimiser_speedup_vs_baseline"] = out["vehicle_optimiser_s"]["before"]["median"] / out["vehicle_optimiser_s"]["after"]["median"]
            out["vehicle_front_csv_identical_to_baseline"] = all(
                a["front_csv"] == b["front_csv"] for a, b in zip(runs["vehicle/after"], runs["vehicle/before"])
            )
            targets["vehicle_end_to_end>=1.7x_baseline"] = bool(out["speedup_vs_baseline"]["vehicle"] >= 1.7)
    out["targets_met"] = targets
    emit(out, args.json)


if __name__ == "__main__":
    main()
