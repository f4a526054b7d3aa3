"""Benchmark of start-up: ``mounttune --help`` and ``mounttune rms --json`` against ``import numpy, scipy``.

Every case is a new process, run ``--runs`` times (default 7), the cases interleaved (each round runs
every case once, in an order rotated per round, so that a change of load hits all cases alike);
each figure is the median of its runs, all measured in this one run on this machine:

* ``baseline_s``: ``python -c "import numpy, scipy"`` (the floor of any command that computes);
* ``help_s``: ``mounttune --help``; ``rms_json_s``: ``mounttune rms --json`` (three structures, exact
  RMS of the default car on ISO C at 20 m/s), both through the installed ``mounttune`` script
  (``python -m mounttune.cli`` where there is none) with ``PYTHONPATH`` set to this tree's ``src``;
* ``python_startup_s``: ``python -c pass``, for scale;
* with ``--before-src DIR`` (another source tree, e.g. the code before the lazy imports), the two
  commands again on that tree, in the same rounds: ``help_before_s``, ``rms_json_before_s``.

Bytecode: every case runs with its compiled modules cached (``PYTHONPYCACHEPREFIX`` set to a
temporary folder, filled by one untimed run of each case), as an installed package runs. This
machine's environment sets ``PYTHONDONTWRITEBYTECODE=1``, so a ``mounttune`` started from the
editable source tree compiles every one of its modules on every start; ``help_uncached_s`` and
``rms_json_uncached_s`` time that case too (numpy and scipy keep the bytecode pip wrote for them).

Process times are ``{"wall": s, "cpu": s}`` (CPU: user + system of the child, less sensitive than
wall time to other work on a shared machine). ``ratios`` divide each command's median by the
baseline's (wall and CPU); targets (issue 21): ``help`` and ``rms_json`` ≤ 1.5× on wall time.
``heavy_modules`` lists, per command, the heavy libraries its process imported (none expected;
``tests/test_startup.py`` checks the same without timing).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_RATIO = 1.5
HEAVY = ("matplotlib", "casadi", "cvxpy", "optuna", "jinja2", "playwright", "psycopg2", "scipy.special", "scipy.linalg", "scipy.optimize")
COMMANDS = {"help": ["--help"], "rms_json": ["rms", "--json"]}
PROBE = (
    "import contextlib, io, json, sys\n"
    "from mounttune.cli import main\n"
    "with contextlib.redirect_stdout(io.StringIO()):\n"
    "    try:\n"
    "        main(sys.argv[1:])\n"
    "    except SystemExit:\n"
    "        pass\n"
    f"print(json.dumps([n for n in {HEAVY!r} if any(m == n or m.startswith(n + '.') for m in sys.modules)]))\n"
)


def _mounttune() -> list[str]:
    exe = Path(sys.executable).with_name("mounttune")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "mounttune.cli"]


def _env(src: Path, pycache: str | None) -> dict[str, str]:
    """The environment of a case: ``src`` first on the path; bytecode cached in ``pycache``, or never written."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "PYTHONPYCACHEPREFIX")}
    env["PYTHONPATH"] = str(src)
    if pycache is None:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
    else:
        env["PYTHONPYCACHEPREFIX"] = pycache
    return env


def _run_once(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall and CPU (user + system of the child) seconds of one new process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, cwd=ROOT, env=env)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def _measure(args: argparse.Namespace, pycache: str) -> dict[str, object]:
    env = _env(ROOT / "src", pycache)
    cases: dict[str, tuple[list[str], dict[str, str]]] = {
        "python_startup": ([sys.executable, "-c", "pass"], env),
        "baseline": ([sys.executable, "-c", "import numpy, scipy"], env),
    }
    for name, argv in COMMANDS.items():
        cases[name] = (_mounttune() + argv, env)
        cases[f"{name}_uncached"] = (_mounttune() + argv, _env(ROOT / "src", None))
    if args.before_src is not None:
        for name, argv in COMMANDS.items():
            cases[f"{name}_before"] = (_mounttune() + argv, _env(args.before_src, pycache))
    out: dict[str, object] = {"cpus": os.cpu_count(), "runs": args.runs, "load_average_start": os.getloadavg()[0]}
    for argv, case_env in cases.values():  # warm the file cache and __pycache__ once, untimed
        subprocess.run(argv, check=True, capture_output=True, cwd=ROOT, env=case_env)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in cases}
    names = list(cases)
    for r in range(args.runs):
        for name in names[r % len(names):] + names[: r % len(names)]:
            times[name].append(_run_once(*cases[name]))
    for name, runs in times.items():
        out[f"{name}_s"] = {"wall": statistics.median(w for w, _ in runs), "cpu": statistics.median(c for _, c in runs)}
    base = out["baseline_s"]
    assert isinstance(base, dict)
    ratios: dict[str, dict[str, float]] = {}
    for name in times:
        if name in ("python_startup", "baseline"):
            continue
        fig = out[f"{name}_s"]
        assert isinstance(fig, dict)
        ratios[name] = {kind: fig[kind] / base[kind] for kind in ("wall", "cpu")}
    out["ratios"] = ratios
    out["target_ratio"] = TARGET_RATIO
    out["met"] = {name: ratios[name]["wall"] <= TARGET_RATIO for name in COMMANDS}
    out["heavy_modules"] = {
        name: json.loads(subprocess.run([sys.executable, "-c", PROBE, *argv], check=True, capture_output=True, text=True, cwd=ROOT, env=env).stdout)
        for name, argv in COMMANDS.items()
    }
    if args.before_src is not None:
        out["before_src"] = str(args.before_src)
    out["load_average_end"] = os.getloadavg()[0]
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--before-src", type=Path, help="another source tree to time the same commands with (before)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_startup_pycache_") as pycache:
        out = _measure(args, pycache)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        for k, v in out.items():
            print(f"{k:24s} {v:.4g}" if isinstance(v, float) else f"{k:24s} {v}")


if __name__ == "__main__":
    main()
