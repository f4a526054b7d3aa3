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
from typing import Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["adjugate_columns", "Coef", "determinant", "Poly"]

Coef = Union[None, float, NDArray[np.float64]]

# Coefficient arithmetic never warns: a design with a NaN or inf parameter, or one whose
# coefficients overflow, gets NaN/inf coefficients, which the metrics turn into NaN for that design
# (mounttune.metrics.exact.regular); a numpy RuntimeWarning would only leak to the user.
_quiet = np.errstate(all="ignore")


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

    @_quiet
    def __add__(self, other: "Poly") -> "Poly":
        n = max(len(self.c), len(other.c))
        a = self.c + (None,) * (n - len(self.c))
        b = other.c + (None,) * (n - len(other.c))
        return Poly(tuple(_add(x, y) for x, y in zip(a, b))).trim()

    @_quiet
    def __neg__(self) -> "Poly":
        return Poly(tuple(None if x is None else -x for x in self.c))

    def __sub__(self, other: "Poly") -> "Poly":
        return self + (-other)

    @_quiet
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

    @_quiet
    def scale(self, factor: Coef) -> "Poly":
        return Poly(tuple(_mul(x, factor) for x in self.c)).trim()

    def shift(self, k: int) -> "Poly":
        """Multiply by s**k (k >= 0) or divide by s**-k, discarding the low coefficients."""
        if k >= 0:
            return Poly((None,) * k + self.c)
        return Poly(self.c[-k:])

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

    @_quiet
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
