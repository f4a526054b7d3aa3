"""What a stored trial holds: constraints in optuna's format (written and read back), the front of a
study's COMPLETE trials, its trials in number order."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from ..constraints import constraint_scale
from ..contract import Problem
from ..front import Candidates, Front, Provenance


def _constraint_attrs(names: tuple[str, ...], g: np.ndarray) -> dict[str, float]:
    """The system attributes :meth:`optuna.trial.FrozenTrial.set_constraint` stores for the normalised
    constraints ``g`` (shape (c,)) named ``names``: optuna's own format, written by the caller
    straight to the storage (one write each, no read-back)."""
    from optuna.trial import TrialState, create_trial

    trial = create_trial(state=TrialState.RUNNING, constraints={n: float(v) for n, v in zip(names, g)})
    return dict(trial.system_attrs)


def stored_front(
    problem: Problem, study: Any, settings: dict[str, Any], seed: int | None = None, notes: str = "", t0: float | None = None
) -> Front:
    """The front of the COMPLETE trials stored in ``study`` (the candidates in trial-number order);
    ``settings``, ``seed``, ``notes`` go into its provenance, the wall time counts from ``t0``."""
    from optuna.trial import TrialState

    names = tuple(problem.constraint_names)
    limits = np.asarray(problem.limits, dtype=float)
    complete = sorted(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)), key=lambda t: t.number)
    X = np.array([[t.params[v.name] for v in problem.variables] for t in complete]).reshape(len(complete), len(problem.variables))
    F = np.array([t.values for t in complete], dtype=float).reshape(len(complete), len(problem.objectives))
    G = np.array([_constraints(t, names) for t in complete], dtype=float).reshape(len(complete), len(limits))
    C = G * constraint_scale(limits) + limits  # constraint values (SI) back from the normalised ones optuna holds
    wall = time.perf_counter() - t0 if t0 is not None else 0.0
    provenance = Provenance("optuna", settings, seed, len(complete), wall, notes)
    cand = Candidates(X, F, C, tuple(f"trial {t.number}" for t in complete))
    return Front.from_candidates([v.name for v in problem.variables], problem.objectives, problem.constraint_names, limits, cand, provenance)


def _constraints(trial: Any, names: tuple[str, ...]) -> list[float]:
    """A trial's normalised constraints in the problem's order: by name, or by position for journals
    written with optuna's older list format ("0", "1", ...); NaN where a trial has none."""
    values = trial.constraints
    if all(n in values for n in names):
        return [float(values[n]) for n in names]
    if all(str(i) in values for i in range(len(names))):
        return [float(values[str(i)]) for i in range(len(names))]
    return [math.nan] * len(names)


def iter_trials(study: Any) -> Iterator[Any]:
    """Every trial of ``study`` in number order."""
    yield from sorted(study.get_trials(deepcopy=False), key=lambda t: t.number)
