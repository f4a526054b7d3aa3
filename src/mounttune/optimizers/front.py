"""The common result of every optimiser: a feasible Pareto front, the candidates behind it, provenance.

Designs are rows of ``X`` (n, v) in the variables' SI units; ``F`` (n, m) holds the objectives
(SI units, minimised) and ``C`` (n, c) the constraint values (SI units), each of which must be
≤ its limit in ``limits`` (c,). A design is *feasible* when every objective is finite and every
constraint holds. The front holds only feasible, non-dominated designs; the infeasible and the
dominated candidates stay in ``candidates`` so that nothing evaluated is thrown away, and the
least-infeasible ones can be reported when nothing is feasible.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..display import header, html_table, shown_rows
from .constraints import normalised_constraints
from .pareto import non_dominated

__all__ = ["Candidates", "Front", "Provenance", "violation"]


def violation(C: NDArray[np.float64], limits: NDArray[np.float64]) -> NDArray[np.float64]:
    """Total normalised constraint violation Σ max(0, G) per row (dimensionless), G from
    :func:`~mounttune.optimizers.constraints.normalised_constraints` (NaN: not applicable, satisfied;
    +inf: infinite violation)."""
    C = np.asarray(C, dtype=float)
    if C.shape[-1] == 0:
        return np.zeros(C.shape[:-1])
    return np.sum(np.maximum(normalised_constraints(C, limits), 0.0), axis=-1)


@dataclass(frozen=True)
class Provenance:
    """Where a front came from: optimiser name and settings, seed, evaluations, wall time (s)."""

    optimizer: str
    settings: dict[str, Any]
    seed: int | None
    evaluations: int
    wall_time: float
    notes: str = ""

    def as_dict(self) -> dict[str, Any]:
        return {
            "optimizer": self.optimizer,
            "settings": self.settings,
            "seed": self.seed,
            "evaluations": self.evaluations,
            "wall_time_s": self.wall_time,
            "notes": self.notes,
        }


@dataclass(frozen=True)
class Candidates:
    """Every evaluated design: ``X`` (n, v), ``F`` (n, m), ``C`` (n, c), ``status`` per row."""

    X: NDArray[np.float64]
    F: NDArray[np.float64]
    C: NDArray[np.float64]
    status: tuple[str, ...] | None = None

    def __len__(self) -> int:
        return int(self.X.shape[0])


@dataclass(frozen=True)
class Front:
    """A feasible Pareto front; see the module docstring. Rows are sorted by the first objective.

    Attributes
    ----------
    variables, objectives, constraints : tuple of str
        Names of the design variables (v), objectives (m) and constraints (c).
    limits : ndarray, shape (c,)
        Upper limit of each constraint (SI units).
    X, F, C : ndarray, shapes (n, v), (n, m), (n, c)
        The front's designs, objectives and constraint values (SI units).
    status : tuple of str
        Per front design, the optimiser's status (``"ok"``, IPOPT's return status, a trial id).
    candidates : Candidates
        Every evaluated design, feasible or not; ``candidate_index`` maps front rows into it.
    provenance : Provenance
        Optimiser, settings, seed, evaluations, wall time.

    Examples
    --------
    >>> import numpy as np
    >>> cand = Candidates(np.array([[1.0], [2.0], [3.0]]), np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 3.0]]), np.zeros((3, 0)))
    >>> front = Front.from_candidates(["k3"], ["f1", "f2"], [], [], cand, Provenance("hand", {}, None, 3, 0.0))
    >>> front.X.ravel().tolist(), len(front.dominated_candidates())
    ([1.0, 2.0], 1)
    """

    variables: tuple[str, ...]
    objectives: tuple[str, ...]
    constraints: tuple[str, ...]
    limits: NDArray[np.float64]
    X: NDArray[np.float64]
    F: NDArray[np.float64]
    C: NDArray[np.float64]
    status: tuple[str, ...]
    candidates: Candidates = field(repr=False)
    provenance: Provenance
    candidate_index: NDArray[np.int64] = field(repr=False, default_factory=lambda: np.empty(0, dtype=np.int64))

    # ----- construction -------------------------------------------------------------------------
    @classmethod
    def from_candidates(
        cls,
        variables: Sequence[str],
        objectives: Sequence[str],
        constraints: Sequence[str],
        limits: Sequence[float] | NDArray[np.float64],
        candidates: Candidates,
        provenance: Provenance,
        front_index: Sequence[int] | NDArray[np.int64] | None = None,
    ) -> Front:
        """The front of ``candidates``: its feasible, non-dominated rows (first occurrence of duplicates).

        This is the one way a front is built. ``front_index`` (indices into ``candidates``) limits
        the rows that may enter it — e.g. a single-objective optimiser's final design only, its
        other evaluations being kept as candidates; by default every candidate may.
        """
        lim = np.asarray(limits, dtype=float).reshape(-1)
        feas = cls.feasibility(candidates.F, candidates.C, lim)
        if front_index is not None:
            allowed = np.zeros(len(candidates), dtype=bool)
            allowed[np.asarray(front_index, dtype=np.int64)] = True
            feas &= allowed
        idx = np.flatnonzero(feas)
        nd = non_dominated(candidates.F[idx]) if idx.size else np.zeros(0, dtype=bool)
        idx = idx[nd]
        idx = idx[np.lexsort(candidates.F[idx].T[::-1])] if idx.size else idx
        status = candidates.status
        return cls(
            tuple(variables),
            tuple(objectives),
            tuple(constraints),
            lim,
            candidates.X[idx],
            candidates.F[idx],
            candidates.C[idx],
            tuple(status[i] for i in idx) if status is not None else ("ok",) * idx.size,
            candidates,
            provenance,
            idx.astype(np.int64),
        )

    @staticmethod
    def feasibility(F: NDArray[np.float64], C: NDArray[np.float64], limits: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Feasible rows: finite objectives and every constraint ≤ its limit (NaN = not applicable)."""
        ok = np.all(np.isfinite(F), axis=1)
        if C.shape[1]:
            with np.errstate(invalid="ignore"):
                ok &= np.all((C <= limits) | np.isnan(C), axis=1)
        return ok

    # ----- queries ------------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.X.shape[0])

    @property
    def empty(self) -> bool:
        """True when the front holds no design (nothing feasible)."""
        return len(self) == 0

    @property
    def feasible_candidates(self) -> NDArray[np.bool_]:
        """Mask (n,) of the candidates that are feasible (:meth:`feasibility`)."""
        return self.feasibility(self.candidates.F, self.candidates.C, self.limits)

    def dominated_candidates(self) -> NDArray[np.int64]:
        """Indices of feasible candidates that are not on the front."""
        mask = self.feasible_candidates
        mask[self.candidate_index] = False
        return np.flatnonzero(mask)

    def infeasible_candidates(self) -> NDArray[np.int64]:
        """Indices of the candidates that are not feasible."""
        return np.flatnonzero(~self.feasible_candidates)

    def least_infeasible(self, k: int = 5) -> NDArray[np.int64]:
        """Indices (into ``candidates``) of the ``k`` candidates with the smallest total violation."""
        v = violation(self.candidates.C, self.limits)
        v = np.where(np.all(np.isfinite(self.candidates.F), axis=1), v, np.inf)
        order = np.argsort(v, kind="stable")
        return order[: min(k, order.size)]

    def to_html(self, units: Mapping[str, str] | None = None, max_rows: int = 50) -> str:
        """The front as an escaped HTML table (what Jupyter shows): one row per design.

        Parameters
        ----------
        units : mapping of str to str, optional
            Units of names the units table does not know (a constraint is named by the study, its
            unit is that of its metric: :meth:`Results.to_html <mounttune.Results.to_html>` passes them).
        max_rows : int
            At most this many rows, evenly spaced over the front (column ``#`` is the row of the front).

        Returns
        -------
        str
            A ``<table>``: ``#``, the variables, objectives and constraints with their units, the
            status; the foot row gives each constraint's limit.

        Examples
        --------
        >>> cand = Candidates(np.array([[1.0e4], [2.0e4]]), np.array([[1.0, 3.0], [2.0, 2.0]]), np.zeros((2, 0)))
        >>> front = Front.from_candidates(["k3"], ["contact_force", "body_accel"], [], [], cand, Provenance("hand", {}, None, 2, 0.0))
        >>> html = front.to_html()
        >>> "<caption>Pareto front: 2 designs of 2 evaluated (hand)</caption>" in html, "<th>k3 (N/m)</th>" in html
        (True, True)
        """
        extra = dict(units or {})
        cols = ["#", *(header(n, extra.get(n)) for n in (*self.variables, *self.objectives, *self.constraints)), "status"]
        rows = [[i, *self.X[i], *self.F[i], *self.C[i], self.status[i]] for i in shown_rows(len(self), max_rows)]
        seed = "" if self.provenance.seed is None else f", seed {self.provenance.seed}"
        caption = f"Pareto front: {len(self)} designs of {len(self.candidates)} evaluated ({self.provenance.optimizer}{seed})"
        if len(rows) < len(self):
            caption += f"; {len(rows)} rows shown, evenly spaced"
        footer = [["limit", *[""] * (len(self.variables) + len(self.objectives)), *self.limits, ""]] if self.constraints else []
        return html_table(cols, rows, caption, footer)

    def _repr_html_(self) -> str:
        return self.to_html()

    def records(self) -> list[dict[str, Any]]:
        """One dict per front design: every variable and objective by name, constraints, status."""
        out = []
        for i in range(len(self)):
            rec: dict[str, Any] = {v: float(self.X[i, j]) for j, v in enumerate(self.variables)}
            rec.update({o: float(self.F[i, j]) for j, o in enumerate(self.objectives)})
            rec["constraints"] = {c: float(self.C[i, j]) for j, c in enumerate(self.constraints)}
            rec["status"] = self.status[i]
            out.append(rec)
        return out
