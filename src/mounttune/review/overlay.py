"""The mount-only front of a co-design study: what tuning k3 and c3 alone reaches, to overlay on
the co-design front.

A co-design study (``studies/co-design.toml``) frees the suspension and the tyre with the mount;
its report claims the co-design front dominates the mount-only one. :func:`overlay_front` computes
that mount-only front: the same study (car, road, objectives, constraints) with only the mount
variables free, the others at the study car's values, optimised by the grid (exact H2 at every grid
design; a sample of the true front, like every front). It is a second optimisation run (a 60 × 60
grid of the quarter car: milliseconds), so it belongs to the review stage, not to the report.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

from ..design.study import Study
from ..design.vehicle_problem import problem_for
from ..optimizers import optimize
from ..optimizers.front import Front
from ..optimizers.grid import GridSettings
from .numbers import is_mount_parameter

__all__ = ["OVERLAY_POINTS", "overlay_front"]

OVERLAY_POINTS = 120  # grid values per mount variable


def overlay_front(study: Study, variables: Sequence[str] | None = None, points: int = OVERLAY_POINTS, seed: int | None = None) -> Front:
    """The front of ``study`` with only ``variables`` free (default: the mount's k3 and c3 and
    their per-axle forms), every other variable at the study car's value; grid optimiser with
    ``points`` values per variable.

    Raises ValueError when no variable of the study is in ``variables`` or every one is (nothing to
    compare with).
    """
    names = [v.name for v in study.variables]
    keep = [n for n in names if (is_mount_parameter(n) if variables is None else n in variables)]
    if not keep or len(keep) == len(names):
        raise ValueError(f"overlay_front needs a strict subset of the study's variables {names}, got {keep}")
    sub = replace(
        study,
        variables=tuple(v for v in study.variables if v.name in keep),
        tolerance={k: t for k, t in study.tolerance.items() if k in keep},
        robust=None,
    )
    problem = problem_for(sub)
    return optimize(problem, "grid", GridSettings(points=points), study.seed if seed is None else seed)
