"""The exact H2 integral (Åström's recursion) against independent references."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la
import scipy.signal as sg

from mounttune.metrics.exact import h2_integral
from mounttune.models.polynomials import Poly, determinant


def _random_stable(rng: np.random.Generator, n: int) -> np.ndarray:
    roots: list[complex] = []
    while len(roots) < n:
        if n - len(roots) >= 2 and rng.random() < 0.6:
            wn, z = 10 ** rng.uniform(-1, 2), rng.uniform(0.05, 1.5)
            roots += list(np.roots([1.0, 2 * z * wn, wn**2]))
        else:
            roots.append(-(10 ** rng.uniform(-1, 2)))
    return np.real(np.poly(roots))  # descending


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6, 8])
def test_h2_matches_scipy_lyapunov(n: int) -> None:
    """Reference: scipy's Bartels–Stewart Lyapunov solution on a controllable realisation."""
    rng = np.random.default_rng(n)
    for _ in range(10):
        den = _random_stable(rng, n)
        num = rng.normal(size=n)
        a, b, c, d = sg.tf2ss(num, den)
        p = la.solve_continuous_lyapunov(a, -b @ b.T)
        ref = float((c @ p @ c.T)[0, 0])
        got = float(h2_integral(num[::-1], den[::-1]))
        assert got == pytest.approx(ref, rel=1e-9)


def test_first_and_second_order_closed_forms() -> None:
    """(1/2π)∫ b²/(a0²ω²+a1²) dω = b²/(2 a0 a1); for 1/(s²+2ζωn s+ωn²): 1/(4ζωn³)."""
    assert h2_integral(np.array([3.0]), np.array([2.0, 5.0])) == pytest.approx(9.0 / (2 * 5.0 * 2.0), rel=1e-14)
    z, wn = 0.2, 7.0
    assert h2_integral(np.array([1.0]), np.array([wn**2, 2 * z * wn, 1.0])) == pytest.approx(1 / (4 * z * wn**3), rel=1e-13)


def test_batch_is_elementwise_and_flags_bad_designs() -> None:
    """A batch gives the same values as one-by-one; unstable → inf, NaN → NaN, only for that design."""
    dens = np.array([[2.0, 3.0, 1.0], [2.0, -3.0, 1.0], [np.nan, 3.0, 1.0], [4.0, 1.0, 2.0]])
    nums = np.array([[1.0, 0.5]] * 4)
    batch = h2_integral(nums, dens)
    assert batch[0] == pytest.approx(float(h2_integral(nums[0], dens[0])), rel=1e-15)
    assert batch[3] == pytest.approx(float(h2_integral(nums[3], dens[3])), rel=1e-15)
    assert np.isinf(batch[1]) and np.isnan(batch[2])


def test_direct_term_is_infinite_unless_it_vanishes() -> None:
    den = np.array([1.0, 1.0])
    assert np.isinf(h2_integral(np.array([0.0, 1.0]), den))  # s/(s+1): D = 1
    assert np.isfinite(h2_integral(np.array([1.0, 0.0]), den))  # explicit zero leading coefficient


def test_polynomial_determinant_matches_numeric() -> None:
    rng = np.random.default_rng(1)
    z = [[Poly(tuple(rng.normal(size=3))) for _ in range(3)] for _ in range(3)]
    det = determinant(z)
    for s in (0.3 + 1.2j, -2.0 + 0.1j):
        numeric = np.linalg.det(np.array([[p(s) for p in row] for row in z]))
        assert det(s) == pytest.approx(numeric, rel=1e-12)


def test_structural_zeros_are_tracked() -> None:
    p = Poly((None, 2.0)) * Poly((None, None, 3.0))
    assert p.c[:3] == (None, None, None) and p.degree == 3
    assert (Poly((1.0,)) - Poly((1.0,))).c == (0.0,)  # numeric, not structural, cancellation
