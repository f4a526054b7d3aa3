"""The exact H2 kernel (issue 21, item 3) against references independent of the package.

References:

* an **exact rational** Lyapunov solve: the 6-state quarter car written out here from the seed's
  equations of motion (:func:`references.quarter_car_matrices`), every parameter taken as the
  exact binary fraction its float is, ``A P + P Aᵀ + B Bᵀ = 0`` solved in ``fractions.Fraction``
  (no rounding at all), ``C P Cᵀ`` rounded once at the end: the package must agree to 1e-12;
* ``scipy.linalg.solve_continuous_lyapunov`` of the same hand-written state space over a batch of
  random designs (the reference's own rounding is ~1e-13 here: agreement to 1e-10);
* for the designs that cannot be evaluated: which of them are unstable (an eigenvalue of the
  hand-written A with Re λ >= 0 → inf) and which cannot be computed (a NaN parameter, a zero mass,
  k3 = 0 → NaN) is decided here, from the matrices, not by the package.

The road level S_u = (2π n0)² Gd(n0) v is written here from ISO 8608 (class C: Gd(n0) = 256e-6 m³,
n0 = 0.1 cycles/m) at 20 m/s.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as la
from references import quarter_car_matrices

from mounttune.design.problem import QuarterCarProblem
from mounttune.design.study import parse_study
from mounttune.metrics.exact import exact_variance, h2_integral, h2_integrals
from mounttune.metrics.rms import rms
from mounttune.models.mounts import InerterParallel
from mounttune.models.quarter import preset
from mounttune.road.spectrum import RoadSpectrum

ROAD = RoadSpectrum.iso("C", 20.0)
LEVEL = 0.5 * (2.0 * math.pi * 0.1) ** 2 * 256e-6 * 20.0  # two-sided road-velocity density (ISO 8608)
OUTPUTS = ["contact_force", "body_accel", "suspension_travel", "motor_rattle"]
SEED = dict(m1=30.0, m2=330.0, c1=50.0)  # the seed-low suspended car's fixed parameters (seed Table I)


def _state_space(p: dict[str, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B (states x − x0 and ẋ, input ẋ0) and the output rows of OUTPUTS, written out here."""
    mats = quarter_car_matrices("suspended", **p)
    minv = np.linalg.inv(mats["M"])
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ mats["K"], -minv @ mats["C"]]])
    b = np.concatenate([-np.ones(3), (minv @ mats["C_in"])[:, 0]])[:, None]
    c = np.array([
        [p["k1"], 0, 0, 0, 0, 0],  # k1·(x1 − x0)
        a[4],  # ẍ2 (no direct term: no damper between body and road)
        [-1.0, 1.0, 0, 0, 0, 0],  # x2 − x1
        [-1.0, 0, 1.0, 0, 0, 0],  # x3 − x1
    ])
    return a, b, c


def _exact_lyapunov(p: dict[str, float]) -> list[float]:
    """``LEVEL · c P cᵀ`` per output row, P from ``A P + P Aᵀ + B Bᵀ = 0`` solved exactly in rationals."""
    fr = {k: Fraction(v) for k, v in p.items()}
    m = [fr["m1"], fr["m2"], fr["m3"]]
    kk = [[fr["k1"] + fr["k2"] + fr["k3"], -fr["k2"], -fr["k3"]], [-fr["k2"], fr["k2"], 0], [-fr["k3"], 0, fr["k3"]]]
    cc = [[fr["c1"] + fr["c2"] + fr["c3"], -fr["c2"], -fr["c3"]], [-fr["c2"], fr["c2"], 0], [-fr["c3"], 0, fr["c3"]]]
    n = 6
    a = [[Fraction(0)] * n for _ in range(n)]
    for i in range(3):
        a[i][3 + i] = Fraction(1)
        for j in range(3):
            a[3 + i][j] = -kk[i][j] / m[i]
            a[3 + i][3 + j] = -cc[i][j] / m[i]
    b = [Fraction(-1)] * 3 + [fr["c1"] / m[0], Fraction(0), Fraction(0)]
    # unknowns P_ij, i <= j; equation (i, j), i <= j: Σ_k A_ik P_kj + P_ik A_jk = −b_i b_j
    idx = {(i, j): len([1 for x in range(n) for y in range(x, n) if (x, y) < (i, j)]) for i in range(n) for j in range(i, n)}

    def var(i: int, j: int) -> int:
        return idx[(min(i, j), max(i, j))]

    size = len(idx)
    rows = []
    for (i, j), _ in sorted(idx.items(), key=lambda kv: kv[1]):
        row = [Fraction(0)] * (size + 1)
        for k in range(n):
            row[var(k, j)] += a[i][k]
            row[var(i, k)] += a[j][k]
        row[size] = -b[i] * b[j]
        rows.append(row)
    for col in range(size):  # Gauss–Jordan elimination, exact
        piv = next(r for r in range(col, size) if rows[r][col] != 0)
        rows[col], rows[piv] = rows[piv], rows[col]
        inv = 1 / rows[col][col]
        rows[col] = [x * inv for x in rows[col]]
        for r in range(size):
            if r != col and rows[r][col] != 0:
                f = rows[r][col]
                rows[r] = [x - f * y for x, y in zip(rows[r], rows[col])]
    pm = [[rows[var(i, j)][size] for j in range(n)] for i in range(n)]
    c_rows = [
        [fr["k1"], 0, 0, 0, 0, 0],
        a[4],
        [-1, 1, 0, 0, 0, 0],
        [-1, 0, 1, 0, 0, 0],
    ]
    level = Fraction(LEVEL)
    return [float(level * sum(Fraction(ci) * pm[i][j] * Fraction(cj) for i, ci in enumerate(c) for j, cj in enumerate(c))) for c in c_rows]


def _designs(n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    ranges = {"k1": (1.2e5, 4e5), "k2": (1e4, 4e4), "c2": (500.0, 4000.0), "m3": (10.0, 40.0), "k3": (5e3, 2e5), "c3": (50.0, 5000.0)}
    return {k: np.exp(rng.uniform(math.log(lo), math.log(hi), n)) for k, (lo, hi) in ranges.items()}


@pytest.mark.parametrize("change", [{}, {"k3": 5e3, "c3": 50.0}, {"k3": 2e5, "c3": 5000.0, "m3": 40.0}, {"k1": 4e5, "c2": 500.0, "k2": 4e4}])
def test_single_design_equals_the_exact_rational_lyapunov_solution(change: dict[str, float]) -> None:
    p = {"k1": 180000.0, "k2": 16000.0, "c2": 1496.0, "m3": 20.0, "k3": 32000.0, "c3": 1000.0} | change
    ref = _exact_lyapunov(SEED | p)
    got = exact_variance(preset("seed-low", "suspended", **p), ROAD, OUTPUTS)
    batch = exact_variance(preset("seed-low", "suspended", **{k: np.full(3, v) for k, v in p.items()}), ROAD, OUTPUTS)
    for name, r in zip(OUTPUTS, ref):
        assert float(got[name]) == pytest.approx(r, rel=1e-12), name
        np.testing.assert_allclose(batch[name], r, rtol=1e-12, err_msg=name)


def test_batch_with_bad_designs_against_scipy_lyapunov() -> None:
    """400 random designs with bad ones among them (chunks of 64: several chunks, each with good and
    bad designs): every good design equals its scipy Lyapunov value, each bad one is inf (unstable)
    or NaN (not computable) exactly as the hand-written matrices say, and nothing else changes."""
    d = _designs(400, seed=11)
    bad = {7: ("c3", -2000.0), 8: ("k2", -3000.0), 70: ("k3", math.nan), 71: ("c2", math.inf),
           150: ("k3", 0.0), 151: ("m3", 0.0), 230: ("c3", -50.0), 399: ("k1", math.nan)}
    for i, (k, v) in bad.items():
        d[k][i] = v
    got = exact_variance(preset("seed-low", "suspended", **d), ROAD, OUTPUTS, chunk=64)
    r = rms(preset("seed-low", "suspended", **d), ROAD, OUTPUTS, chunk=64)
    for i in range(400):
        p = SEED | {k: float(v[i]) for k, v in d.items()}
        if not all(math.isfinite(v) for v in p.values()) or p["k3"] == 0.0 or p["m3"] == 0.0:
            expected = "nan"  # a NaN or inf parameter, a singular K (k3 = 0) or M (m3 = 0)
        else:
            a, b, c = _state_space(p)
            if np.max(np.linalg.eigvals(a).real) >= 0.0:
                expected = "inf"
            else:
                gram = la.solve_continuous_lyapunov(a, -b @ b.T)
                expected = LEVEL * np.einsum("ij,jk,ik->i", c, gram, c)
        for j, name in enumerate(OUTPUTS):
            value = float(got[name][i])
            if isinstance(expected, str):
                assert (math.isnan(value) if expected == "nan" else value == math.inf), (i, name, value)
                assert i in bad
            else:
                assert value == pytest.approx(float(expected[j]), rel=1e-10), (i, name)
                assert float(r.values[name][i]) == pytest.approx(math.sqrt(float(expected[j])), rel=1e-10)


def test_batch_designs_equal_the_same_designs_alone() -> None:
    """A batch (chunked, with bad designs) gives each good design what it gets alone (the one-design
    path runs on Python floats, the batch on arrays: the same operations, the same result)."""
    d = _designs(50, seed=5)
    d["k3"][0] = math.nan
    d["c3"][1] = -3000.0
    batch = exact_variance(preset("seed-low", "suspended", **d), ROAD, OUTPUTS + ["body_accel_wk"], chunk=16)
    for i in (2, 17, 33, 49):
        one = exact_variance(preset("seed-low", "suspended", **{k: float(v[i]) for k, v in d.items()}), ROAD, OUTPUTS + ["body_accel_wk"])
        for name in OUTPUTS + ["body_accel_wk"]:
            assert float(batch[name][i]) == pytest.approx(float(one[name]), rel=1e-13), (i, name)
    assert np.isnan(batch["contact_force"][0]) and np.isposinf(batch["contact_force"][1])


def test_problem_evaluate_of_one_design_and_of_a_batch_agree() -> None:
    """QuarterCarProblem.evaluate with one row (the scalar path) and inside a batch (the array path)."""
    variables = {"k3": {"low": 5e3, "high": 2e5}, "c3": {"low": 50.0, "high": 5000.0}}
    prob = QuarterCarProblem(parse_study({"variables": variables, "objectives": ["contact_force", "body_accel"], "constraints": {}}))
    X = np.array([[32000.0, 1000.0], [20000.0, 400.0], [np.nan, 100.0], [30000.0, -900.0]])
    whole = prob.evaluate(X)
    for i in range(X.shape[0]):
        np.testing.assert_allclose(prob.evaluate(X[i : i + 1]).F, whole.F[i : i + 1], rtol=1e-13)
    p = SEED | {"k1": 180000.0, "k2": 16000.0, "c2": 1496.0, "m3": 20.0, "k3": 32000.0, "c3": 1000.0}
    ref = _exact_lyapunov(p)
    assert whole.F[0, 0] == pytest.approx(math.sqrt(ref[0]), rel=1e-12)
    assert whole.F[0, 1] == pytest.approx(math.sqrt(ref[1]), rel=1e-12)
    assert np.isinf(whole.F[2]).all() and np.isinf(whole.F[3]).all()  # NaN → inf for optimisers


def test_a_nan_first_design_does_not_decide_stationarity_of_parameter_outputs() -> None:
    """The mount force's terms carry k3 and c3 as coefficients: stationarity is the topology's, so a
    NaN k3 in the first design must leave the others finite (before issue 21 they were all inf)."""
    k3 = np.array([math.nan, 32000.0, 20000.0])
    got = exact_variance(preset("seed-low", "suspended", k3=k3), ROAD, ["mount_force"])["mount_force"]
    assert np.isnan(got[0])
    for i in (1, 2):
        assert got[i] == pytest.approx(float(exact_variance(preset("seed-low", "suspended", k3=k3[i]), ROAD, ["mount_force"])["mount_force"]), rel=1e-13)
        assert math.isfinite(got[i])


def test_inerter_mount_batch_against_scipy_lyapunov() -> None:
    """The same kernel on another topology (an inerter b3 in parallel: M gets b3 off the diagonal)."""
    b3 = np.array([0.5, 4.0, 12.0])
    car = preset("seed-low", "suspended").with_(mount=InerterParallel(4.0), b3=b3)
    got = exact_variance(car, ROAD, ["contact_force", "body_accel"])
    for i, b in enumerate(b3):
        p = SEED | {"k1": 180000.0, "k2": 16000.0, "c2": 1496.0, "m3": 20.0, "k3": 32000.0, "c3": 1000.0}
        mats = quarter_car_matrices("suspended", **p)
        m = mats["M"] + b * np.array([[1.0, 0, -1.0], [0, 0, 0], [-1.0, 0, 1.0]])  # b3·(ẍ1 − ẍ3) on both
        minv = np.linalg.inv(m)
        a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ mats["K"], -minv @ mats["C"]]])
        bb = np.concatenate([-np.ones(3), (minv @ mats["C_in"])[:, 0]])[:, None]
        gram = la.solve_continuous_lyapunov(a, -bb @ bb.T)
        c = np.array([[p["k1"], 0, 0, 0, 0, 0], a[4]])
        ref = LEVEL * np.einsum("ij,jk,ik->i", c, gram, c)
        assert got["contact_force"][i] == pytest.approx(ref[0], rel=1e-10)
        assert got["body_accel"][i] == pytest.approx(ref[1], rel=1e-10)


def test_shared_denominator_integrals_equal_one_at_a_time() -> None:
    """h2_integrals (one recursion of A for several B) against h2_integral and the closed forms
    1/(4ζω³) of 1/(s² + 2ζω s + ω²) and 1/(4ζω) of s/(s² + 2ζω s + ω²); a third-order A with poles
    seven decades apart against its partial fractions."""
    zeta, w = np.array([0.1, 0.3, 0.7]), np.array([2.0, 30.0, 1e3])
    den = [w**2, 2 * zeta * w, np.ones(3)]
    one, s = h2_integrals([[np.ones(3)], [None, np.ones(3)]], den)
    np.testing.assert_allclose(one, 1.0 / (4 * zeta * w**3), rtol=1e-13)
    np.testing.assert_allclose(s, 1.0 / (4 * zeta * w), rtol=1e-13)
    dense = np.stack(den, axis=-1)
    np.testing.assert_allclose(h2_integral(np.array([0.0, 1.0]), dense), s, rtol=1e-13)
    # a widely spread pole set: (s + 1e-3)(s + 1)(s + 1e4)·... its H2 norm of 1/A by partial fractions
    poles = np.array([-1e-3, -1.0, -1e4])
    coefs = np.poly(poles)[::-1]  # ascending
    residues = [1.0 / np.prod([p - q for q in poles if q != p]) for p in poles]
    ref = sum(-ri * rj / (pi + pj) for ri, pi in zip(residues, poles) for rj, pj in zip(residues, poles))
    assert float(h2_integral(np.array([1.0]), coefs)) == pytest.approx(ref, rel=1e-12)


def test_random_polynomials_with_bad_coefficients_follow_the_rules() -> None:
    """2400 random B/A of degrees 1–8 with 0, ±inf and NaN sprinkled over the coefficients, in one
    batch per degree: each integral is NaN, inf or finite by the rules of h2_integral decided here
    (finiteness, A's leading and constant coefficients, numpy's roots of A, B's direct term), and
    a finite one equals the Lyapunov value of A's companion realisation (scipy)."""
    rng = np.random.default_rng(7)
    specials = np.array([0.0, np.inf, -np.inf, np.nan])
    checked = {"nan": 0, "inf": 0, "finite": 0}
    for n in range(1, 9):
        den = rng.uniform(0.2, 5.0, (300, n + 1)) * np.where(rng.uniform(size=(300, n + 1)) < 0.1, -1.0, 1.0)
        num = rng.normal(size=(300, n + 1))
        num[:, n] = np.where(rng.uniform(size=300) < 0.8, 0.0, num[:, n])  # mostly strictly proper
        for arr, share in ((den, 0.04), (num, 0.03)):
            mask = rng.uniform(size=arr.shape) < share
            arr[mask] = rng.choice(specials, mask.sum())
        with np.errstate(all="ignore"):
            got = h2_integral(num, den)
        for i in range(300):
            d, b = den[i], num[i]
            if not (np.all(np.isfinite(d)) and d[-1] != 0 and d[0] != 0 and np.all(np.isfinite(b[:n]))):
                assert np.isnan(got[i]), (n, i)
                checked["nan"] += 1
                continue
            roots = np.roots(d[::-1])
            if -1e-6 * np.abs(roots).max() < roots.real.max() < 0:
                continue  # too close to the imaginary axis to decide numerically here
            if roots.real.max() >= 0 or b[n] != 0:  # on the axis (a zero coefficient) or beyond
                assert got[i] == np.inf, (n, i)
                checked["inf"] += 1
                continue
            a = np.zeros((n, n))  # companion form of the monic A: x' = a x + e_n u, y = c x
            a[:-1, 1:] = np.eye(n - 1)
            a[-1] = -d[:n] / d[n]
            bb = np.zeros((n, 1))
            bb[-1] = 1.0
            c = b[:n] / d[n]
            ref = float(c @ la.solve_continuous_lyapunov(a, -bb @ bb.T) @ c)
            assert got[i] == pytest.approx(ref, rel=1e-7, abs=1e-12 * abs(ref)), (n, i)
            checked["finite"] += 1
    assert min(checked.values()) > 100, checked  # every branch is exercised
