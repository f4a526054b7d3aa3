"""``mounttune study create|work|status|export STUDY.toml [--storage URL]``: one optuna study, many workers.

* ``create`` creates the optuna study named after the study file's ``name`` and stores, as study
  attributes, the study file's text and sha256, mounttune's version, the objectives with their units
  and the problem definition (car, road, objectives, constraints, variables); it sets optuna's metric
  names, so that optuna-dashboard shows ``contact_force``/``body_accel``. Creating it again with the
  same definition is a no-op.
* ``work --total-trials N [--batch B]`` runs until the study holds N complete trials — any number of
  processes on any number of machines (see :mod:`mounttune.optimizers.optuna` for how they share it);
  a progress bar on a terminal.
* ``status [--json]`` prints ``{"complete", "running", "failed", "pruned", "waiting", "workers_seen", "total_rule", "best"}`` (``total_rule``: how closely ``work --total-trials`` holds its total).
* ``export [--out DIR]`` writes the front (``front.json``, ``decision.json``, ``front.csv``, as ``mounttune pareto``; the report's
  limit front is computed first; if it fails the report says so and one warning line is printed) and
  every trial (``trials.csv``, ``trials.json``).

The default storage is the journal file ``results/<study>/optuna.journal``; ``--storage`` takes a
SQLAlchemy URL (``postgresql+psycopg2://user@host:port/db``) for many machines. A stored study refuses
a study file whose problem definition differs from the one it was created with, naming what differs.
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import io
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..design.catalogue import study_argument
from ..design.study import SEED_LIMIT, Study, check_seed, load_study
from ..design.robust import review_robust_study
from ..design.vehicle_problem import problem_for
from ..errors import InputError
from ..optimizers import optimize
from ..optimizers.constraints import constraint_scale
from ..optimizers.optuna import (
    WORKER_ATTR,
    Interrupted,
    OptunaSettings,
    StoredStudy,
    iter_trials,
    open_study,
    stored_front,
)
from ..report.files import check_output_dir
from ..report.pareto import RESULT_FILES, write_results
from ..review.front_review import build_report
from ..review.results import INPUT_FILES, input_writers, provenance_fields, study_copy
from ..report.tables import format_table, jsonable, print_json
from ..units import unit_of

__all__ = ["ACTIONS", "add_arguments", "definition", "run"]

ACTIONS = ("create", "work", "status", "export")
ATTR = "mounttune."  # prefix of mounttune's study attributes
TOTAL_RULE = (
    "with several workers the study ends with exactly N complete trials on the journal, "
    "at most N + workers - 1 on a database (workers that check at the same moment add one each)"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", required=True, metavar="{" + ",".join(ACTIONS) + "}")
    helps = {
        "create": "create the optuna study of a study file and store its definition",
        "work": "work on the study until it holds --total-trials complete trials",
        "status": "trial counts, workers seen and the best designs",
        "export": "write the front and every trial as CSV and JSON",
    }
    for action in ACTIONS:
        p = sub.add_parser(action, help=helps[action], description=helps[action])
        p.add_argument("study", help="study file (TOML) or a ready study's name (a file that exists wins)")
        p.add_argument("--storage", help="optuna storage URL (default: the journal file results/<study>/optuna.journal)")
        if action == "work":
            p.add_argument(
                "--total-trials",
                type=int,
                metavar="N",
                help=f"complete trials the study must hold (default: the study's optuna trials); {TOTAL_RULE}",
            )
            p.add_argument("--batch", type=int, help="trials asked and evaluated together (default: the study's)")
            p.add_argument("--seed", type=int, help="override the study's seed")
            p.add_argument("--worker", type=int, default=None, help="this worker's index (≥ 0): its sampler seed is seed + trials stored + 7919·index, modulo 2**32")
        if action in ("status", "create"):
            p.add_argument("--json", action="store_true", help="print JSON")
        if action == "export":
            p.add_argument("--out", help="output folder (default results/<study>/export)")


def definition(study: Study) -> dict[str, Any]:
    """The problem definition a stored study is checked against (JSON-able, SI units)."""
    car = {"motor": study.car.motor, **study.fixed_params}
    if study.vehicle is not None:  # a quarter-car definition keeps its keys as stored before
        car |= {"model": "vehicle", "tracks": study.tracks}
    return {
        "car": car,
        "road": study.road_dict(),
        "objectives": list(study.objectives),
        "constraints": {c.name: c.as_dict() for c in study.constraints},
        "variables": {v.name: v.as_dict() for v in study.variables},
        # the mount's layout and coefficients (None: the car's own spring and damper), and every file
        # the study reads besides itself with the sha256 of its contents: another mount, vehicle or
        # road profile is another problem even where every number above is the same
        "mount": None if getattr(study.car, "mount", None) is None else study.car.mount.table(),
        "files": {f.field: {"path": f.path, "sha256": f.sha256} for f in study.inputs},
    }


def _differences(stored: dict[str, Any], new: dict[str, Any]) -> list[str]:
    out = []
    for key in ("objectives", "constraints", "variables", "car", "road", "mount", "files"):
        if key in ("mount", "files") and key not in stored:
            continue  # a study created before mounttune stored them
        a, b = stored.get(key), json.loads(json.dumps(new[key]))
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            changed = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
            out.append(f"{key} ({', '.join(changed)})")
        else:
            out.append(f"{key} ({a} vs {b})")
    return out


def _open(args: argparse.Namespace, study: Study, create: bool) -> StoredStudy:
    field = "--storage" if args.storage else "optuna journal"
    results = None if args.storage else Path("results") / study.name
    return open_study(study.name, len(study.objectives), args.storage, results, field, create=create)


def _check(stored: StoredStudy, study: Study, path: Path) -> None:
    attrs = stored.study.user_attrs
    if ATTR + "definition" not in attrs:
        raise InputError("study", str(path), f"be created in its storage first with `mounttune study create {path}` (the study {study.name!r} there was not)")
    stored_files = attrs[ATTR + "definition"].get("files", {})
    for f in study.inputs:  # the one case that mixes two problems' trials while every number reads the same
        was = stored_files.get(f.field)
        if was is not None and was.get("path") == f.path and was.get("sha256") != f.sha256:
            raise InputError(
                f.field,
                f.path,
                f"have the contents the stored study {study.name!r} was created with (sha256 {str(was.get('sha256'))[:12]}, "
                f"now {f.sha256[:12]}): its trials are of the other file's problem; give the study another name for this one",
            )
    diff = _differences(attrs[ATTR + "definition"], definition(study))
    if diff:
        raise InputError(
            "study",
            str(path),
            f"define the same problem as the stored study {study.name!r} (created from a file with sha256 "
            f"{attrs.get(ATTR + 'sha256', '?')[:12]}); these differ: {'; '.join(diff)}",
        )


def run(args: argparse.Namespace) -> int:
    path = study_argument(args.study)
    study = load_study(path)
    try:
        return int(_ACTIONS[args.action](args, study, path))
    except Interrupted as exc:
        print(f"mounttune: interrupted by {exc.args[0]}; the study keeps every completed trial", file=sys.stderr)
        return 128 + exc.signum


def _create(args: argparse.Namespace, study: Study, path: Path) -> int:
    import warnings
    from importlib.metadata import PackageNotFoundError, version

    import optuna

    try:
        __version__ = version("mounttune")
    except PackageNotFoundError:  # a source tree that was never installed
        __version__ = "0+unknown"
    stored = _open(args, study, create=True)
    s = stored.study
    text = path.read_text(encoding="utf-8")
    if ATTR + "definition" in s.user_attrs:
        _check(stored, study, path)
        message = f"study {study.name!r} already exists in {stored.where} with this definition; nothing changed"
    else:
        s.set_user_attr(ATTR + "study_file", text)
        s.set_user_attr(ATTR + "sha256", hashlib.sha256(text.encode()).hexdigest())
        s.set_user_attr(ATTR + "version", __version__)
        s.set_user_attr(ATTR + "objectives", [{"name": o, "unit": unit_of(o)} for o in study.objectives])
        s.set_user_attr(ATTR + "definition", json.loads(json.dumps(definition(study))))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
            s.set_metric_names(list(study.objectives))
        message = f"created study {study.name!r} in {stored.where}"
    if getattr(args, "json", False):
        print_json({"study": study.name, "storage": stored.where, "message": message})
    else:
        print(message)
    return 0


def _progress() -> tuple[Callable[[int, int], None] | None, Callable[[], None]]:
    if not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(desc="study work", unit="trial", file=sys.stderr, leave=False)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    return update, bar.close


def _work(args: argparse.Namespace, study: Study, path: Path) -> int:
    # checked before the storage is opened; the sampler's seed moves on modulo 2**32 (optuna worker)
    if args.seed is not None:
        check_seed("--seed", args.seed)
    if args.worker is not None and not 0 <= args.worker < SEED_LIMIT:
        raise InputError("--worker", args.worker, "be an integer with 0 <= worker < 2**32")
    _check(_open(args, study, create=False), study, path)
    base = study.optimizer_settings("optuna")
    assert isinstance(base, OptunaSettings)
    changes: dict[str, Any] = {"storage": args.storage}
    names = {"trials": "--total-trials", "batch": "--batch", "storage": "--storage"}
    if args.total_trials is not None:
        changes["trials"] = args.total_trials
    if args.batch is not None:
        changes["batch"] = args.batch
    settings = base.replace(names, **changes)
    seed = study.seed if args.seed is None else args.seed
    progress, close = _progress()
    field = "--storage" if args.storage else "optuna journal"
    try:
        front = optimize(
            problem_for(study),
            "optuna",
            settings,
            seed,
            progress,
            results_dir=Path("results") / study.name,
            exact_name=study.name,
            create=False,
            storage_field=field,
            worker=args.worker or 0,
            record_worker=True,
        )
    finally:
        close()
    print(f"study {study.name!r}: {front.provenance.evaluations} complete trials ({front.provenance.notes}); front of {len(front)} designs")
    return 0


def _counts(stored: StoredStudy) -> dict[str, int]:
    from optuna.trial import TrialState

    trials = stored.study.get_trials(deepcopy=False)
    n = {s: sum(t.state == s for t in trials) for s in TrialState}
    return {
        "complete": n[TrialState.COMPLETE],
        "running": n[TrialState.RUNNING],
        "failed": n[TrialState.FAIL],
        "pruned": n[TrialState.PRUNED],
        "waiting": n[TrialState.WAITING],
    }


def _status(args: argparse.Namespace, study: Study, path: Path) -> int:
    stored = _open(args, study, create=False)
    _check(stored, study, path)
    problem = problem_for(study)
    front = stored_front(problem, stored.study, {"study_name": study.name, "storage": stored.where})
    out: dict[str, Any] = {"study": study.name, "storage": stored.where, **_counts(stored)}
    out["workers_seen"] = sum(k.startswith(WORKER_ATTR) for k in stored.study.user_attrs)
    out["total_rule"] = f"study work --total-trials N: {TOTAL_RULE}"
    best: dict[str, Any] = {}
    for j, o in enumerate(study.objectives):
        if front.empty:
            best[o] = None
            continue
        i = int(np.argmin(front.F[:, j]))
        best[o] = {"value": float(front.F[i, j]), "unit": unit_of(o), **{v: float(front.X[i, k]) for k, v in enumerate(front.variables)}}
    out["best"] = {"front_size": len(front), **best}
    if args.json:
        print_json(out)
        return 0
    rows = [[k, out[k]] for k in ("complete", "running", "failed", "pruned", "waiting", "workers_seen")]
    print(f"study {study.name!r} in {stored.where}")
    print(format_table(["trials", "count"], rows))
    print(out["total_rule"])
    if not front.empty:
        brow = [[f"best {o}", b["value"], b["unit"], *(b[v] for v in front.variables)] for o, b in best.items() if b]
        print(f"\nfront: {len(front)} designs")
        print(format_table(["design", "value", "unit", *front.variables], brow))
    return 0


def _export(args: argparse.Namespace, study: Study, path: Path) -> int:
    """The stored study's front and trials, and its HTML report, as one result set (like ``pareto``)."""
    from ..report.decision_text import decision_lines, limits_of
    from ..report.html import write_report
    from ..review.limit import limit_fronts
    from ..review.transients import decide_with_transients

    stored = _open(args, study, create=False)
    _check(stored, study, path)
    names = RESULT_FILES + INPUT_FILES + ("trials.json", "trials.csv", "report.html")
    out = check_output_dir(args.out if args.out else Path("results") / study.name / "export", "--out", names)
    copy = study_copy(path)  # before any work: a problem is one line, nothing written
    problem = problem_for(study)
    front = stored_front(problem, stored.study, {"study_name": study.name, "storage": stored.where})
    base = problem.evaluate_baselines()
    robust = review_robust_study(study, problem, front, "optuna", None, study.seed) if study.robust is not None else None
    report = build_report(study, front, {k: (v.F[0], v.C[0]) for k, v in base.items()}, robust)
    report["trials"] = _counts(stored)
    report.update(provenance_fields(copy))
    decision = decide_with_transients(study, problem, front, report)
    records = _trial_records(stored, study)
    trials_json = json.dumps(jsonable(records), indent=2)
    trials_csv = _trials_csv(records, study)
    extra = input_writers(out, copy, front)
    extra[out / "trials.json"] = lambda tmp: tmp.write_text(trials_json, encoding="utf-8")
    extra[out / "trials.csv"] = lambda tmp: tmp.write_text(trials_csv, encoding="utf-8")
    limit, _ = limit_fronts(study, front)  # before anything is written
    # an older report.html goes with the new set, so a report that still fails leaves none of an older front
    written = write_results(out, report, front, None, "--out", extra=extra, stale=("report.html",), decision=decision)
    html = write_report(out, active_limit=limit)
    print("\n".join(decision_lines(decision, limits_of(report))))
    print(f"wrote {', '.join(str(p) for p in written)} ({len(records)} trials, front of {len(front)})")
    print(f"report: {html}")
    return 0


def _trial_records(stored: StoredStudy, study: Study) -> list[dict[str, Any]]:
    limits = np.array([c.limit for c in study.constraints], dtype=float)
    scale = constraint_scale(limits)
    out = []
    for t in iter_trials(stored.study):
        cons = t.constraints
        rec: dict[str, Any] = {"number": t.number, "state": t.state.name}
        rec.update({v.name: t.params.get(v.name) for v in study.variables})
        rec.update({o: (t.values[j] if t.values else None) for j, o in enumerate(study.objectives)})
        for j, c in enumerate(study.constraints):
            g = cons.get(c.name)
            rec[c.name] = None if g is None else float(g * scale[j] + limits[j])
        rec["fail_reason"] = t.user_attrs.get("fail_reason")
        rec["retry_of"] = t.system_attrs.get("failed_trial")
        rec["datetime_start"] = t.datetime_start.isoformat() if t.datetime_start else None
        rec["datetime_complete"] = t.datetime_complete.isoformat() if t.datetime_complete else None
        out.append(rec)
    return out


def _trials_csv(records: list[dict[str, Any]], study: Study) -> str:
    cols = ["number", "state", *study.variable_names, *study.objectives, *(c.name for c in study.constraints), "fail_reason", "retry_of", "datetime_start", "datetime_complete"]
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(cols)
    for r in records:
        w.writerow(["" if r[c] is None else (repr(r[c]) if isinstance(r[c], float) else r[c]) for c in cols])
    return buf.getvalue()


_ACTIONS: dict[str, Callable[[argparse.Namespace, Study, Path], int]] = {"create": _create, "work": _work, "status": _status, "export": _export}
