"""Benchmark of robust design; prints JSON (``--json``) or a short table.

* ``robust_study_process_s``: ``mounttune pareto --no-report`` of the robust default study as a
  whole process: studies/default.toml with studies/robust.toml's ``[robust]`` table (grid 400², 4
  corners + centre of the k3/c3 box in 2 cases = 10 scenarios, the dense check of every front
  design, the nominal front for the price of robustness); target ≤ 10 s on this 2-core machine.
  Baseline measured in the same run: the same study without ``[robust]`` (studies/default.toml,
  ``nominal_study_process_s``), and their ratio.
* ``shipped_robust_study_process_s``: studies/robust.toml itself (grid 40², with the seed's jump
  simulated for every design in every scenario).
* ``scenario_designs_per_s``: designs × scenarios per second of the robust evaluation alone
  (``QuarterCarProblem.evaluate`` on 400² designs × 10 scenarios), beside the nominal
  evaluation's designs per second (``nominal_designs_per_s``) measured in the same run.
* ``dense_check_s``: the dense check of 231 designs (a front of the robust study) on a 9 × 9 grid in
  2 cases. The load average is recorded at the start and the end: timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _harness import emit, timed  # benchmarks/_harness.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]


def _process(study: Path, out: Path) -> float:
    exe = Path(sys.executable).parent / "mounttune"
    t = time.perf_counter()
    subprocess.run([str(exe), "pareto", str(study), "--out", str(out), "--no-report"], check=True, capture_output=True, cwd=ROOT)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    from mounttune.design.problem import QuarterCarProblem
    from mounttune.design.study import load_study
    from mounttune.optimizers import optimize

    out: dict[str, object] = {"cpus": os.cpu_count(), "loadavg_start": list(os.getloadavg())}
    text = (ROOT / "studies" / "robust.toml").read_text(encoding="utf-8")
    block = text[text.index("\n[robust]") : text.index("\n[[events]]")]
    with tempfile.TemporaryDirectory() as tmp:
        study = Path(tmp) / "robust-default.toml"
        study.write_text((ROOT / "studies" / "default.toml").read_text(encoding="utf-8") + "\n" + block, encoding="utf-8")
        robust = min(_process(study, Path(tmp) / "r") for _ in range(2))
        nominal = min(_process(ROOT / "studies" / "default.toml", Path(tmp) / "n") for _ in range(2))
        shipped = _process(ROOT / "studies" / "robust.toml", Path(tmp) / "s")
    out["robust_study_process_s"] = round(robust, 3)
    out["shipped_robust_study_process_s"] = round(shipped, 3)
    out["nominal_study_process_s"] = round(nominal, 3)
    out["robust_over_nominal_process_ratio"] = round(robust / nominal, 3)
    import dataclasses

    shipped_study = load_study(ROOT / "studies" / "robust.toml")  # its H2 part: no events, their constraint dropped
    rp = QuarterCarProblem(dataclasses.replace(shipped_study, events=(), constraints=tuple(c for c in shipped_study.constraints if "." not in c.metric)))
    npb = QuarterCarProblem(load_study(ROOT / "studies" / "default.toml"))
    g = np.geomspace(5e3, 5e5, 400)
    X = np.column_stack([np.repeat(g, 400), np.tile(np.geomspace(10.0, 1e4, 400), 400)])
    t_r, _ = timed(rp.evaluate, X)
    t_n, _ = timed(npb.evaluate, X)
    scen = len(rp.scenarios) if rp.scenarios is not None else 1
    out["scenarios"] = scen
    out["scenario_designs_per_s"] = round(X.shape[0] * scen / t_r)
    out["nominal_designs_per_s"] = round(X.shape[0] / t_n)
    front = optimize(rp, "grid", {"points": 400})
    t_c, _ = timed(rp.robust_check, front.X, repeat=1)
    out["dense_check_designs"] = len(front)
    out["dense_check_s"] = round(t_c, 3)
    out["loadavg_end"] = list(os.getloadavg())
    emit(out, args.json)


if __name__ == "__main__":
    main()
