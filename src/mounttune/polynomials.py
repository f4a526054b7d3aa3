"""Batches of real polynomials in the Laplace variable s, and the exact H2 integral of their ratio.

A :class:`Poly` holds its coefficients in ascending powers of s; each coefficient is an array over a
batch of designs (any broadcastable shape) or ``None`` for a *structural* zero, one that is zero for
every design whatever the parameters. Tracking structural zeros is what lets the transfer functions
of a network be formed symbolically-by-structure and evaluated numerically for 1e5 designs at once,
with no Python loop per design.

:func:`h2_integral` evaluates, exactly (to rounding), ``(1/2π) ∫ |B(jω)/A(jω)|² dω`` over the whole
real line by Åström's recursion (K. J. Åström, *Introduction to Stochastic Control Theory*, 1970,
ch. 5 §2), which is the Routh stability table run on A together with the reduction of B. It costs
O(n²) elementwise array operations for a denominator of degree n and reports instability for free:
the integral is finite only when every Routh pivot is positive.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

Coef = Union[None, float, NDArray[np.float64]]


def _add(a: Coef, b: Coef) -> Coef:
    if a is None:
        return b
    if b is None:
        return a
    return a + b


def _mul(a: Coef, b: Coef) -> Coef:
    if a is None or b is None:
        return None
    return a * b


@dataclass(frozen=True)
class Poly:
    """A batch of polynomials ``Σ c[i] s**i`` (ascending powers; ``None`` is a structural zero)."""

    c: tuple[Coef, ...]

    @staticmethod
    def const(value: Coef) -> "Poly":
        return Poly((value,))

    @staticmethod
    def zero() -> "Poly":
        return Poly(())

    @staticmethod
    def from_coefs(coefs: Sequence[Coef]) -> "Poly":
        return Poly(tuple(coefs)).trim()

    def trim(self) -> "Poly":
        """Drop structurally zero leading coefficients."""
        c = list(self.c)
        while c and c[-1] is None:
            c.pop()
        return Poly(tuple(c))

    @property
    def degree(self) -> int:
        """Structural degree (-1 for the zero polynomial)."""
        return len(self.trim().c) - 1

    def __add__(self, other: "Poly") -> "Poly":
        n = max(len(self.c), len(other.c))
        a = self.c + (None,) * (n - len(self.c))
        b = other.c + (None,) * (n - len(other.c))
        return Poly(tuple(_add(x, y) for x, y in zip(a, b))).trim()

    def __neg__(self) -> "Poly":
        return Poly(tuple(None if x is None else -x for x in self.c))

    def __sub__(self, other: "Poly") -> "Poly":
        return self + (-other)

    def __mul__(self, other: "Poly") -> "Poly":
        if not self.c or not other.c:
            return Poly.zero()
        out: list[Coef] = [None] * (len(self.c) + len(other.c) - 1)
        for i, x in enumerate(self.c):
            if x is None:
                continue
            for j, y in enumerate(other.c):
                out[i + j] = _add(out[i + j], _mul(x, y))
        return Poly(tuple(out)).trim()

    def scale(self, factor: Coef) -> "Poly":
        return Poly(tuple(_mul(x, factor) for x in self.c)).trim()

    def shift(self, k: int) -> "Poly":
        """Multiply by s**k (k >= 0) or divide by s**-k, discarding the low coefficients."""
        if k >= 0:
            return Poly((None,) * k + self.c)
        return Poly(self.c[-k:])

    def coefficient(self, i: int) -> Coef:
        return self.c[i] if 0 <= i < len(self.c) else None

    def dense(self, degree: int | None = None) -> NDArray[np.float64]:
        """Coefficients as an array ``batch + (degree+1,)``, ascending powers (zeros filled in)."""
        deg = self.degree if degree is None else degree
        coefs = [x for x in self.c[: deg + 1] if x is not None]
        shape = np.broadcast_shapes(*(np.shape(x) for x in coefs)) if coefs else ()
        out = np.zeros(shape + (deg + 1,))
        for i, x in enumerate(self.c[: deg + 1]):
            if x is not None:
                out[..., i] = x
        return out

    def __call__(self, s: ArrayLike) -> NDArray[np.complex128]:
        """Evaluate at complex ``s`` by Horner's rule; coefficient batch shapes broadcast with s."""
        s = np.asarray(s)
        acc: NDArray[np.complex128] = np.zeros(np.shape(s), dtype=complex)
        for x in reversed(self.c):
            acc = acc * s
            if x is not None:
                acc = acc + x
        return acc


def determinant(z: list[list[Poly]]) -> Poly:
    """Determinant of a small square matrix of polynomials by cofactor expansion (n <= 6)."""
    n = len(z)
    if n == 0:
        return Poly.const(1.0)
    if n == 1:
        return z[0][0]
    total = Poly.zero()
    for j in range(n):
        if not z[0][j].c:
            continue
        minor = [row[:j] + row[j + 1 :] for row in z[1:]]
        term = z[0][j] * determinant(minor)
        total = total + term if j % 2 == 0 else total - term
    return total


def h2_integral(num: NDArray[np.float64], den: NDArray[np.float64]) -> NDArray[np.float64]:
    """Exact ``(1/2π)∫|B(jω)/A(jω)|² dω`` for batches of rational functions, by Åström's recursion.

    Parameters
    ----------
    num : array (..., m+1)
        Numerator coefficients, ascending powers of s.
    den : array (..., n+1)
        Denominator coefficients, ascending powers of s, leading coefficient nonzero.

    Returns
    -------
    array (...)
        The integral; ``inf`` where A is not Hurwitz (a Routh pivot <= 0) or where B/A is not
        strictly proper with a nonzero direct term; NaN where the inputs are NaN.

    The frequency axis is first rescaled per design by ``ω_s = |A(0)/a_lead|^(1/n)`` (the geometric mean
    of the pole magnitudes) so that every coefficient is of order one; this keeps the recursion
    accurate to ~1e-13 relative for the degree-14 systems of the Wk-weighted 3-DOF quarter car.
    """
    den = np.asarray(den, dtype=float)
    num = np.asarray(num, dtype=float)
    n = den.shape[-1] - 1
    batch = np.broadcast_shapes(den.shape[:-1], num.shape[:-1])
    den = np.broadcast_to(den, batch + (n + 1,))
    num = np.broadcast_to(num, batch + (num.shape[-1],))
    m = num.shape[-1] - 1
    with np.errstate(all="ignore"):
        if m >= n:
            # a direct term makes the integral infinite unless it vanishes for that design
            extra = num[..., n:]
            direct = np.any(extra != 0.0, axis=-1)
            num = num[..., :n]
        else:
            direct = np.zeros(batch, dtype=bool)
            num = np.concatenate([num, np.zeros(batch + (n - 1 - m,))], axis=-1)
        lead = den[..., n]
        sign = np.where(lead < 0, -1.0, 1.0)
        w = np.abs(den[..., 0] / lead) ** (1.0 / n)
        w = np.where((w > 0) & np.isfinite(w), w, 1.0)
        a, b = rescaled_descending([den[..., i] for i in range(n + 1)], [num[..., i] for i in range(n)], sign / lead, w)
        total, pivots = astrom_recursion(a, b)
        stable = np.ones(batch, dtype=bool)
        for pivot in pivots:
            stable &= pivot > 0
        result = np.where(stable & ~direct, total * w, np.inf)
        bad = np.isnan(den).any(axis=-1) | np.isnan(num).any(axis=-1)
        return np.where(bad, np.nan, result)


def rescaled_descending(den: Sequence[Any], num: Sequence[Any], scale: Any, w: Any) -> tuple[list[Any], list[Any]]:
    """Åström's coefficient lists for A(wσ)·scale/wⁿ and B(wσ)·scale/wⁿ (any arithmetic).

    ``den`` (n+1) and ``num`` (n) are ascending coefficients; returns ``a`` = [a_0 … a_n] and
    ``b`` = [0, b_1 … b_n] in descending powers, as :func:`astrom_recursion` takes them.
    """
    n = len(den) - 1
    a: list[Any] = []
    b: list[Any] = [0.0]  # placeholder for b_0 (unused)
    for i in range(n + 1):
        a.append(den[n - i] * scale)
        if i >= 1:
            b.append(num[n - i] * scale)
        scale = scale / w
    return a, b


def astrom_recursion(a: list[Any], b: list[Any]) -> tuple[Any, list[Any]]:
    """The core of Åström's recursion, for any arithmetic (numpy arrays or casadi expressions).

    ``a`` = [a_0 … a_n] are the descending coefficients of A with a_0 > 0, ``b`` = [unused, b_1 … b_n]
    those of B (degree ≤ n − 1). Returns ``(Σ β_k²/(2 α_k), pivots)``: the integral
    (1/2π)∫|B/A|²dω if A is Hurwitz, which holds exactly when every Routh pivot is positive.
    """
    n = len(a) - 1
    total: Any = 0.0
    pivots: list[Any] = []
    for k in range(n, 0, -1):
        a1 = a[1]
        pivots.append(a1)
        alpha = a[0] / a1
        beta = b[1] / a1
        total = total + beta * beta / (2.0 * alpha)
        a, b = (
            [a[i + 1] if i % 2 == 0 or i + 2 > k else a[i + 1] - alpha * a[i + 2] for i in range(k)],
            [b[0]] + [b[i + 1] if i % 2 == 1 else b[i + 1] - beta * a[i + 1] for i in range(1, k)],
        )
    pivots.append(a[0])
    return total, pivots


def adjugate_columns(z: list[list[Poly]], columns: Sequence[int]) -> list[dict[int, Poly]]:
    """Columns ``columns`` of the adjugate of a small polynomial matrix: ``adj[i][j]`` for j in columns.

    Only the cofactors that are needed are formed, which matters when a single coordinate is
    forced by the road (the quarter car's wheel).
    """
    n = len(z)
    out: list[dict[int, Poly]] = [dict() for _ in range(n)]
    for j in columns:
        for i in range(n):
            if n == 1:
                out[i][j] = Poly.const(1.0)
                continue
            # adj[i][j] = (-1)^(i+j) det(z without row j and column i)
            minor = [row[:i] + row[i + 1 :] for k, row in enumerate(z) if k != j]
            cof = determinant(minor)
            out[i][j] = cof if (i + j) % 2 == 0 else -cof
    return out
