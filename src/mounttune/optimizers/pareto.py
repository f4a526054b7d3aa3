"""Pareto tooling: non-dominated filtering and sorting, hypervolume, knee point, baseline comparison.

Every objective is *minimised*. ``F`` is an array ``(n, m)`` of n designs × m objectives (SI units of
each objective). Rows with a non-finite entry (unstable or failed designs) are never on a front and
never count towards a hypervolume.

Hypervolume is exact: a sweep for two objectives (O(n log n)) and the recursive slicing of While et
al. ("A faster algorithm for calculating hypervolume", IEEE TEVC 10(1), 2006, §II: HSO) for three
or more, which is exponential in m but exact and fast for the fronts met here (≤ a few hundred
points, m ≤ 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["BaselineComparison", "compare_baseline", "default_reference_point", "dominates", "hypervolume", "knee_point", "non_dominated", "nondominated_sort"]


def _as_matrix(F: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(F, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise ValueError(f"objective array must be (n, m), got shape {a.shape}")
    return a


def dominates(a: ArrayLike, b: ArrayLike) -> NDArray[np.bool_]:
    """True where ``a`` Pareto-dominates ``b`` (≤ in every objective, < in at least one); broadcasts."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    return np.all(a <= b, axis=-1) & np.any(a < b, axis=-1)


def non_dominated(F: ArrayLike, block: int = 2048) -> NDArray[np.bool_]:
    """Mask of the non-dominated rows of ``F`` (n, m). Non-finite rows are excluded.

    Parameters
    ----------
    F : array_like, shape (n, m)
        Objective values (each in its own SI unit), all minimised.
    block : int
        Rows compared at once for m ≥ 3 (memory ~ block² booleans).

    Returns
    -------
    ndarray of bool, shape (n,)
        True for the rows on the first front.

    Examples
    --------
    >>> non_dominated([[1.0, 4.0], [2.0, 2.0], [3.0, 3.0], [1.0, 4.0]]).tolist()
    [True, True, False, False]

    Of several identical rows only the first is kept, so the mask picks a set of distinct points.
    Two objectives: one lexicographic sort and a running minimum, O(n log n) (1e6 rows in ~0.2 s).
    More: rows are processed in lexicographic order in blocks, each checked against the front so
    far and within the block — ``O(n·|front|·m)``.
    """
    F = _as_matrix(F)
    n, m = F.shape
    mask = np.zeros(n, dtype=bool)
    finite = np.flatnonzero(np.all(np.isfinite(F), axis=1))
    if finite.size == 0:
        return mask
    G = F[finite]
    if m == 1:
        mask[finite[np.argmin(G[:, 0])]] = True
        return mask
    order = np.lexsort(G.T[::-1])  # by f1, then f2, ...
    S = G[order]
    if m == 2:
        prev_min = np.minimum.accumulate(S[:, 1])
        keep = np.empty(S.shape[0], dtype=bool)
        keep[0] = True
        keep[1:] = S[1:, 1] < prev_min[:-1]
        mask[finite[order[keep]]] = True
        return mask
    front = np.empty((0, m))
    kept: list[NDArray[np.int64]] = []
    for start in range(0, S.shape[0], block):
        B = S[start : start + block]
        # a row of B is dominated (or duplicated) by the front so far?
        if front.shape[0]:
            dom = np.zeros(B.shape[0], dtype=bool)
            for fs in range(0, front.shape[0], 512):
                P = front[fs : fs + 512]
                dom |= np.any(np.all(P[None, :, :] <= B[:, None, :], axis=2), axis=1)
        else:
            dom = np.zeros(B.shape[0], dtype=bool)
        cand = np.flatnonzero(~dom)
        C = B[cand]
        # within the block: in lexicographic order a row can only be dominated by an earlier one
        le = np.all(C[None, :, :] <= C[:, None, :], axis=2)  # le[i, j]: C[j] <= C[i]
        earlier = np.tril(np.ones((C.shape[0], C.shape[0]), dtype=bool), k=-1)
        inner = np.any(le & earlier, axis=1)
        good = cand[~inner]
        kept.append(start + good)
        front = np.vstack([front, B[good]])
    idx = np.concatenate(kept) if kept else np.empty(0, dtype=np.int64)
    mask[finite[order[idx]]] = True
    return mask


def nondominated_sort(F: ArrayLike) -> NDArray[np.int64]:
    """Pareto rank of every row: 0 for the first front, 1 for the next, ...; −1 for non-finite rows.

    Identical rows share a rank.
    """
    F = _as_matrix(F)
    rank = np.full(F.shape[0], -1, dtype=np.int64)
    left = np.flatnonzero(np.all(np.isfinite(F), axis=1))
    r = 0
    while left.size:
        sub = F[left]
        nd = non_dominated(sub)
        # duplicates of front points share the rank
        front_pts = sub[nd]
        dup = np.zeros(left.size, dtype=bool)
        for p in front_pts:
            dup |= np.all(sub == p, axis=1)
        rank[left[dup]] = r
        left = left[~dup]
        r += 1
    return rank


def default_reference_point(F: ArrayLike, margin: float = 0.1) -> NDArray[np.float64]:
    """Nadir of the finite rows of ``F`` pushed out by ``margin`` × (nadir − ideal) per objective.

    Where an objective has no spread, the nadir is pushed out by ``margin`` × ``|nadir|`` instead.

    Parameters
    ----------
    F : array_like, shape (n, m)
        Objective values; non-finite rows are ignored.
    margin : float
        Fraction of each objective's own spread added beyond the nadir (dimensionless).

    Returns
    -------
    ndarray, shape (m,)
        The reference point, in the objectives' units.

    Examples
    --------
    >>> default_reference_point([[0.0, 1.0], [100.0, 0.99]]).tolist()
    [110.0, 1.001]
    """
    F = _as_matrix(F)
    G = F[np.all(np.isfinite(F), axis=1)]
    if G.shape[0] == 0:
        raise ValueError("no finite objective values to place a reference point")
    lo, hi = G.min(axis=0), G.max(axis=0)
    spread = np.where(hi > lo, hi - lo, np.abs(hi))
    return hi + margin * spread


def hypervolume(F: ArrayLike, ref: ArrayLike) -> float:
    """Exact hypervolume (product of the objectives' units) dominated by ``F`` and bounded by ``ref``.

    Only rows strictly better than ``ref`` in every objective contribute.

    Parameters
    ----------
    F : array_like, shape (n, m)
        Objective values, all minimised.
    ref : array_like, shape (m,)
        Reference point (the objectives' units).

    Returns
    -------
    float
        The exact dominated volume (2-D sweep; HSO slicing for m ≥ 3).

    Examples
    --------
    >>> hypervolume([[1.0, 3.0], [2.0, 1.0]], [4.0, 4.0])  # 3·1 + 2·2
    7.0
    """
    F = _as_matrix(F)
    ref = np.asarray(ref, dtype=float).ravel()
    if ref.size != F.shape[1]:
        raise ValueError(f"reference point has {ref.size} values for {F.shape[1]} objectives")
    ok = np.all(np.isfinite(F), axis=1) & np.all(F < ref, axis=1)
    P = F[ok]
    if P.shape[0] == 0:
        return 0.0
    P = P[non_dominated(P)]
    return float(_hv(P, ref))


def _hv(P: NDArray[np.float64], ref: NDArray[np.float64]) -> float:
    m = P.shape[1]
    if m == 1:
        return float(ref[0] - P[:, 0].min())
    if m == 2:
        S = P[np.argsort(P[:, 0])]
        # non-dominated and sorted by f1 ascending ⇒ f2 descending
        f2_prev = np.concatenate([[ref[1]], S[:-1, 1]])
        return float(np.sum((ref[0] - S[:, 0]) * (f2_prev - S[:, 1])))
    # HSO: slice along the last objective
    S = P[np.argsort(P[:, -1])]
    total = 0.0
    for i in range(S.shape[0]):
        upper = S[i + 1, -1] if i + 1 < S.shape[0] else ref[-1]
        depth = upper - S[i, -1]
        if depth <= 0:
            continue
        sub = S[: i + 1, :-1]
        sub = sub[non_dominated(sub)]
        total += depth * _hv(sub, ref[:-1])
    return total


def knee_point(F: ArrayLike) -> int:
    """Index of the knee of a front ``F`` (n, m); −1 if ``F`` has no finite row.

    Parameters
    ----------
    F : array_like, shape (n, m)
        A front's objective values.

    Returns
    -------
    int
        Row index of the knee.

    Examples
    --------
    >>> knee_point([[0.0, 1.0], [0.2, 0.2], [1.0, 0.0]])
    1

    Objectives are normalised to [0, 1] over the front. With two objectives the knee is the point
    farthest from the straight line through the two extremes (on the side towards the ideal
    point); otherwise, and when that line is degenerate, it is the point closest to the ideal point.
    """
    F = _as_matrix(F)
    ok = np.flatnonzero(np.all(np.isfinite(F), axis=1))
    if ok.size == 0:
        return -1
    G = F[ok]
    lo, hi = G.min(axis=0), G.max(axis=0)
    N = (G - lo) / np.where(hi > lo, hi - lo, 1.0)
    if G.shape[1] == 2 and G.shape[0] >= 3:
        a = N[np.argmin(N[:, 0])]
        b = N[np.argmin(N[:, 1])]
        d = b - a
        length = float(np.hypot(*d))
        if length > 0:
            # signed distance, positive on the ideal-point side of the line a→b
            dist = (d[0] * (N[:, 1] - a[1]) - d[1] * (N[:, 0] - a[0])) / length
            dist = -dist if (d[0] * (0 - a[1]) - d[1] * (0 - a[0])) < 0 else dist
            return int(ok[np.argmax(dist)])
    return int(ok[np.argmin(np.linalg.norm(N, axis=1))])


@dataclass(frozen=True)
class BaselineComparison:
    """How a front compares with one baseline design.

    ``dominating``: indices of the front designs that dominate the baseline;
    ``improvement_pct[j]``: the largest reduction of objective j among those designs,
    100·(baseline − design)/baseline (percent; NaN if no front design dominates);
    ``knee_improvement_pct[j]``: the same for the knee design alone (negative = worse).
    """

    dominating: NDArray[np.int64]
    improvement_pct: NDArray[np.float64]
    knee_improvement_pct: NDArray[np.float64]

    @property
    def dominated(self) -> bool:
        return bool(self.dominating.size)


def compare_baseline(F: ArrayLike, baseline: ArrayLike, knee: int | None = None) -> BaselineComparison:
    """Compare a front with a baseline design; see ``BaselineComparison``.

    Parameters
    ----------
    F : array_like, shape (n, m)
        The front's objective values.
    baseline : array_like, shape (m,)
        The baseline's objective values (same units).
    knee : int, optional
        Row of the knee design (default :func:`knee_point` of ``F``).

    Returns
    -------
    BaselineComparison
        Dominating designs and the largest reductions in percent.

    Examples
    --------
    >>> cmp = compare_baseline([[1.0, 3.0], [2.0, 1.0]], [2.5, 3.5])
    >>> cmp.dominating.tolist(), cmp.improvement_pct.round(1).tolist()
    ([0, 1], [60.0, 71.4])
    """
    F = _as_matrix(F)
    b = np.asarray(baseline, dtype=float).ravel()
    m = F.shape[1]
    if not np.all(np.isfinite(b)):
        nan = np.full(m, np.nan)
        return BaselineComparison(np.empty(0, dtype=np.int64), nan, nan)
    dom = np.flatnonzero(dominates(F, b[None, :]))
    with np.errstate(all="ignore"):
        pct = 100.0 * (b[None, :] - F) / np.abs(b[None, :])
    best = pct[dom].max(axis=0) if dom.size else np.full(m, np.nan)
    k = knee_point(F) if knee is None else knee
    knee_pct = pct[k] if k >= 0 else np.full(m, np.nan)
    return BaselineComparison(dom.astype(np.int64), best, knee_pct)
