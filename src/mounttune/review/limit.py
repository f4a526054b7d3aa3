"""The report's active-mount limit front and semi-active front, compared with the passive front.

Exact: the best linear full-state feedback force between motor and hub (LQ, Riccati) under the
study's variance constraints and an RMS force budget (:func:`mounttune.design.limits.limit_front`,
41 weights); approximate: the clipped skyhook/groundhook mount damper simulated on seeded roads
(:func:`mounttune.design.semiactive.semi_active_front`, each objective ± its 1σ error).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..design.limits import LimitFront, compare_with_limit, limit_front  # LimitFront: re-exported (the report takes it)
from ..design.semiactive import SemiActiveFront, SemiActiveSettings, semi_active_front, semi_active_summary
from ..design.study import Study
from ..errors import InputError, MounttuneError

__all__ = [
    "LIMIT_VARIABLES", "LIMIT_WEIGHTS", "LimitFront", "LimitReview", "SemiActiveFront", "SemiReview", "check_semi_active", "limit_fronts",
    "limit_unavailable", "review_limit",
]

LIMIT_VARIABLES = {"k3", "c3"}
LIMIT_WEIGHTS = 41

Array = NDArray[np.float64]


@dataclass(frozen=True)
class SemiReview:
    """The semi-active front for a report: points ``F`` (n, 2) ± ``F_error`` (1σ), ``tag`` (its
    settings in short), ``summary`` (the block ``mounttune limits --json`` prints)."""

    F: Array
    F_error: Array
    tag: str
    summary: dict[str, Any]


@dataclass(frozen=True)
class LimitReview:
    """The limit comparison of a report, or only ``reason`` why there is none.

    Attributes
    ----------
    reason : str or None
    F : array (m, 2)
        Computed limit points.
    budget : float
        The RMS mount-force budget (N).
    fraction, fraction_low : float
        Passive hypervolume / the limit's (reachable chords; and against the tangent bound).
    limit_hv, limit_hv_bound : float
    distances : dict
        Chosen label → (low (2,), high (2,)): how many percent lower the limit gets each objective.
    not_applied : list
    semi : SemiReview or None
    """

    reason: str | None
    F: Array | None = None
    budget: float = float("nan")
    fraction: float = float("nan")
    fraction_low: float = float("nan")
    limit_hv: float = float("nan")
    limit_hv_bound: float | None = None
    distances: dict[str, tuple[Array, Array]] | None = None
    not_applied: Any = None
    semi: SemiReview | None = None


def limit_unavailable(study: Study) -> str | None:
    """Why the report has no limit comparison for ``study`` (None: it has one when the front is feasible).

    Parameters
    ----------
    study : Study
        The study of the results folder.

    Returns
    -------
    str or None
        The reason in words (a vehicle study, not two objectives, not a suspended motor with k3
        and/or c3 as the only variables, no motor_rattle constraint), or None.
    """
    if study.vehicle is not None:
        return "not computed for a vehicle study (the LQ/LMI limits are of the quarter car)"
    if study.robust is not None or study.events:
        return ("not computed for a robust study or one with transient events (the LQ limit is of the nominal car under "
                "the white road; the front here is the worst over scenarios, or bounded in an event)")
    if len(study.objectives) != 2:
        return "computed for two objectives only (run `mounttune limits` for the limit points of more)"
    if study.car.motor != "suspended" or not set(study.variable_names) <= LIMIT_VARIABLES:
        return "computed for a suspended motor with k3 and/or c3 as the only variables"
    if not any(c.metric == "motor_rattle" for c in study.constraints):
        return "needs a motor_rattle (rattle-space) constraint to bound the motor's travel"
    return None


def check_semi_active(study: Study) -> None:
    """Refuse ``--semi-active`` for a study whose report has no limit comparison (one line, before any work).

    Raises
    ------
    InputError
        When :func:`limit_unavailable` gives a reason: the semi-active front is drawn beside the
        active limit of a two-objective quarter-car k3/c3 study and measured against it.
    """
    why = limit_unavailable(study)
    if why is not None:
        raise InputError(
            "--semi-active", study.name,
            f"be used with a two-objective quarter-car study of a suspended motor with k3/c3 variables and a motor_rattle "
            f"constraint (the semi-active front is drawn beside the active limit; limit: {why})",
        )


def limit_fronts(study: Study, front: Any, semi_active: bool = False) -> tuple[LimitFront | str | None, SemiActiveFront | None]:
    """The report's limit front and, with ``semi_active``, its semi-active front, computed from the
    in-memory front so that ``mounttune pareto`` finds their failures before it writes anything.

    Parameters
    ----------
    study : Study
        The study (checked with :func:`check_semi_active` when ``semi_active``).
    front : Front
        The optimiser's front, the one the results folder will hold.
    semi_active : bool
        Also the semi-active front (a few seconds).

    Returns
    -------
    tuple
        ``(limit, semi)``; ``(None, None)`` when the report has no limit section
        (:func:`limit_unavailable`, or an empty front); ``limit`` is a string — why the report shows
        no limit front — when its computation failed without ``semi_active`` (the limit is an
        addition to the report: the results and the report are still written, the report says why,
        and one warning line goes to stderr).

    Raises
    ------
    MounttuneError
        As :func:`~mounttune.design.semiactive.semi_active_front` and, with ``semi_active``,
        :func:`~mounttune.design.limits.limit_front`.
    """
    if limit_unavailable(study) is not None or not len(front):
        return None, None
    semi = semi_active_front(study, front, SemiActiveSettings()) if semi_active else None
    limit = _report_limit(study, front, semi_active)
    if isinstance(limit, str):
        print(f"mounttune: warning: the report shows no active limit front: {limit}", file=sys.stderr)
    return limit, semi


def _report_limit(study: Study, front: Any, semi_active: bool) -> LimitFront | str:
    """The limit front of ``front``, or why it is not shown when its computation fails (without
    ``semi_active``: the limit is an addition to the report; with it, the error)."""
    try:
        return limit_front(study, ("mount",), passive=front, weights=LIMIT_WEIGHTS)
    except MounttuneError as exc:
        if semi_active:
            raise
        return f"its computation failed ({exc})"


def review_limit(study: Study, front: Any, reference: Any, chosen: Mapping[str, int], semi_active: bool = False,
                 semi: SemiActiveFront | None = None, lim: LimitFront | str | None = None) -> LimitReview:
    """The limit front and its comparison with ``front``, or the reason why not.

    Parameters
    ----------
    study, front
        The study and its front.
    reference : sequence or None
        The hypervolume reference point.
    chosen : mapping
        Label → front row of the designs whose distance to the limit is reported.
    semi_active : bool
        Also the semi-active front (``semi`` when already computed, else simulated here).
    lim : LimitFront or str, optional
        The limit front already computed (:func:`limit_fronts`), or why it failed.

    Returns
    -------
    LimitReview
    """
    why = limit_unavailable(study)
    if why is None and (not len(front) or reference is None):
        why = "needs a feasible front and a reference point"
    if why:
        return LimitReview(why)
    if lim is None:
        lim = _report_limit(study, front, semi_active)
    if isinstance(lim, str):  # its computation failed
        return LimitReview(lim)
    ref = np.asarray(reference, dtype=float)
    cmp = compare_with_limit(lim, front.F, ref)
    assert cmp.distance_pct_low is not None and cmp.distance_pct_high is not None
    lo, _ = cmp.fraction_bracket
    distances = {lab: (cmp.distance_pct_low[r], cmp.distance_pct_high[r]) for lab, r in chosen.items()}
    semi_review = None
    if semi_active:
        if semi is None:
            semi = semi_active_front(study, front, SemiActiveSettings())
        semi_review = SemiReview(semi.F, semi.F_error, semi.settings.short(),
                                 semi_active_summary(semi, lim, ref, cmp.limit_hv_reachable))
    return LimitReview(None, lim.F, float(lim.budgets["mount"]), float(cmp.fraction), float(lo), float(cmp.limit_hv_reachable),
                       cmp.limit_hv_bound, distances, lim.not_applied, semi_review)
