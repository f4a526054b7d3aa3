"""Contour lines of a field sampled on a rectangular grid: marching squares in numpy.

:func:`contour_lines` returns the level set ``Z = level`` as polylines in the grid's coordinates,
linearly interpolated along the cell edges (the contour of the bilinear interpolant at the edges).
A saddle cell (two opposite corners above the level) is resolved by the mean of its corners, and a
cell with a non-finite corner is left out (the line ends there).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["contour_lines"]

# edges of a cell (j, i): 0 bottom (i,j)-(i+1,j), 1 right (i+1,j)-(i+1,j+1), 2 top (i,j+1)-(i+1,j+1), 3 left (i,j)-(i,j+1)
# case = above(i,j)·1 + above(i+1,j)·2 + above(i+1,j+1)·4 + above(i,j+1)·8 → pairs of edges joined by a segment
_SEGMENTS: dict[int, tuple[tuple[int, int], ...]] = {
    1: ((3, 0),), 2: ((0, 1),), 3: ((3, 1),), 4: ((1, 2),), 6: ((0, 2),), 7: ((3, 2),),
    8: ((2, 3),), 9: ((0, 2),), 11: ((1, 2),), 12: ((3, 1),), 13: ((0, 1),), 14: ((3, 0),),
}
# saddles: (centre above, centre below)
_SADDLES: dict[int, tuple[tuple[tuple[int, int], ...], tuple[tuple[int, int], ...]]] = {
    5: (((0, 1), (2, 3)), ((3, 0), (1, 2))),
    10: (((3, 0), (1, 2)), ((0, 1), (2, 3))),
}


def contour_lines(x: ArrayLike, y: ArrayLike, Z: ArrayLike, level: float) -> list[NDArray[np.float64]]:
    """Polylines of ``Z = level``.

    Parameters
    ----------
    x : array_like, shape (nx,)
        Increasing grid coordinates of the columns (e.g. log10 of a variable on a log axis).
    y : array_like, shape (ny,)
        Increasing grid coordinates of the rows.
    Z : array_like, shape (ny, nx)
        The field, ``Z[j, i]`` at ``(x[i], y[j])``; NaN/inf corners are skipped.
    level : float
        The contour value.

    Returns
    -------
    list of ndarray, each shape (k, 2)
        (x, y) points of each connected piece, in order along it; a closed curve repeats its first point.

    Examples
    --------
    >>> t = np.linspace(-1.0, 1.0, 3)
    >>> [p.round(2).tolist() for p in contour_lines(t, t, np.add.outer(t, t), 0.5)]
    [[[-0.5, 1.0], [0.0, 0.5], [0.5, 0.0], [1.0, -0.5]]]
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    Z = np.asarray(Z, dtype=float)
    ny, nx = Z.shape
    if nx < 2 or ny < 2:
        return []
    above = Z > level
    finite = np.isfinite(Z)
    c00, c10, c11, c01 = above[:-1, :-1], above[:-1, 1:], above[1:, 1:], above[1:, :-1]
    case = c00 * 1 + c10 * 2 + c11 * 4 + c01 * 8
    ok = finite[:-1, :-1] & finite[:-1, 1:] & finite[1:, 1:] & finite[1:, :-1]
    case = np.where(ok, case, 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        # crossing points on every horizontal edge (j, i)-(j, i+1) and vertical edge (j, i)-(j+1, i)
        th = (level - Z[:, :-1]) / (Z[:, 1:] - Z[:, :-1])
        tv = (level - Z[:-1, :]) / (Z[1:, :] - Z[:-1, :])
    hx = x[:-1][None, :] + th * np.diff(x)[None, :]
    vy = y[:-1][:, None] + tv * np.diff(y)[:, None]
    centre_above = (Z[:-1, :-1] + Z[:-1, 1:] + Z[1:, 1:] + Z[1:, :-1]) / 4.0 > level

    def edge_key(j: int, i: int, e: int) -> tuple[str, int, int]:
        return ("h", j, i) if e == 0 else ("v", j, i + 1) if e == 1 else ("h", j + 1, i) if e == 2 else ("v", j, i)

    def point(key: tuple[str, int, int]) -> tuple[float, float]:
        kind, j, i = key
        return (float(hx[j, i]), float(y[j])) if kind == "h" else (float(x[i]), float(vy[j, i]))

    neighbours: dict[tuple[str, int, int], list[tuple[str, int, int]]] = {}
    js, is_ = np.nonzero((case != 0) & (case != 15))
    for j, i in zip(js.tolist(), is_.tolist()):
        c = int(case[j, i])
        pairs = _SEGMENTS[c] if c in _SEGMENTS else _SADDLES[c][0 if centre_above[j, i] else 1]
        for a, b in pairs:
            ka, kb = edge_key(j, i, a), edge_key(j, i, b)
            neighbours.setdefault(ka, []).append(kb)
            neighbours.setdefault(kb, []).append(ka)
    # walk the chains: open ones from an end (an edge of degree 1), then the closed loops
    seen: set[tuple[str, int, int]] = set()
    lines: list[NDArray[np.float64]] = []
    starts = sorted(k for k, v in neighbours.items() if len(v) == 1) + sorted(neighbours)
    for start in starts:
        if start in seen:
            continue
        chain = [start]
        seen.add(start)
        prev, cur = None, start
        while True:
            nxt = [k for k in neighbours[cur] if k != prev and k not in seen]
            if not nxt:
                if len(neighbours[cur]) == 2 and start in neighbours[cur] and len(chain) > 2:
                    chain.append(start)  # closed loop
                break
            prev, cur = cur, nxt[0]
            chain.append(cur)
            seen.add(cur)
        pts = np.array([point(k) for k in chain])
        # a level met exactly at a grid node gives the same point on two edges: keep it once
        keep = np.concatenate([[True], np.any(np.diff(pts, axis=0) != 0.0, axis=1)])
        if np.count_nonzero(keep) >= 2:
            lines.append(pts[keep])
    return lines
