"""``mounttune pareto [STUDY.toml] [--optimizer ...] [--out DIR] [--json]``: tune the mount, show the trade-off.

Writes ``front.csv``, ``front.json`` and ``pareto.png`` to ``results/<study>/`` (or ``--out``), prints a
summary table with the baselines and the improvement over each, or with ``--json`` the report
described in ``docs/optimisation.md``. A study whose constraints nothing satisfies exits 2 after
printing its least-infeasible candidates.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
import time
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..cli import format_table, jsonable, print_json
from ..errors import InputError, MounttuneError
from ..files import atomic_write_text
from ..objectives import QuarterCarProblem
from ..optimize import optimize
from ..optimize.front import Front, violation
from ..pareto import compare_baseline, default_reference_point, hypervolume, knee_point
from ..study import OPTIMIZERS, Study, load_study

HELP = "optimise the motor mount of a study and write its Pareto front (default: studies/default.toml)"


class InfeasibleStudy(MounttuneError):
    """No evaluated design satisfies the study's constraints."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", nargs="?", help="study file (TOML); default studies/default.toml")
    parser.add_argument("--optimizer", help="grid, ipopt, optuna or scipy (default: the study's)")
    parser.add_argument("--out", help="results folder (default results/<study name>)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--storage", help="optuna storage URL (default: a journal file in the results folder)")
    parser.add_argument("--seed", type=int, help="override the study's seed")
    parser.add_argument("--trials", type=int, help="optuna: total number of trials")
    parser.add_argument("--points", type=int, help="grid: points per variable; ipopt: points on the front")
    parser.add_argument("--no-plot", action="store_true", help="do not write pareto.png")


def default_study_path() -> Path:
    """``studies/default.toml`` in the working directory if present, else the packaged copy."""
    local = Path("studies") / "default.toml"
    if local.is_file():
        return local
    return Path(str(resources.files("mounttune") / "data" / "default.toml"))


def _progress(total_hint: int, label: str) -> tuple[Callable[[int, int], None] | None, Callable[[], None]]:
    """A tqdm progress callback when stderr is a terminal or the run is long (> 2e6 evaluations)."""
    if not (sys.stderr.isatty() or total_hint > 2_000_000):
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total_hint, desc=label, unit="eval", file=sys.stderr, leave=False)

    def update(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


def run(args: argparse.Namespace) -> int:
    path = Path(args.study) if args.study else default_study_path()
    study = load_study(path)
    method = args.optimizer or study.optimizer
    if method not in OPTIMIZERS:
        raise InputError("--optimizer", method, "be one of " + ", ".join(OPTIMIZERS))
    settings = study.optimizer_settings(method)
    if args.points is not None:
        if method not in ("grid", "ipopt") or args.points < 2:
            raise InputError("--points", args.points, "be an integer >= 2, for grid or ipopt")
        settings["points"] = args.points
    if args.trials is not None:
        if method != "optuna" or args.trials < 1:
            raise InputError("--trials", args.trials, "be an integer >= 1, for optuna")
        settings["trials"] = args.trials
    if args.storage is not None and method != "optuna":
        raise InputError("--storage", args.storage, "be used with --optimizer optuna")
    seed = study.seed if args.seed is None else args.seed
    out = Path(args.out) if args.out else Path("results") / study.name
    out.mkdir(parents=True, exist_ok=True)

    problem = QuarterCarProblem(study)
    hint = int(settings.get("points", 0)) ** len(study.variables) if method == "grid" else int(settings.get("trials", 0))
    progress, close = _progress(hint, f"pareto {method}")
    kwargs: dict[str, Any] = {}
    if method == "optuna":
        kwargs = {"storage": args.storage or settings.get("storage"), "results_dir": out, "study_name": study.name}
    t0 = time.perf_counter()
    try:
        front = optimize(problem, method, settings, seed, progress, **kwargs)
    finally:
        close()
    wall = time.perf_counter() - t0
    base = problem.evaluate_baselines()
    report = build_report(study, front, {k: (v.F[0], v.C[0]) for k, v in base.items()})
    report["wall_time_s"] = wall
    atomic_write_text(out / "front.json", json.dumps(jsonable(report), indent=2, allow_nan=False))
    write_csv(out / "front.csv", front)
    if not args.no_plot and not front.empty:
        from ..plots_pareto import save_front_figure

        save_front_figure(
            str(out / "pareto.png"),
            front,
            {k: v.F[0] for k, v in base.items()},
            title=f"{study.name}: ISO {study.road[0].road_class} at {study.road[0].speed:g} m/s ({method})",
            knee=report["knee"]["index"] if report.get("knee") else None,
        )
    if args.json:
        print_json(report)
    else:
        print(summary(study, front, report, out))
    if front.empty:
        raise InfeasibleStudy(
            f"no design satisfies the constraints of study {study.name!r} "
            f"({len(front.candidates)} candidates evaluated); the least-infeasible are listed in {out / 'front.json'}"
        )
    return 0


def build_report(study: Study, front: Front, baselines: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, Any]:
    """The JSON report of a run (see ``docs/optimisation.md`` for the fields)."""
    objectives = list(front.objectives)
    report: dict[str, Any] = {
        "study": study.name,
        "description": study.description,
        "objectives": objectives,
        "feasible": not front.empty,
        "front": front.records(),
    }
    knee = knee_point(front.F) if not front.empty else -1
    if not front.empty:
        if isinstance(study.reference_point, str):  # a baseline: the region of designs that beat it
            ref = np.asarray(baselines[study.reference_point][0], dtype=float)
        elif study.reference_point:
            ref = np.asarray(study.reference_point, dtype=float)
        else:
            ref = default_reference_point(front.F)
        report["reference_point"] = ref.tolist()
        report["hypervolume"] = hypervolume(front.F, ref)
        report["knee"] = {"index": knee, **front.records()[knee]}
    else:
        report["reference_point"] = None
        report["hypervolume"] = 0.0
        report["knee"] = None
    rows = []
    for name, (F, C) in baselines.items():
        entry: dict[str, Any] = {o: float(F[j]) for j, o in enumerate(objectives)}
        entry["constraints"] = {c: float(C[j]) for j, c in enumerate(front.constraints)}
        if not front.empty:
            cmp = compare_baseline(front.F, F, knee)
            entry["dominated_by"] = int(cmp.dominating.size)
            entry["dominating_designs"] = cmp.dominating.tolist()
            entry["improvement_pct"] = {o: float(cmp.improvement_pct[j]) for j, o in enumerate(objectives)}
            entry["knee_improvement_pct"] = {o: float(cmp.knee_improvement_pct[j]) for j, o in enumerate(objectives)}
        rows.append((name, entry))
    report["baselines"] = dict(rows)
    report["params"] = study.fixed_params
    report["motor"] = study.car.motor
    report["car"] = study.car_label
    report["road"] = study.road_dict()
    report["variables"] = {v.name: v.as_dict() for v in study.variables}
    report["constraints"] = {c.name: c.as_dict() for c in study.constraints}
    cand = front.candidates
    feas = front.feasible_candidates
    report["candidates"] = {"evaluated": len(cand), "feasible": int(feas.sum()), "infeasible": int((~feas).sum())}
    if front.empty:
        idx = front.least_infeasible(5)
        v = violation(cand.C[idx], front.limits)
        report["least_infeasible"] = [
            {
                **{n: float(cand.X[i, j]) for j, n in enumerate(front.variables)},
                **{o: float(cand.F[i, j]) for j, o in enumerate(objectives)},
                "constraints": {c: float(cand.C[i, j]) for j, c in enumerate(front.constraints)},
                "violation": float(vi),
            }
            for i, vi in zip(idx, v)
        ]
    report["provenance"] = front.provenance.as_dict()
    return report


def write_csv(path: Path, front: Front) -> None:
    """One row per front design: variables, objectives, constraint values (SI units), status."""
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(list(front.variables) + list(front.objectives) + list(front.constraints) + ["status"])
    for i in range(len(front)):
        w.writerow([repr(float(x)) for x in front.X[i]] + [repr(float(x)) for x in front.F[i]] + [repr(float(x)) for x in front.C[i]] + [front.status[i]])
    atomic_write_text(path, buf.getvalue())


def summary(study: Study, front: Front, report: dict[str, Any], out: Path) -> str:
    """The human-readable summary: front extremes and knee, baselines, improvement, files."""
    objectives = list(front.objectives)
    prov = front.provenance
    lines = [
        f"study {study.name}: {study.car.motor} motor, {study.car_label}; road "
        + ", ".join(f"ISO {p.road_class} at {p.speed:g} m/s" + (f" (w={p.weight:g})" if len(study.road) > 1 else "") for p in study.road),
        f"optimizer {prov.optimizer}: {prov.evaluations} evaluations in {prov.wall_time:.2f} s; seed {prov.seed}",
        "",
    ]
    if front.empty:
        lines.append("NO FEASIBLE DESIGN. Least-infeasible candidates:")
        rows = [
            [*(r[v] for v in front.variables), *(r[o] for o in objectives), r["violation"]] for r in report["least_infeasible"]
        ]
        lines.append(format_table(list(front.variables) + objectives + ["violation"], rows))
        lines.append("")
        lines.append(f"constraints: " + "; ".join(f"{c.name}: {c.sigma:g}×{c.metric} ≤ {c.limit:g}" for c in study.constraints))
        return "\n".join(lines)
    knee = report["knee"]["index"]
    picks = sorted({0, knee, len(front) - 1})
    rows = []
    for i in picks:
        tag = {0: f"best {objectives[0]}", len(front) - 1: f"best {objectives[-1]}"}.get(i, "")
        tag = "knee" if i == knee else tag
        rows.append([tag, *front.X[i], *front.F[i]])
    ref = ", ".join(f"{v:.5g}" for v in report["reference_point"])
    where = f" (the {study.reference_point} baseline)" if isinstance(study.reference_point, str) else ""
    lines.append(
        f"front: {len(front)} designs, hypervolume {report['hypervolume']:.5g} (exact, product of the objectives' "
        f"units) against reference point ({ref}){where}; all objectives exact H2 RMS values"
    )
    lines.append(format_table(["design"] + list(front.variables) + objectives, rows))
    lines.append("")
    brow = []
    for name, b in report["baselines"].items():
        imp = b.get("improvement_pct", {})
        brow.append([name, *(b[o] for o in objectives), b.get("dominated_by", 0), *(imp.get(o, float("nan")) for o in objectives)])
    lines.append(format_table(["baseline"] + objectives + ["dominated by"] + [f"best gain {o} %" for o in objectives], brow))
    lines.append("")
    lines.append(f"wrote {out / 'front.csv'}, {out / 'front.json'}, {out / 'pareto.png'}")
    return "\n".join(lines)
