"""Benchmark of many workers on one optuna study (issue 9); prints JSON (``--json``) or a short table.

Aggregate trials per second of 1, 2 and 4 worker processes working on the default study
(``studies/default.toml``, its optuna settings: NSGA-II, batch 50) on two stores:

* ``postgresql``: a throwaway PostgreSQL cluster started by this script in a temporary directory
  (the machine's server binaries, run as the ``postgres`` user when we are root, Unix socket only,
  ``fsync=off``), stopped and removed afterwards whatever happens;
* ``journal``: the default journal file ``results/<study>/optuna.journal`` in a temporary folder.

Each worker is a separate process (``multiprocessing``, spawn) that runs the code path of
``mounttune study work`` itself (``mounttune.cli.main(["study", "work", ...])``, after
``mounttune study create`` in the parent); the workers import everything first and then wait on a
barrier, so the clock (barrier → last worker exited) counts opening the study, the trials and the
final front, not interpreter start-up. Every case asks for the same total of complete trials in a
fresh study (``--trials``); the rate is the study's complete trials (a few more than the total when
workers overshoot by their last batch) over that wall time.

The per-trial storage overhead is measured in the same run against the in-memory store: the same
``mounttune.optimizers.optuna.run`` code path, one process, ``InMemoryStorage`` (no storage, no
results folder), same total, batch and seed; overhead = (wall_store − wall_memory) / trials with one
worker. Each case is repeated ``--repeat`` times (interleaved), and the median, min and max are
reported; ratios are of medians (4 workers / 1 worker). The machine's cores and load average at
start, at the start of every case and at the end are recorded: rates on a shared machine are
noisy. On PostgreSQL every worker also counts the SQL statements it sends (SQLAlchemy's
``before_cursor_execute`` event): statements per stored trial measure the round trips
independently of the load.
"""

from __future__ import annotations

import argparse
import contextlib
import glob
import multiprocessing as mp
import os
import platform
import pwd
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _harness import emit  # benchmarks/_harness.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "default.toml"
WORKERS = (1, 2, 4)
STORES = ("postgresql", "journal")


# ----- a throwaway PostgreSQL cluster (as tests/conftest.py) ----------------------------------------
class PgCluster:
    """A PostgreSQL cluster of the machine's server binaries in a temporary directory, on a Unix
    socket only, run as the ``postgres`` user when we are root; ``remove()`` stops and deletes it."""

    def __init__(self) -> None:
        found = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
        which = shutil.which("initdb")
        if not found and not which:
            raise RuntimeError("PostgreSQL server binaries (initdb, pg_ctl) are not installed")
        self.bindir = Path(found[-1]).parent if found else Path(str(which)).parent
        self.root = Path(tempfile.mkdtemp(prefix="mt-bench-pg-", dir="/tmp"))  # short: socket paths ≤ 107 bytes
        self.data, self.sock = self.root / "data", self.root / "sock"
        self.port = 5432  # names the socket file only (listen_addresses='')
        self.prefix: list[str] = []
        self.version = ""
        self._started = False
        self._databases = 0
        try:
            self.sock.mkdir()
            if os.geteuid() == 0:
                pw = pwd.getpwnam("postgres")
                for d in (self.root, self.sock):
                    os.chown(d, pw.pw_uid, pw.pw_gid)
                self.prefix = ["runuser", "-u", "postgres", "--"]
            self._ctl("initdb", "-D", str(self.data), "-A", "trust", "-U", "postgres")
            self.version = self._ctl("postgres", "--version").stdout.strip()
        except BaseException:
            shutil.rmtree(self.root, ignore_errors=True)
            raise

    def _ctl(self, exe: str, *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
        return subprocess.run(self.prefix + [str(self.bindir / exe), *args], check=check, capture_output=True, text=True, timeout=120)

    def start(self) -> None:
        opts = f"-p {self.port} -k {self.sock} -c listen_addresses='' -c max_connections=100 -c fsync=off -c synchronous_commit=off"
        self._started = True
        self._ctl("pg_ctl", "-D", str(self.data), "-o", opts, "-w", "-t", "60", "-l", str(self.root / "log"), "start")

    def new_database(self) -> str:
        self._databases += 1
        name = f"bench{self._databases}"
        self._ctl("createdb", "-h", str(self.sock), "-p", str(self.port), "-U", "postgres", name)
        return f"postgresql+psycopg2://postgres@/{name}?host={self.sock}&port={self.port}"

    def remove(self) -> None:
        if self._started:
            self._ctl("pg_ctl", "-D", str(self.data), "-m", "immediate", "-w", "stop", check=False)
        shutil.rmtree(self.root, ignore_errors=True)


# ----- one case ---------------------------------------------------------------------------------
def _worker(index: int, cwd: str, storage: str | None, trials: int, batch: int | None, barrier: Any, errors: Any, src: str | None = None, sql: Any = None) -> None:
    """One ``mounttune study work`` process: import everything, wait for the others, work
    (``src``: import mounttune from that source tree instead, for a before/after comparison);
    on a database, the number of SQL statements it sent goes into the queue ``sql``."""
    import io

    import sqlalchemy
    from sqlalchemy import event

    statements = [0]

    def count(*_: Any) -> None:
        statements[0] += 1

    event.listen(sqlalchemy.engine.Engine, "before_cursor_execute", count)

    if src is not None:
        sys.path.insert(0, src)

    import mounttune.cli
    import mounttune.commands.study  # noqa: F401  (imported before the clock starts)

    os.chdir(cwd)
    argv = ["study", "work", str(STUDY), "--total-trials", str(trials), "--worker", str(index)]
    if storage:
        argv += ["--storage", storage]
    if batch is not None:
        argv += ["--batch", str(batch)]
    barrier.wait()
    cpu0 = time.process_time()  # this process's CPU, every thread (the heartbeat's too)
    with contextlib.redirect_stdout(io.StringIO()):
        try:
            rc = mounttune.cli.main(argv)
        except SystemExit as exc:
            rc = exc.code
    cpu = time.process_time() - cpu0
    if rc:
        errors.put(f"worker {index}: exit status {rc}")
    if sql is not None:
        sql.put((statements[0], cpu))


def _cli(argv: list[str], cwd: str) -> None:
    import io

    import mounttune.cli

    old = os.getcwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            rc = mounttune.cli.main(argv)
    finally:
        os.chdir(old)
    if rc:
        raise RuntimeError(f"mounttune {' '.join(argv)}: exit status {rc}")


def _complete(cwd: str, storage: str | None) -> dict[str, int]:
    from optuna.trial import TrialState

    from mounttune.design.study import load_study
    from mounttune.optimizers.optuna import open_study

    study = load_study(STUDY)
    results = None if storage else Path(cwd) / "results" / study.name
    s = open_study(study.name, len(study.objectives), storage, results, create=False).study
    ts = s.get_trials(deepcopy=False)
    return {"complete": sum(t.state == TrialState.COMPLETE for t in ts), "all": len(ts)}


def run_case(store: str, workers: int, trials: int, pg: PgCluster | None, batch: int | None = None, src: str | None = None) -> dict[str, Any]:
    """A fresh study on ``store``, ``workers`` processes working to ``trials``: wall and rate."""
    ctx = mp.get_context("spawn")
    with tempfile.TemporaryDirectory(prefix="mt-bench-") as cwd:
        storage = pg.new_database() if store == "postgresql" and pg is not None else None
        argv = ["study", "create", str(STUDY)] + (["--storage", storage] if storage else [])
        _cli(argv, cwd)
        barrier, errors, sql = ctx.Barrier(workers + 1), ctx.Queue(), ctx.Queue()
        procs = [ctx.Process(target=_worker, args=(i, cwd, storage, trials, batch, barrier, errors, src, sql)) for i in range(workers)]
        load = os.getloadavg()[0]
        try:
            for p in procs:
                p.start()
            barrier.wait(timeout=120)
            cpu0, pg0, t = _machine_busy(), _pg_cpu(pg), time.perf_counter()
            for p in procs:
                p.join(timeout=600)
            wall = time.perf_counter() - t
            cpu1, pg1 = _machine_busy(), _pg_cpu(pg)
        finally:
            for p in procs:
                if p.is_alive():
                    p.kill()
                    p.join()
        failures = []
        while not errors.empty():
            failures.append(errors.get())
        if failures or any(p.exitcode for p in procs):
            raise RuntimeError(f"{store} × {workers}: {failures or [p.exitcode for p in procs]}")
        n = _complete(cwd, storage)
        statements, worker_cpu = 0, 0.0
        while not sql.empty():
            n_sql, cpu = sql.get()
            statements, worker_cpu = statements + n_sql, worker_cpu + cpu
    busy = (cpu1[0] - cpu0[0]) / max(cpu1[1] - cpu0[1], 1) * (os.cpu_count() or 1)
    return {
        "wall_s": wall,
        "complete": n["complete"],
        "trials_stored": n["all"],
        "trials_per_s": n["complete"] / wall,
        "machine_busy_cores": busy,  # every process of the machine, others' too
        "server_cpu_s": pg1 - pg0 if pg is not None and storage else None,
        "worker_cpu_s": worker_cpu,  # the workers' own CPU (process time), summed
        "sql_statements_per_trial": statements / n["all"] if storage else None,  # all workers' statements / stored trials
        "loadavg_1min_at_start": load,
    }


def _machine_busy() -> tuple[int, int]:
    """(busy, total) jiffies of the whole machine, from /proc/stat."""
    with open("/proc/stat") as f:
        v = [int(x) for x in f.readline().split()[1:]]
    idle = v[3] + (v[4] if len(v) > 4 else 0)
    return sum(v) - idle, sum(v)


def _pg_cpu(pg: PgCluster | None) -> float:
    """CPU seconds of the cluster's server: the postmaster and its (live and exited) backends."""
    if pg is None or not pg._started:
        return 0.0
    try:
        pid = int((pg.data / "postmaster.pid").read_text().split()[0])
        tick = os.sysconf("SC_CLK_TCK")
        total = 0.0
        children = [pid]
        with contextlib.suppress(OSError):
            children += [int(x) for x in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
        for i, p in enumerate(children):
            with contextlib.suppress(OSError, ValueError):
                f = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()
                total += (int(f[11]) + int(f[12]) + (int(f[13]) + int(f[14]) if i == 0 else 0)) / tick
        return total
    except (OSError, ValueError):
        return 0.0


def run_memory(trials: int, batch: int | None = None) -> dict[str, Any]:
    """The same ``run`` code path on optuna's ``InMemoryStorage``, one process."""
    from mounttune.design.problem import QuarterCarProblem
    from mounttune.design.study import load_study
    from mounttune.optimizers import optimize

    study = load_study(STUDY)
    settings = study.optimizer_settings("optuna").replace({}, trials=trials, **({} if batch is None else {"batch": batch}))
    t = time.perf_counter()
    front = optimize(QuarterCarProblem(study), "optuna", settings, study.seed, exact_name=study.name)
    wall = time.perf_counter() - t
    return {"wall_s": wall, "complete": front.provenance.evaluations, "trials_per_s": front.provenance.evaluations / wall}


def _summary(values: list[float]) -> dict[str, Any]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "runs": values}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--trials", type=int, default=400, help="total complete trials per case (default 400: 4 workers ask 2 batches each; the run takes ~3-5 min here)")
    ap.add_argument("--repeat", type=int, default=2, help="repetitions of every case (interleaved)")
    ap.add_argument("--stores", default=",".join(STORES), help="comma-separated: postgresql,journal")
    ap.add_argument("--batch", type=int, help="override the study's batch (every case)")
    ap.add_argument("--baseline-src", help="also run the PostgreSQL cases with the workers importing mounttune from this src tree (before/after)")
    args = ap.parse_args()
    import optuna

    from mounttune.design.study import load_study

    stores = [s for s in args.stores.split(",") if s]
    settings = load_study(STUDY).optimizer_settings("optuna")
    out: dict[str, Any] = {
        "cpus": os.cpu_count(),
        "loadavg_start": list(os.getloadavg()),
        "python": platform.python_version(),
        "optuna": optuna.__version__,
        "study": "studies/default.toml",
        "sampler": settings.sampler,
        "batch": settings.batch if settings.batch is not None else settings.population,
        "trials_per_case": args.trials,
        "repeat": args.repeat,
    }
    t_all = time.perf_counter()
    walls: dict[str, list[float]] = {}
    rates: dict[str, list[float]] = {}
    extra: dict[str, list[int]] = {}
    busy: dict[str, list[float]] = {}
    server: dict[str, list[float]] = {}
    statements: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    loads: dict[str, list[float]] = {}
    pg = PgCluster() if "postgresql" in stores else None
    try:
        if pg is not None:
            pg.start()
            out["postgresql"] = pg.version
        for _ in range(args.repeat):
            r = run_memory(args.trials, args.batch)
            walls.setdefault("memory/1", []).append(r["wall_s"])
            rates.setdefault("memory/1", []).append(r["trials_per_s"])
            for store in stores:
                variants = [(store, None)] + ([(f"{store}-baseline", args.baseline_src)] if args.baseline_src and store == "postgresql" else [])
                for w in WORKERS:
                    for label, src in variants:
                        r = run_case(store, w, args.trials, pg, args.batch, src)
                        key = f"{label}/{w}"
                        walls.setdefault(key, []).append(r["wall_s"])
                        rates.setdefault(key, []).append(r["trials_per_s"])
                        extra.setdefault(key, []).append(r["complete"] - args.trials)
                        busy.setdefault(key, []).append(r["machine_busy_cores"])
                        loads.setdefault(key, []).append(r["loadavg_1min_at_start"])
                        # CPU per trial, the workers' and the server's: what bounds the rate once the
                        # cores are full, unlike the rate independent of other load on the machine
                        cpu.setdefault(key, []).append(1000 * (r["worker_cpu_s"] + (r["server_cpu_s"] or 0.0)) / r["complete"])
                        if r["server_cpu_s"] is not None:
                            server.setdefault(key, []).append(1000 * r["server_cpu_s"] / r["complete"])
                            statements.setdefault(key, []).append(r["sql_statements_per_trial"])
    finally:
        if pg is not None:
            pg.remove()
    out["loadavg_end"] = list(os.getloadavg())
    out["bench_wall_s"] = time.perf_counter() - t_all
    out["trials_per_s"] = {k: _summary(v) for k, v in rates.items()}
    out["machine_busy_cores"] = busy  # per case and repetition: every process of the machine, others' too
    out["postgresql_server_cpu_ms_per_trial"] = server
    out["cpu_ms_per_trial"] = cpu  # workers' process time + the server's (PostgreSQL), per complete trial
    # round trips: every worker's SQL statements (SQLAlchemy's before_cursor_execute) / stored trials;
    # unlike the rates, independent of the machine's load
    out["postgresql_sql_statements_per_trial"] = statements
    out["loadavg_1min_at_case_start"] = loads
    out["overshoot_trials"] = extra  # complete trials beyond the total (others' last batches)
    mem = statistics.median(walls["memory/1"]) / args.trials
    out["memory_ms_per_trial"] = 1000 * mem
    labels = sorted({k.split("/")[0] for k in rates} - {"memory"})
    out["ms_per_trial_1_worker"] = {s: _summary([1000 * w / args.trials for w in walls[f"{s}/1"]]) for s in labels}
    out["overhead_ms_per_trial_vs_memory"] = {s: _summary([1000 * (w / args.trials - mem) for w in walls[f"{s}/1"]]) for s in labels}
    out["ratio_4_over_1"] = {s: statistics.median(rates[f"{s}/4"]) / statistics.median(rates[f"{s}/1"]) for s in labels}
    out["ratio_2_over_1"] = {s: statistics.median(rates[f"{s}/2"]) / statistics.median(rates[f"{s}/1"]) for s in labels}
    # spread of the ratio: pairs of one repetition (the cases of one repetition ran back to back)
    out["ratio_4_over_1_per_repeat"] = {s: [a / b for a, b in zip(rates[f"{s}/4"], rates[f"{s}/1"])] for s in labels}
    if args.baseline_src and "postgresql" in stores:
        out["speedup_vs_baseline_src"] = {w: statistics.median(rates[f"postgresql/{w}"]) / statistics.median(rates[f"postgresql-baseline/{w}"]) for w in WORKERS}
    if "postgresql" in stores:
        out["targets_met"] = {
            "postgresql_4_workers>=1.5x_1_worker": bool(out["ratio_4_over_1"]["postgresql"] >= 1.5),  # the target
            "postgresql_2_workers>=1.5x_1_worker": bool(out["ratio_2_over_1"]["postgresql"] >= 1.5),
        }
    emit(out, args.json)


if __name__ == "__main__":
    main()
