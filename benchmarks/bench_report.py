"""What the report costs `mounttune pareto` on the default study, whole process; prints JSON (``--json``).

The same command with and without the report (``--no-report``), interleaved, ``--runs`` times
each, in one run of this script (so both see the same machine load); medians of wall and CPU time
(user + system of the child: less sensitive to other work on a shared machine). Targets: the
report (its figures, the decision's evidence, the limit front) adds ≤ 0.5 s (issue 20) and the
whole run is ≤ 1.5× the run without it (issue 21). The load average is recorded at the start and
the end.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import emit  # benchmarks/_harness.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
TARGET_ADDED_S = 0.5
TARGET_RATIO = 1.5


def _mounttune() -> list[str]:
    exe = Path(sys.executable).with_name("mounttune")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "mounttune.cli"]


def _run(args: list[str], cwd: Path) -> dict[str, float]:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(_mounttune() + args, cwd=cwd, check=True, capture_output=True, env=dict(os.environ, MPLBACKEND="Agg"))
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall": wall, "cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    load_start = os.getloadavg()[0]
    times: dict[str, list[dict[str, float]]] = {"with_report": [], "no_report": []}
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        for k in range(args.runs):
            times["no_report"].append(_run(["pareto", "--out", f"n{k}", "--no-report"], d))
            times["with_report"].append(_run(["pareto", "--out", f"r{k}"], d))
    med = {name: {q: statistics.median(t[q] for t in runs) for q in ("wall", "cpu")} for name, runs in times.items()}
    out = {
        "runs": args.runs,
        "load_average_start": load_start,
        "load_average_end": os.getloadavg()[0],
        "no_report_s": med["no_report"],
        "with_report_s": med["with_report"],
        "added_s": {q: med["with_report"][q] - med["no_report"][q] for q in ("wall", "cpu")},
        "ratio": {q: med["with_report"][q] / med["no_report"][q] for q in ("wall", "cpu")},
        "target_added_s": TARGET_ADDED_S,
        "target_ratio": TARGET_RATIO,
    }
    emit(out, args.json)


if __name__ == "__main__":
    main()
