"""``mounttune pareto [STUDY.toml] [--optimizer ...] [--out DIR] [--json]``: tune the mount, show the trade-off.

Writes ``front.csv``, ``front.json``, the decision (``decision.json``: the recommended design, rounded,
re-evaluated and checked over its tolerance box, its gains and the warnings; :mod:`mounttune.review.decision`), ``pareto.svg`` (``pareto.png`` with ``--png``), a copy of the study (``study.toml``; with the
vehicle file it names as ``vehicle.toml``, see :mod:`mounttune.review.results`), every
evaluated candidate (``candidates.npz``) and the HTML report ``report.html`` to ``results/<study>/``
(or ``--out``; with ``--semi-active`` the report also shows the simulated semi-active front), prints the recommendation in one sentence and the warnings one line each, then a summary table with the baselines and the improvement over each, or with
``--json`` the report described in ``docs/optimisation.md``; the HTML report's path is printed last
(not with ``--json``, whose stdout stays one JSON document). A study whose constraints nothing satisfies exits 2 after
printing its least-infeasible candidates. The report's limit front (and with ``--semi-active`` its
semi-active front) is computed before anything is written: with ``--semi-active`` a study without a
feasible semi-active design, or whose limit solve fails, exits 2 and leaves the folder as it was;
without it a limit solve that fails is said in the report and in one warning line. Whenever results
are written an older ``report.html`` goes with them, so a report that then fails leaves none of an
older front.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..design.catalogue import ready_study, study_argument
from ..design.robust import review_robust_study
from ..design.study import check_seed, load_study
from ..design.vehicle_problem import problem_for
from ..errors import InputError, MounttuneError
from ..optimizers import optimize
from ..optimizers.contract import get_optimizer
from ..report.files import check_output_dir
from ..report.pareto import RESULT_FILES, summary, write_results
from ..review.front_review import build_report
from ..review.results import INPUT_FILES, input_writers, provenance_fields, study_copy
from ..report.tables import print_json
from ..review.transients import decide_with_transients

__all__ = ["add_arguments", "default_study_path", "InfeasibleStudy", "run"]


class InfeasibleStudy(MounttuneError):
    """No evaluated design satisfies the study's constraints."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", nargs="?",
                        help="study file (TOML) or a ready study's name (`mounttune studies`); a file that exists wins "
                             "over a name (NAME, then NAME.toml here); default studies/default.toml, else the ready default")
    parser.add_argument("--optimizer", help="grid, ipopt, optuna or scipy (default: the study's)")
    parser.add_argument("--out", help="results folder (default results/<study name>)")
    parser.add_argument("--json", action="store_true", help="print the report as JSON")
    parser.add_argument("--storage", help="optuna storage URL (default: a journal file in the results folder)")
    parser.add_argument("--seed", type=int, help="override the study's seed")
    parser.add_argument("--trials", type=int, help="optuna: total number of trials")
    parser.add_argument("--points", type=int, help="grid: points per variable; ipopt: points on the front")
    parser.add_argument("--no-plot", action="store_true", help="do not write the front figure (pareto.svg, or pareto.png with --png)")
    parser.add_argument("--png", action="store_true",
                        help="also write pareto.png (matplotlib raster with every candidate; adds about a second; the only "
                        "figure of a one-objective study)")
    parser.add_argument("--no-report", action="store_true", help="do not write report.html")
    parser.add_argument("--semi-active", action="store_true",
                        help="add the simulated semi-active front to report.html (two-objective quarter-car k3/c3 studies; a few seconds)")


def default_study_path() -> Path:
    """``studies/default.toml`` in the working directory if present, else the ready study ``default``."""
    local = Path("studies") / "default.toml"
    if local.is_file():
        return local
    return ready_study("default").path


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
    path = study_argument(args.study) if args.study else default_study_path()
    study = load_study(path)
    copy = study_copy(path)  # study.toml and a named vehicle file for the results folder: before any work
    semi_active = getattr(args, "semi_active", False)
    if semi_active:
        if args.no_report:
            raise InputError("--semi-active", "--no-report", "be used without --no-report (it adds to report.html)")
        from ..review.limit import check_semi_active

        check_semi_active(study)  # before any work: one line, nothing written
    method = args.optimizer or study.optimizer
    get_optimizer(method, "--optimizer")
    settings = study.optimizer_settings(method)
    # command-line overrides: each goes through the settings' own validation, named as typed
    flags = {"points": ("--points", ("grid", "ipopt")), "trials": ("--trials", ("optuna",)), "storage": ("--storage", ("optuna",))}
    names: dict[str, str] = {}
    for key, (flag, methods) in flags.items():
        value = getattr(args, key)
        if value is None:
            continue
        if method not in methods:
            raise InputError(flag, value, "be used with --optimizer " + " or ".join(methods))
        settings = settings.replace({key: flag}, **{key: value})
        names[key] = flag
    size_check = getattr(settings, "check_size", None)  # grid, ipopt, scipy: bound the work before it starts
    if size_check is not None:
        size_check(len(study.variables), names)
    seed = study.seed if args.seed is None else check_seed("--seed", args.seed)
    out_field = "--out" if args.out else "results folder"
    out = check_output_dir(args.out if args.out else Path("results") / study.name, out_field, RESULT_FILES + INPUT_FILES + ("report.html",))

    problem = problem_for(study)
    events_used = getattr(problem, "event_metrics_used", ())
    if method == "ipopt" and events_used:  # before any work: IPOPT needs derivatives, an event has none
        raise InputError("--optimizer" if args.optimizer else "optimizer.method", "ipopt",
                         "not be used with event metrics (" + ", ".join(events_used) + "): a transient event has no derivative; use grid, optuna or scipy")
    if method == "ipopt" and study.vehicle is not None and study.robust is not None:
        raise InputError("--optimizer" if args.optimizer else "optimizer.method", "ipopt",
                         "not be used with a robust vehicle study (its scenarios are not yet symbolic pieces); use optuna, grid or scipy")
    hint = getattr(settings, "points", 0) ** len(study.variables) if method == "grid" else getattr(settings, "trials", 0)
    progress, close = _progress(hint, f"pareto {method}")
    kwargs: dict[str, Any] = {}
    if method == "optuna":
        field = "--storage" if args.storage is not None else "optimizer.optuna.storage"
        kwargs = {"results_dir": out, "study_name": study.name, "storage_field": field}
    t0 = time.perf_counter()
    try:
        front = optimize(problem, method, settings, seed, progress, **kwargs)
    finally:
        close()
    wall = time.perf_counter() - t0
    robust = review_robust_study(study, problem, front, method, settings, seed) if study.robust is not None else None
    limit, semi = None, None
    if not args.no_report:
        from ..review.limit import limit_fronts

        # before anything is written: a study with no feasible semi-active design, or a limit solve
        # that fails, exits 2 with an older results folder untouched, its report still its own front's
        limit, semi = limit_fronts(study, front, semi_active)
    base = problem.evaluate_baselines()
    report = build_report(study, front, {k: (v.F[0], v.C[0]) for k, v in base.items()}, robust)
    report["wall_time_s"] = wall
    report.update(provenance_fields(copy))
    decision = decide_with_transients(study, problem, front, report)
    figures: dict[str, Callable[[Path], object]] = {}
    if not args.no_plot and not front.empty:
        knee = report["knee"]["index"] if report.get("knee") else None
        base_f = {k: v.F[0] for k, v in base.items()}
        if front.F.shape[1] >= 2:
            from ..report.figures_svg import front_svg_file

            svg_text = front_svg_file(front, base_f, report.get("reference_point"), knee)
            figures["pareto.svg"] = lambda tmp: tmp.write_text(svg_text, encoding="utf-8")
        if args.png:
            from ..report.plots_pareto import save_front_figure

            title = f"{study.name}: ISO {study.road[0].road_class} at {study.road[0].speed:g} m/s ({method})"

            def draw(tmp: Path) -> None:
                save_front_figure(str(tmp), front, base_f, title=title, knee=knee)

            figures["pareto.png"] = draw
    written = write_results(
        out, report, front, figures, out_field,
        extra=input_writers(out, copy, front), decision=decision,
        # never a report of an older front: removed with the new set, so a report that then fails leaves none
        stale=("report.html",),
    )
    if args.json:
        print_json(report)
    else:
        print(summary(study, front, report, out, written, decision))
    if not args.no_report:
        from ..report.html import write_report

        html = write_report(out, semi_active=semi_active, semi_front=semi, active_limit=limit)
        if not args.json:  # with --json stdout stays one JSON document; the report is RESULTS_DIR/report.html
            print(f"report: {html}")
    if front.empty:
        raise InfeasibleStudy(
            f"no design satisfies the constraints of study {study.name!r} "
            f"({len(front.candidates)} candidates evaluated); the least-infeasible are listed in {out / 'front.json'}"
        )
    return 0
