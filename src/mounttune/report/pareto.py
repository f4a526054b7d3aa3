"""The result set of a Pareto run: ``front.json`` (its content computed by
:func:`~mounttune.review.front_review.build_report`), the CSV of the front and the terminal summary."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..optimizers.front import Front
from ..design.study import Study
from ..review.front_review import LIFT_OFF_LIMIT
from .decision_text import decision_lines, limits_of
from .files import atomic_write_text, write_set
from ..review.results import DECISION_FILE, VEHICLE_FILE
from .tables import format_table, jsonable

__all__ = ["csv_text", "DECISION_FILE", "RESULT_FILES", "robust_lines", "summary", "write_csv", "write_results"]

RESULT_FILES: tuple[str, ...] = ("front.json", DECISION_FILE, "front.csv", "pareto.png")  # one run's result set


def csv_text(front: Front) -> str:
    """One row per front design: variables, objectives, constraint values (SI units), status."""
    buf = io.StringIO(newline="")
    w = csv.writer(buf)
    w.writerow(list(front.variables) + list(front.objectives) + list(front.constraints) + ["status"])
    for i in range(len(front)):
        w.writerow([repr(float(x)) for x in front.X[i]] + [repr(float(x)) for x in front.F[i]] + [repr(float(x)) for x in front.C[i]] + [front.status[i]])
    return buf.getvalue()


def write_csv(path: Path, front: Front) -> None:
    """Write :func:`csv_text` of ``front`` to ``path`` atomically."""
    atomic_write_text(path, csv_text(front))


def write_results(
    out: Path,
    report: dict[str, Any],
    front: Front,
    figure: Callable[[Path], object] | None,
    field: str = "--out",
    extra: dict[Path, Callable[[Path], object]] | None = None,
    stale: tuple[str, ...] = (),
    decision: dict[str, Any] | None = None,
) -> list[Path]:
    """Write the result set of a run to folder ``out`` all-or-nothing: ``front.json``, with
    ``decision`` (:meth:`~mounttune.review.decision.Decision.as_dict`) ``decision.json``, ``front.csv``
    and, when ``figure`` is given, ``pareto.png`` (``figure(path)`` writes it), plus the ``extra``
    writers (the study file and candidates the report reads).

    A ``pareto.png`` of an older run that this one does not replace (``--no-plot``, an infeasible
    study) is removed with the commit, so the folder never holds a figure of another front; so are
    an older ``decision.json`` when this set has none, the files named in ``stale`` (an older ``report.html`` when this run writes none) and an older
    ``vehicle.toml`` that this run's ``extra`` does not write.
    """
    text = json.dumps(jsonable(report), indent=2, allow_nan=False)
    table = csv_text(front)
    writers: dict[Path, Callable[[Path], object]] = {out / "front.json": lambda tmp: tmp.write_text(text, encoding="utf-8")}
    if decision is not None:
        decided = json.dumps(jsonable(decision), indent=2, allow_nan=False)
        writers[out / DECISION_FILE] = lambda tmp: tmp.write_text(decided, encoding="utf-8")
    writers[out / "front.csv"] = lambda tmp: tmp.write_text(table, encoding="utf-8")
    if figure is not None:
        writers[out / "pareto.png"] = figure
    writers.update(extra or {})
    # an older run's vehicle.toml goes with the commit unless this set writes one (write_set keeps targets)
    return write_set(writers, field, remove=[out / "pareto.png", out / DECISION_FILE, out / VEHICLE_FILE, *(out / name for name in stale)])


def validity_lines(report: dict[str, Any]) -> list[str]:
    """The summary's lines on the linear model: one per warning of a chosen design, or one "ok" line."""
    chosen = ([("knee", report["knee"])] if report.get("knee") else []) + list(report.get("baselines", {}).items())
    warned = [(name, w) for name, d in chosen for w in d.get("validity", [])]
    if not warned:
        return [f"linear model: ok for the knee and every baseline (Gaussian lift-off probability ≤ {LIFT_OFF_LIMIT:g}, "
                "3σ suspension travel and motor rattle within the default clearance and rattle space)"]
    return [f"WARNING ({name}): {w['message']}" for name, w in warned]


def robust_lines(report: dict[str, Any], objectives: list[str]) -> list[str]:
    """The summary's lines of a robust study: the scenarios, the dense check, the robust pick beside
    the nominal knee, the price of robustness; a front design that fails the check is flagged."""
    rb = report.get("robust")
    if not rb:
        return []
    lines = ["", f"robust ({rb['mode']} over {rb['scenarios_description']}); dense check {rb['check_points']} points per toleranced axis in every case: "
             f"{rb.get('holding_designs', 0)} of {len(report['front'])} front designs hold every constraint"]
    failing = len(report["front"]) - int(rb.get("holding_designs", 0))
    if failing:
        lines.append(f"WARNING: {failing} front design(s) break a constraint on the dense grid of their box (front.json: robust.holds = false); "
                     "they are not robust and are not picked")
    pick, nk = rb.get("pick"), rb.get("nominal_knee")

    def design(d: dict[str, float]) -> str:
        return ", ".join(f"{k} = {v:.4g}" for k, v in d.items())

    if pick is None:
        lines.append("robust pick: none (no front design holds its dense check)")
    else:
        worst = ", ".join(f"{o} {pick['objectives'][o]:.5g} (worst) / {pick['nominal_objectives'][o]:.5g} (nominal)" for o in objectives)
        b = pick["binding"]
        lines.append(f"robust pick (knee of the designs that hold): {design(pick['design'])}: {worst}; binding: {b} "
                     f"(margin {100 * pick['margins_relative'][b]:.2g} % of its limit over the dense check)")
    if nk is not None:
        broken = [c for c, v in nk["check"]["worst"].items() if not v <= report["constraints"][c]["max"]]
        lines.append(f"nominal knee (the study without [robust], {nk['method']}): {design(nk['design'])}: "
                     + ", ".join(f"{o} {nk['objectives'][o]:.5g}" for o in objectives)
                     + ("; over the box and cases it holds every constraint" if nk["check"]["holds"]
                        else "; over the box and cases it breaks " + ", ".join(
                            f"{c} ({nk['check']['worst'][c]:.4g} > {report['constraints'][c]['max']:.4g})" for c in broken)))
    if rb.get("front_binding"):
        lines.append("constraints that bound the robust front (front designs within 0.1 % of the limit in the worst scenario): "
                     + ", ".join(f"{c} ({n})" for c, n in rb["front_binding"].items()))
    if rb.get("best_end_pct"):
        lines.append("price of robustness at each objective's best end (the robust front's best worst-case value against the nominal "
                     "front's best): " + ", ".join(f"{o} {v:+.2f} %" for o, v in rb["best_end_pct"].items()))
    if rb.get("price_pct") is not None:
        lines.append("price of robustness (robust pick against nominal knee, nominal values): "
                     + ", ".join(f"{o} {v:+.2f} %" for o, v in rb["price_pct"].items()))
    return lines


def summary(study: Study, front: Front, report: dict[str, Any], out: Path, written: list[Path] | None = None,
            decision: dict[str, Any] | None = None) -> str:
    """The human-readable summary: with ``decision`` (``decision.json``'s content) first the
    recommendation in one sentence and the warnings one line each, then front extremes and knee,
    baselines, improvement, the files ``written`` (default: the whole result set in ``out``)."""
    objectives = list(front.objectives)
    prov = front.provenance
    lines = [*((decision_lines(decision, limits_of(report)) + [""]) if decision is not None else []),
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
        lines.append("constraints: " + "; ".join(f"{c.name}: {c.sigma:g}×{c.metric} ≤ {c.limit:g}" for c in study.constraints))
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
        + (f", each the {'worst' if study.robust.mode == 'worst' else 'weighted mean square'} over the robust scenarios" if study.robust else "")
    )
    lines.append(format_table(["design"] + list(front.variables) + objectives, rows))
    lines.append("")
    brow = []
    for name, b in report["baselines"].items():
        imp = b.get("improvement_pct", {})
        brow.append([name, *(b[o] for o in objectives), b.get("dominated_by", 0), *(imp.get(o, float("nan")) for o in objectives)])
    lines.append(format_table(["baseline"] + objectives + ["dominated by"] + [f"best gain {o} %" for o in objectives], brow))
    lines += validity_lines(report)
    lines += robust_lines(report, objectives)
    lines.append("")
    files = written if written is not None else [out / name for name in ("front.csv", "front.json", "pareto.png")]
    lines.append("wrote " + ", ".join(str(f) for f in files))
    return "\n".join(lines)
