"""Run time of every ready study, as ``mounttune studies`` quotes it; prints JSON (``--json``) or a table.

Each ready study runs once, as a whole process from an empty working directory (no repository):
``mounttune pareto NAME --out DIR`` (report included), or ``mounttune compare NAME --out DIR`` for a
designs file, with the study's own settings, one at a time. ``run_time_s`` holds the wall times;
``cpu_time_s`` the processes' user + system time (less sensitive to other jobs on the machine);
``help_s`` (``mounttune --help`` in the same run) is the baseline of interpreter start-up. The load
average is recorded at the start and the end: the machine is shared, so the times are a guide.
``mounttune.design.catalogue.RUN_TIME_S`` is ``cpu_time_s`` rounded to two significant digits
(tests/test_ready_studies.py keeps them equal): on a busy machine the wall times say more about the
other jobs than about the study.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import emit  # benchmarks/_harness.py (the script's folder is on sys.path)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    from mounttune.design.catalogue import ready_studies

    exe = Path(sys.executable).parent / "mounttune"
    env = dict(os.environ, MPLBACKEND="Agg")
    out: dict[str, object] = {"cpus": os.cpu_count(), "loadavg_start": list(os.getloadavg())}
    times: dict[str, float] = {}
    cpu: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        subprocess.run([str(exe), "--help"], check=True, capture_output=True, cwd=tmp, env=env)
        out["help_s"] = time.perf_counter() - t
        for study in ready_studies():
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t = time.perf_counter()
            subprocess.run([str(exe), study.command, study.name, "--out", str(Path(tmp) / study.name)],
                           check=True, capture_output=True, cwd=tmp, env=env)
            times[study.name] = time.perf_counter() - t
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu[study.name] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    out["run_time_s"] = times
    out["cpu_time_s"] = cpu  # user + system time of the process: less sensitive to the machine's load than the wall time
    out["loadavg_end"] = list(os.getloadavg())
    emit(out, args.json)


if __name__ == "__main__":
    main()
