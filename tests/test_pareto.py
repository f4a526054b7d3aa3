"""Pareto tooling against brute force and closed forms."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from mounttune.optimize.pareto import (
    compare_baseline,
    default_reference_point,
    dominates,
    hypervolume,
    knee_point,
    non_dominated,
    nondominated_sort,
)


def brute_nd(F: np.ndarray) -> np.ndarray:
    """O(n²) reference: not dominated by any row, and the first of identical rows."""
    n = F.shape[0]
    keep = np.ones(n, dtype=bool)
    for i in range(n):
        if not np.all(np.isfinite(F[i])):
            keep[i] = False
            continue
        for j in range(n):
            if j != i and np.all(np.isfinite(F[j])):
                if dominates(F[j], F[i]) or (j < i and np.all(F[j] == F[i])):
                    keep[i] = False
                    break
    return keep


@pytest.mark.parametrize("m", [2, 3, 4])
def test_non_dominated_matches_brute_force(m: int) -> None:
    rng = np.random.default_rng(m)
    F = rng.integers(0, 6, size=(300, m)).astype(float)  # many ties and duplicates
    F[::37] = np.inf
    F[5, 0] = np.nan
    assert np.array_equal(non_dominated(F, block=64), brute_nd(F))


def test_non_dominated_continuous_2d_circle() -> None:
    # points on the unit quarter circle towards the origin are all non-dominated; interior ones not
    t = np.linspace(0, np.pi / 2, 50)
    front = np.c_[1 - np.cos(t), 1 - np.sin(t)]
    inner = front[1:-1] + 0.01
    mask = non_dominated(np.vstack([inner, front]))
    assert mask[inner.shape[0]:].all() and not mask[: inner.shape[0]].any()


def test_nondominated_sort_ranks() -> None:
    F = np.array([[1, 1], [2, 2], [3, 3], [1, 1], [0, 5], [np.inf, 0]])
    assert nondominated_sort(F).tolist() == [0, 1, 2, 0, 0, -1]


def test_hypervolume_2d_closed_form() -> None:
    # staircase (1,3), (2,2), (3,1) with reference (4,4): 3·1 + 2·1 + 1·1 = 6 (by hand)
    F = np.array([[1, 3], [2, 2], [3, 1], [3.5, 3.5], [5, 0]])
    assert hypervolume(F, [4, 4]) == pytest.approx(6.0, rel=1e-15)
    assert hypervolume(np.array([[1.0, 1.0]]), [3, 2]) == pytest.approx(2.0, rel=1e-15)
    assert hypervolume(np.array([[5.0, 5.0]]), [3, 2]) == 0.0


def _hv_inclusion_exclusion(P: np.ndarray, ref: np.ndarray) -> float:
    """Independent exact reference: volume of the union of boxes by inclusion–exclusion."""
    total = 0.0
    n = P.shape[0]
    for k in range(1, n + 1):
        for sub in itertools.combinations(range(n), k):
            corner = P[list(sub)].max(axis=0)
            total += (-1) ** (k + 1) * np.prod(np.clip(ref - corner, 0, None))
    return total


@pytest.mark.parametrize("m", [3, 4])
def test_hypervolume_nd_matches_inclusion_exclusion(m: int) -> None:
    rng = np.random.default_rng(10 + m)
    P = rng.random((9, m))
    ref = np.ones(m) * 1.1
    # rounding only: both are sums of a few hundred products of O(1) numbers
    assert hypervolume(P, ref) == pytest.approx(_hv_inclusion_exclusion(P, ref), rel=1e-12)


def test_hypervolume_3d_reduces_to_2d_on_a_slab() -> None:
    P2 = np.array([[1, 3], [2, 2], [3, 1]], dtype=float)
    P3 = np.c_[P2, np.zeros(3)]
    assert hypervolume(P3, [4, 4, 2]) == pytest.approx(2 * hypervolume(P2, [4, 4]), rel=1e-14)


def test_knee_point_of_an_l_shaped_front() -> None:
    # an L-shaped front: the corner (0.1, 0.1) is obviously the knee
    F = np.array([[0, 1], [0.05, 0.5], [0.1, 0.1], [0.5, 0.05], [1, 0]])
    assert knee_point(F) == 2
    assert knee_point(np.full((2, 2), np.inf)) == -1


def test_default_reference_point() -> None:
    F = np.array([[1, 4], [3, 2], [np.inf, 0]])
    assert default_reference_point(F, 0.1).tolist() == pytest.approx([3.2, 4.2])


def test_default_reference_point_uses_each_objectives_own_spread() -> None:
    # Objective 1 spans 0…100, objective 2 spans 5.000…5.010 (spreads 100 and 0.01, by hand).
    # Nadir (100, 5.01) pushed out by margin × own spread: (100 + 0.1·100, 5.01 + 0.1·0.01)
    # = (110, 5.011). A single global spread would give (110, 15.01); swapped spreads
    # (100.001, 15.01).
    F = np.array([[0.0, 5.01], [50.0, 5.005], [100.0, 5.0], [np.nan, 0.0]])
    ref = default_reference_point(F, 0.1)
    assert ref[0] == pytest.approx(110.0, rel=1e-14)
    assert ref[1] == pytest.approx(5.011, rel=1e-14)
    assert default_reference_point(F, 0.5).tolist() == pytest.approx([150.0, 5.015], rel=1e-14)
    # every finite design then counts towards the hypervolume: the sweep by hand, sorted by f1,
    # (110 − 0)(5.011 − 5.01) + (110 − 50)(5.01 − 5.005) + (110 − 100)(5.005 − 5.0) = 0.46
    assert hypervolume(F, ref) == pytest.approx(0.11 + 0.3 + 0.05, rel=1e-9)


@pytest.mark.parametrize(
    "F, expected",
    [
        # objective 2 has no spread: pushed out by margin × |nadir| = 0.1·3 (objective 1: 2 + 0.1·1)
        ([[1.0, 3.0], [2.0, 3.0]], [2.1, 3.3]),
        # the same with a negative nadir: −3 + 0.1·|−3| = −2.7 (outwards, towards +∞)
        ([[1.0, -3.0], [2.0, -3.0]], [2.1, -2.7]),
        # one design: neither objective has a spread, (4 + 0.4, −2 + 0.2)
        ([[4.0, -2.0]], [4.4, -1.8]),
    ],
)
def test_default_reference_point_with_a_zero_spread_objective(F: list, expected: list) -> None:
    ref = default_reference_point(np.array(F), 0.1)
    assert ref.tolist() == pytest.approx(expected, rel=1e-14)
    assert np.all(ref > np.max(F, axis=0))  # strictly beyond the nadir: every design counts


def test_compare_baseline_improvement() -> None:
    F = np.array([[1.0, 10.0], [2.0, 5.0], [4.0, 4.0]])
    cmp = compare_baseline(F, [3.0, 8.0], knee=1)
    assert cmp.dominating.tolist() == [1]
    # design (2, 5) against (3, 8): (3−2)/3 = 33.3 %, (8−5)/8 = 37.5 %
    assert cmp.improvement_pct == pytest.approx([100 / 3, 37.5])
    assert cmp.knee_improvement_pct == pytest.approx([100 / 3, 37.5])
    none = compare_baseline(F, [0.5, 1.0])
    assert not none.dominated and np.isnan(none.improvement_pct).all()
