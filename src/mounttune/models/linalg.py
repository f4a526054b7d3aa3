"""Batched dense linear algebra that isolates bad designs: one singular matrix never spoils a batch.

numpy's batched ``solve``, ``inv`` and ``eig`` treat a batch as one call: a single exactly singular
matrix raises ``LinAlgError`` for all of them, and a NaN or inf entry raises (``eig``) or spreads
warnings. Every batched solve of mounttune goes through this module, which

* solves the well-posed designs of the batch in **one** numpy call (no Python loop per design), so
  a good design gets bit-for-bit the value it gets alone (LAPACK solves each matrix on its own);
* gives NaN rows for designs whose matrix is not finite or is singular to working precision
  (2-norm condition number above :data:`MAX_CONDITION`, or an exact zero pivot);
* never lets a numpy floating-point warning escape.

Examples
--------
>>> a = np.array([[[2.0, 0.0], [0.0, 4.0]], [[1.0, 1.0], [1.0, 1.0]]])  # the second is singular
>>> batched_solve(a, np.ones((2, 2, 1)))[..., 0]
array([[0.5 , 0.25],
       [ nan,  nan]])
"""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["batched_eig", "batched_eigvals", "batched_inv", "batched_solve", "broadcast_shape", "MAX_CONDITION", "stable_matrix"]

MAX_CONDITION = 1e13
"""Condition number (2-norm) above which a matrix counts as singular. A solve loses about
log10(cond) of the 16 significant digits of double precision, so beyond 1e13 fewer than three
digits would remain; mounttune reports NaN rather than such a number."""


def broadcast_shape(values: Iterable[Any]) -> tuple[int, ...]:
    """The broadcast shape of ``values`` (arrays, scalars, anything :func:`numpy.shape` takes):
    ``np.broadcast_shapes`` of their shapes, without a NumPy call per Python scalar."""
    shapes = set()
    for v in values:
        if isinstance(v, (np.ndarray, np.generic)):
            shapes.add(v.shape)
        elif not isinstance(v, (float, int)):
            shapes.add(np.shape(v))
    shapes.discard(())
    if len(shapes) <= 1:
        return shapes.pop() if shapes else ()
    return np.broadcast_shapes(*shapes)


def _flat(a: NDArray[Any], tail: int) -> tuple[NDArray[Any], tuple[int, ...]]:
    shape = a.shape[: a.ndim - tail]
    return a.reshape((-1,) + a.shape[a.ndim - tail :]), shape


def batched_solve(a: ArrayLike, b: ArrayLike, *, check_condition: bool = True) -> NDArray[Any]:
    """``x = a⁻¹ b`` for a batch, NaN for the designs where that is not well posed.

    Parameters
    ----------
    a : array (..., n, n)
        Batch of square matrices (real or complex).
    b : array (..., n, k)
        Right-hand sides; the batch shapes of ``a`` and ``b`` broadcast.
    check_condition : bool
        Also mark as singular the matrices whose condition number exceeds :data:`MAX_CONDITION`
        (one SVD per design). Without it only non-finite matrices and exact zero pivots give NaN.

    Returns
    -------
    array (batch, n, k)
        The solutions; every entry NaN for a design whose ``a`` or ``b`` is not finite or whose
        ``a`` is singular.
    """
    a = np.asarray(a)
    b = np.asarray(b)
    batch = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    a = np.broadcast_to(a, batch + a.shape[-2:])
    b = np.broadcast_to(b, batch + b.shape[-2:])
    af, _ = _flat(a, 2)
    bf, _ = _flat(b, 2)
    dtype = np.result_type(af.dtype, bf.dtype, np.float64)
    out = np.full(bf.shape, np.nan, dtype=dtype)
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(af), axis=(-2, -1)) & np.all(np.isfinite(bf), axis=(-2, -1))
        if check_condition and np.any(ok) and af.shape[-1] > 0:
            cond = np.full(ok.shape, np.inf)
            cond[ok] = np.linalg.cond(af[ok])
            ok &= cond <= MAX_CONDITION
        idx = np.flatnonzero(ok)
        if idx.size:
            try:
                out[idx] = np.linalg.solve(af[idx], bf[idx])
            except np.linalg.LinAlgError:
                # an exact zero pivot somewhere (only possible without the condition check):
                # find it design by design; this path is never taken for well-posed batches
                for i in idx:
                    try:
                        out[i] = np.linalg.solve(af[i], bf[i])
                    except np.linalg.LinAlgError:
                        pass
    return out.reshape(batch + b.shape[-2:])


def batched_inv(a: ArrayLike, *, check_condition: bool = True) -> NDArray[Any]:
    """``a⁻¹`` for a batch (..., n, n); NaN matrices where singular or not finite (see :func:`batched_solve`)."""
    a = np.asarray(a)
    return batched_solve(a, np.eye(a.shape[-1]), check_condition=check_condition)


def batched_eigvals(a: ArrayLike) -> NDArray[np.complex128]:
    """Eigenvalues (..., n) of a batch of real square matrices; NaN for non-finite designs."""
    return batched_eig(a, vectors=False)[0]


def batched_eig(a: ArrayLike, vectors: bool = True) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Eigenvalues (..., n) and right eigenvectors (..., n, n); NaN for designs that are not finite
    or where LAPACK does not converge (``vectors=False`` returns an empty second array)."""
    a = np.asarray(a, dtype=np.float64)
    af, batch = _flat(a, 2)
    n = a.shape[-1]
    lam = np.full(af.shape[:-1], np.nan + 0j, dtype=complex)
    vec = np.full(af.shape if vectors else (0,), np.nan + 0j, dtype=complex)
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(af), axis=(-2, -1))
        idx = np.flatnonzero(ok)

        def run(sel: NDArray[np.intp]) -> None:
            if vectors:
                lam[sel], vec[sel] = np.linalg.eig(af[sel])
            else:
                lam[sel] = np.linalg.eigvals(af[sel])

        if idx.size:
            try:
                run(idx)
            except np.linalg.LinAlgError:  # no convergence for some design: isolate it
                for i in idx:
                    try:
                        run(np.array([i]))
                    except np.linalg.LinAlgError:
                        pass
    if vectors:
        return lam.reshape(batch + (n,)), vec.reshape(batch + (n, n))
    return lam.reshape(batch + (n,)), vec


def stable_matrix(a: ArrayLike, marginal_ok: bool = False) -> NDArray[np.bool_]:
    """True (batch shape) where no eigenvalue of A (..., n, n) lies in the right half plane.

    An eigenvalue counts as marginal when ``|Re λ| <= 1e-9·max(|λ|max, 1)``. ``marginal_ok=False``
    (steady-state metrics) treats marginal poles as unstable, since no steady state or finite
    variance exists then; ``marginal_ok=True`` (time simulation) accepts them, since an undamped
    mode stays bounded. Non-finite designs are False.
    """
    lam = batched_eigvals(a)
    with np.errstate(all="ignore"):
        scale = np.maximum(np.max(np.abs(lam), axis=-1), 1.0)
        worst = np.max(np.real(lam), axis=-1)
        ok = worst <= 1e-9 * scale if marginal_ok else worst < -1e-9 * scale
        return np.asarray(ok & np.all(np.isfinite(lam), axis=-1))
