"""The H2 limit of an actively controlled quarter car: full-state-feedback LQ under variance bounds.

The motor mount k3/c3 of the suspended motor is one particular linear state feedback: its force on
the motor, ``k3(x1 − x3) + c3(ẋ1 − ẋ3)``, is ``−K x`` for a fixed gain K on the car's states. The
best *any* linear state feedback can do — an actuator between motor and hub (and, as a second
limit, also one between wheel and body) — is therefore a lower bound on every passive mount, and it
is an LQ problem:

* plant ``ẋ = A x + B_w w + B_u f`` with the states of :mod:`mounttune.models.network`
  (``x = [q − 1·x0, q̇]``: every mass relative to the road, absolute velocities), road velocity
  ``w`` white (two-sided density S_u/2, :mod:`mounttune.road.spectrum`), actuator forces ``f``;
* outputs ``y = C x + D_u f`` (the quarter car's own outputs, written from the same
  :class:`~mounttune.models.network.Output` terms; those with a direct road-velocity path, such as
  ``wheel_accel`` through c1, have infinite variance and are refused);
* under ``f = −K x`` the closed-loop covariance solves the Lyapunov equation
  ``A_K P + P A_Kᵀ + B_w B_wᵀ = 0`` and ``var(y) = (S_u/2)·c_K P c_Kᵀ`` — exact;
* for output weights W the gain minimising ``Σ W var`` is the LQR gain of the algebraic Riccati
  equation with ``Q = CᵀWC, N = CᵀWD_u, R = D_uᵀWD_u`` (scipy.linalg.solve_continuous_are).

The objectives do not depend on the motor force directly (R = 0): the plain problem is singular and
its infimum needs unbounded actuator travel and force. The limit is therefore computed *under
variance bounds* — the study's rattle-space, travel and road-holding constraints, and a bound on each
actuator's RMS force (a budget in N) — by their Lagrange multipliers: the dual function
``g(λ) = min_K [Σ w var + Σ λ_c (var_c/b_c − 1)]`` is evaluated by one Riccati solve, it is concave,
and its gradient is ``var_c/b_c − 1``; a projected Newton ascent finds λ* with each bound met
(``var_c = b_c``) or its multiplier zero. State-feedback H2 with variance bounds is a convex program
(an SDP in ``X = P, Y = K P``) that satisfies Slater's condition when a stabilising feedback meets
the bounds strictly, so there is no duality gap: the Riccati gain at λ* is the constrained optimum.
:func:`lmi_limit` solves the same program as an SDP in cvxpy, as an independent check.

An actuator may instead carry a fixed penalty ρ on its mean-square force (``penalty``); the result
then is the best trade-off *including* that cost, not a bound on passive mounts of any force.

The static load of the motor (m3·g) is not part of this linear problem: the limit assumes a static
support that carries it without adding dynamic stiffness (a level-controlled or very soft spring).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..models.network import Output
from ..models.quarter import QuarterCar
from ..road.spectrum import RoadSpectrum
from .comfort import WK_OUTPUT, WK_SOURCE

__all__ = [
    "ACTUATORS",
    "care",
    "closed_loop_variances",
    "dual_hessian",
    "ConstrainedLQ",
    "LQPlant",
    "lmi_limit",
    "lq_gain",
    "lyapunov",
    "passive_mount_gain",
    "plant",
    "solve_constrained",
]

Array = NDArray[np.float64]

# actuator name -> (coordinate the force pushes up, coordinate it pushes down)
ACTUATORS: dict[str, tuple[str, str]] = {
    "mount": ("x3", "x1"),  # between motor and hub: + on the motor, − on the wheel
    "suspension": ("x2", "x1"),  # between body and wheel: + on the body, − on the wheel
}
FORCE_OUTPUT = {"mount": "actuator_force_mount", "suspension": "actuator_force_suspension"}


@dataclass(frozen=True)
class LQPlant:
    """A quarter car with actuator forces as inputs, and its outputs (see the module docstring).

    Attributes
    ----------
    A, Bw, Bu : arrays (n, n), (n, 1), (n, a)
        Dynamics; ``w`` is the road velocity (m/s), ``f`` the actuator forces (N).
    C, Du : dict of arrays (n,), (a,)
        Per output name: ``y = C[name]·x + Du[name]·f`` (SI units).
    actuators : tuple of str
        Actuator names, in the order of the columns of ``Bu`` (keys of :data:`ACTUATORS`).
    states : tuple of str
        State names (Wk filter states last, when ``body_accel_wk`` is an output).
    car : QuarterCar
        The car (its k3/c3, and k2/c2, stay in the plant as passive parallel elements).
    """

    A: Array
    Bw: Array
    Bu: Array
    C: dict[str, Array]
    Du: dict[str, Array]
    actuators: tuple[str, ...]
    states: tuple[str, ...]
    car: QuarterCar

    @property
    def outputs(self) -> tuple[str, ...]:
        return tuple(self.C)


def _scalar(v: object) -> float:
    a = np.asarray(v, dtype=float)
    if a.size != 1:
        raise InputError("car", "a batch of designs", "be a single design for the LQ limit")
    return float(a.ravel()[0])


def plant(car: QuarterCar, actuators: Sequence[str] = ("mount",), outputs: Sequence[str] | None = None) -> LQPlant:
    """The LQ plant of one quarter car with the given actuators.

    Parameters
    ----------
    car : QuarterCar
        A single design. Its passive links stay in the plant; set ``k3 = c3 = 0`` to let the mount
        actuator be the whole mount (any gain is reachable either way, as the feedback may cancel
        them; only the actuator's force, and so its budget, differs).
    actuators : sequence of str
        ``"mount"`` (suspended motor only) and/or ``"suspension"``.
    outputs : sequence of str, optional
        Output names (default every finite-variance output of the car, the actuator forces and
        ``body_accel_wk``).

    Returns
    -------
    LQPlant
    """
    acts = tuple(actuators)
    for a in acts:
        if a not in ACTUATORS:
            raise InputError("actuator", a, "be one of " + ", ".join(ACTUATORS))
    if "mount" in acts and car.motor != "suspended":
        raise InputError("actuator", "mount", "be used with the suspended motor only")
    if not acts:
        raise InputError("actuators", acts, "name at least one actuator")
    if getattr(car, "mount", None) is not None:
        raise InputError("car.mount", car.mount.layout, "be the Kelvin–Voigt k3/c3 mount in an LQ plant (an actuator replaces the mount: "
                         "build the plant from the car without its layout)")
    scalar_car = car.with_(**{k: _scalar(v) for k, v in car.params().items()})
    net = scalar_car.network()
    mats = net.matrices()
    names = net.names
    n = len(names)
    M, Cm, K, C_in = mats["M"], mats["C"], mats["K"], mats["C_in"]
    # every mass follows the road statically (G = 1): K·1 = K_in holds for the quarter car
    if not np.allclose(K @ np.ones(n), mats["K_in"][:, 0], rtol=1e-12, atol=1e-9 * np.abs(K).max()):
        raise InputError("car", car.motor, "be a chain of masses on the road (quasi-static gain 1)")
    minv = np.linalg.inv(M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -minv @ K
    A[n:, n:] = -minv @ Cm
    Bw = np.zeros((2 * n, 1))
    Bw[:n, 0] = -1.0
    Bw[n:, 0] = (minv @ C_in)[:, 0]
    idx = {q: i for i, q in enumerate(names)}
    Bu = np.zeros((2 * n, len(acts)))
    for j, a in enumerate(acts):
        up, down = ACTUATORS[a]
        e = np.zeros(n)
        e[idx[up]] += 1.0
        e[idx[down]] -= 1.0
        Bu[n:, j] = minv @ e

    outs = {o.name: o for o in scalar_car.outputs(net)}
    wanted = list(outputs) if outputs is not None else None
    C: dict[str, Array] = {}
    Du: dict[str, Array] = {}
    Dw: dict[str, float] = {}
    for name, out in outs.items():
        c, du, dw, static = _output_row(out, idx, n, A, Bw, Bu)
        if static != 0.0:
            continue  # an absolute displacement: infinite variance under white road velocity
        C[name], Du[name], Dw[name] = c, du, dw
    for j, a in enumerate(acts):
        C[FORCE_OUTPUT[a]] = np.zeros(2 * n)
        Du[FORCE_OUTPUT[a]] = np.eye(len(acts))[j]
        Dw[FORCE_OUTPUT[a]] = 0.0
        if a == "mount" and "mount_force" in Du:
            Du["mount_force"] = Du["mount_force"] + np.eye(len(acts))[j]
        if a == "suspension" and "body_force" in Du:
            Du["body_force"] = Du["body_force"] + np.eye(len(acts))[j]
    states = tuple(f"{q}-road" for q in names) + tuple(f"d{q}/dt" for q in names)
    finite = {k for k, v in Dw.items() if v == 0.0}
    if wanted is None:
        wanted = sorted(finite) + [WK_OUTPUT]
    for name in wanted:
        src = WK_SOURCE if name == WK_OUTPUT else name
        if src not in C:
            raise InputError("output", name, "be an output of the " + car.motor + " car (" + ", ".join(sorted(C)) + ")")
        if src not in finite:
            raise InputError("output", name, "have finite variance under white road velocity (it has a direct road-velocity term)")
    if WK_OUTPUT in wanted:
        A, Bw, Bu, cwk = _append_wk(A, Bw, Bu, C[WK_SOURCE], Du[WK_SOURCE])
        pad = A.shape[0] - 2 * n
        C = {k: np.concatenate([v, np.zeros(pad)]) for k, v in C.items()}
        C[WK_OUTPUT] = cwk
        Du[WK_OUTPUT] = np.zeros(len(acts))
        states = states + tuple(f"wk{i}" for i in range(pad))
    keep = set(wanted) | {FORCE_OUTPUT[a] for a in acts}
    C = {k: v for k, v in C.items() if k in keep}
    Du = {k: Du[k] for k in C}
    return LQPlant(A, Bw, Bu, C, Du, acts, states, scalar_car)


def _output_row(
    out: Output, idx: Mapping[str, int], n: int, A: Array, Bw: Array, Bu: Array
) -> tuple[Array, Array, float, float]:
    """``(c, du, dw, static)`` of ``y = c·x + du·f + dw·w + static·x0`` for an output's terms."""
    c = np.zeros(2 * n)
    du = np.zeros(Bu.shape[1])
    dw = 0.0
    static = 0.0
    for term in out.terms:
        coef = float(np.asarray(term.coef, dtype=float).ravel()[0])
        t = np.zeros(n)
        e = 0.0
        for key, v in term.point.items():
            if key in idx:
                t[idx[key]] += v
            else:
                e += v  # the road
        if term.order == 0:  # Σ t q + e x0 = Σ t (q − x0) + (Σ t + e) x0
            c[:n] += coef * t
            static += coef * (t.sum() + e)
        elif term.order == 1:  # Σ t q̇ + e ẋ0
            c[n:] += coef * t
            dw += coef * e
        elif term.order == 2:
            if e != 0.0:
                raise InputError("output", out.name, "not contain the road acceleration")
            c += coef * (t @ A[n:, :])
            du += coef * (t @ Bu[n:, :])
            dw += coef * float(t @ Bw[n:, 0])
        else:
            raise InputError("output", out.name, "have derivative order ≤ 2")
    return c, du, dw, (0.0 if abs(static) < 1e-12 * max(1.0, abs(coef)) else static)


def _biquad(num: Sequence[float], den: Sequence[float]) -> tuple[Array, Array, Array, float]:
    """Controllable-form realisation of ``num(s)/den(s)`` (ascending coefficients, degree ≤ 2)."""
    a0, a1, a2 = (list(den) + [0.0] * 3)[:3]
    b0, b1, b2 = (list(num) + [0.0] * 3)[:3]
    a0, a1, b0, b1, b2 = a0 / a2, a1 / a2, b0 / a2, b1 / a2, b2 / a2
    d = b2
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    B = np.array([0.0, 1.0])
    C = np.array([b0 - d * a0, b1 - d * a1])
    return A, B, C, d


def _append_wk(A: Array, Bw: Array, Bu: Array, ca: Array, da: Array) -> tuple[Array, Array, Array, Array]:
    """Append the ISO 2631-1 Wk filter (four second-order sections in cascade) to the body
    acceleration ``ca·x + da·f``; returns the augmented A, Bw, Bu and the weighted output's row."""
    from . import comfort as cf

    w = [2.0 * math.pi * f for f in (cf._F1, cf._F2, cf._F3, cf._F4, cf._F5, cf._F6)]
    sections = [  # ascending coefficients; product = wk_polynomials()
        ((0.0, 0.0, 1.0), (w[0] ** 2, w[0] / cf._Q1, 1.0)),
        ((w[1] ** 2,), (w[1] ** 2, w[1] / cf._Q1, 1.0)),
        ((1.0, 1.0 / w[2]), (1.0, 1.0 / (cf._Q4 * w[3]), 1.0 / w[3] ** 2)),
        ((w[4] ** 2, w[4] / cf._Q5, 1.0), (w[5] ** 2, w[5] / cf._Q6, 1.0)),
    ]
    # the signal entering each section is sig_x·x + sig_f·f over the states so far; a section's
    # output is c_s·x_s + d_s·(its input)
    Aaug, Bwa, Bua = A, Bw, Bu
    sig_x, sig_f = ca.copy(), da.copy()
    for num, den in sections:
        As, Bs, Cs, ds = _biquad(num, den)
        m = Aaug.shape[0]
        Anew = np.zeros((m + 2, m + 2))
        Anew[:m, :m] = Aaug
        Anew[m:, :m] = np.outer(Bs, sig_x)
        Anew[m:, m:] = As
        Bwn = np.vstack([Bwa, np.zeros((2, 1))])
        Bun = np.vstack([Bua, np.outer(Bs, sig_f)])
        Aaug, Bwa, Bua = Anew, Bwn, Bun
        sig_x = np.concatenate([ds * sig_x, Cs])
        sig_f = ds * sig_f
    # the cascade is the product of wk_polynomials() (the tests compare the two frequency responses)
    if np.any(np.abs(sig_f) > 0):
        raise InputError("output", WK_OUTPUT, "be strictly proper in the actuator force")
    return Aaug, Bwa, Bua, sig_x


# ----- closed loop and LQR ---------------------------------------------------------------------
def closed_loop_variances(p: LQPlant, K: Array, spectrum: RoadSpectrum, names: Sequence[str] | None = None) -> dict[str, float]:
    """Exact variances (SI units²) of outputs under ``f = −K x`` on white road velocity.

    ``inf`` for every output if ``A − Bu K`` is not Hurwitz. Lyapunov solve
    ``A_K P + P A_Kᵀ + B_w B_wᵀ = 0``; ``var = (S_u/2)·c_K P c_Kᵀ`` with ``c_K = C − Du K``.
    """
    names = list(names) if names is not None else list(p.C)
    K = np.atleast_2d(np.asarray(K, dtype=float))
    Acl = p.A - p.Bu @ K
    if np.max(np.linalg.eigvals(Acl).real) >= 0:
        return {k: float("inf") for k in names}
    P = lyapunov(Acl, -p.Bw @ p.Bw.T)
    level = 0.5 * spectrum.white_velocity_psd
    out = {}
    for k in names:
        ck = p.C[k] - p.Du[k] @ K
        out[k] = float(level * ck @ P @ ck)
    return out


def lyapunov(A: Array, Q: Array) -> Array:
    """The solution X of ``A X + X Aᵀ = Q`` (scipy's ``solve_continuous_lyapunov`` convention).

    For the LQ plants' few states (n ≤ 8: the quarter car's 6) the n²-unknown linear system
    ``(A ⊗ I + I ⊗ A) vec X = vec Q`` by one LU (numpy), about half the time of scipy's Bartels–Stewart
    at n = 6, whose fixed cost is much of a limit front's run time; from n = 10 the 100 × 100 LU
    costs more (OpenBLAS goes multi-threaded), so larger n use scipy's. Both are exact to rounding
    for a stable A (the tests compare the two); the result is symmetrised for a symmetric Q.
    """
    n = A.shape[0]
    if n > KRONECKER_MAX_STATES:
        import scipy.linalg as sla  # in the functions that use it: a 0.3 s import (start-up)

        X = sla.solve_continuous_lyapunov(A, Q)
    else:
        X = np.linalg.solve(_kronecker_sum(A), Q.reshape(-1)).reshape(n, n)
    return 0.5 * (X + X.T) if np.array_equal(Q, Q.T) else X


KRONECKER_MAX_STATES = 8  # up to this many states a Lyapunov equation is one Kronecker LU (see lyapunov)


def _kronecker_sum(A: Array) -> Array:
    """``A ⊗ I + I ⊗ A`` (n² × n²): ``X ↦ A X + X Aᵀ`` on row-major vec X; its transpose is that of Aᵀ.
    Built by broadcasting, without np.kron's generality (a tenth of its cost at this size)."""
    n = A.shape[0]
    eye = np.eye(n)
    return (A[:, None, :, None] * eye[None, :, None, :] + eye[:, None, :, None] * A[None, :, None, :]).reshape(n * n, n * n)


def lq_gain(p: LQPlant, weights: Mapping[str, float], penalty: Sequence[float] | Array | None = None) -> tuple[Array, float]:
    """LQR gain K (a, n) minimising ``Σ weights[y]·E[y²] + Σ penalty_i E[f_i²]`` (unit white w).

    Returns ``(K, J)`` with J the optimal cost per unit two-sided road-velocity density,
    ``J = B_wᵀ X B_w`` (X the Riccati solution). Raises ``numpy.linalg.LinAlgError`` when R is
    singular or the Riccati equation has no stabilising solution.
    """
    nx, na = p.Bu.shape
    Q = np.zeros((nx, nx))
    N = np.zeros((nx, na))
    R = np.diag(np.asarray(penalty, dtype=float)) if penalty is not None else np.zeros((na, na))
    for k, w in weights.items():
        if w == 0.0:
            continue
        c, d = p.C[k], p.Du[k]
        Q += w * np.outer(c, c)
        N += w * np.outer(c, d)
        R += w * np.outer(d, d)
    Q = 0.5 * (Q + Q.T)
    R = 0.5 * (R + R.T)
    if np.min(np.linalg.eigvalsh(R)) <= 0:
        raise np.linalg.LinAlgError("R is singular: the LQ problem is cheap control")
    X, K = care(p.A, p.Bu, Q, R, N)
    return K, float((p.Bw.T @ X @ p.Bw)[0, 0])


def dual_hessian(p: LQPlant, K: Array, weights: Mapping[str, float], penalty: Array, bounded: Sequence[str],
                 bounds: Array, level: float) -> Array:
    """``H[i, j] = ∂(var_i/b_i)/∂λ_j`` for the bounded outputs, the LQ dual's Hessian (exact).

    ``K`` is the LQ gain of ``weights`` and ``penalty`` (both already at the road level, as
    :func:`lq_gain` takes them); the multiplier λ_j adds ``level/b_j`` to output j's weight. With
    ``A_K = A − B K`` and ``c_jK = C_j − D_j K`` (envelope: the terms in dK of the Riccati equation
    cancel at the optimum):

    - ``A_Kᵀ dX + dX A_K + (level/b_j) c_jKᵀ c_jK = 0`` (the Riccati solution's sensitivity),
    - ``dK = R⁻¹ (Bᵀ dX + (level/b_j) D_jᵀ c_jK)``,
    - ``A_K dP + dP A_Kᵀ = B dK P + P dKᵀ Bᵀ`` (the closed-loop Gramian's, ``A_K P + P A_Kᵀ + B_w B_wᵀ = 0``),
    - ``∂var_i = level·(c_iK dP c_iKᵀ − 2 D_i dK P c_iKᵀ)``.

    Two Lyapunov solves per bound instead of one Riccati solve per bound for a forward difference;
    the tests compare it with a central difference of the variances.
    """
    nx, na = p.Bu.shape
    R = np.diag(np.asarray(penalty, dtype=float)) if len(penalty) else np.zeros((na, na))
    for k, w in weights.items():
        if w != 0.0:
            R = R + w * np.outer(p.Du[k], p.Du[k])
    Rinv = np.linalg.inv(0.5 * (R + R.T))
    Acl = p.A - p.Bu @ K
    m = len(bounded)
    op = _kronecker_sum(Acl) if nx <= KRONECKER_MAX_STATES else None  # A_K's operator once; A_Kᵀ's is its transpose

    def solve(transposed: bool, rhs: Array) -> Array:
        """``A X + X Aᵀ = Q`` for each Q of ``rhs`` (m, nx, nx), A = A_K (or A_Kᵀ when ``transposed``)."""
        if op is None:  # scipy's Bartels–Stewart, one equation at a time (see lyapunov)
            return np.stack([lyapunov(Acl.T if transposed else Acl, q) for q in rhs])
        o = op.T if transposed else op
        return np.asarray(np.linalg.solve(o, rhs.reshape(len(rhs), -1).T).T.reshape(rhs.shape), dtype=np.float64)

    P = solve(False, (-p.Bw @ p.Bw.T)[None])[0]
    P = 0.5 * (P + P.T)
    cK = np.array([p.C[k] - p.Du[k] @ K for k in bounded])  # (m, nx)
    Du = np.array([p.Du[k] for k in bounded])  # (m, na)
    s = level / np.asarray(bounds, dtype=float)  # (m,)
    dX = solve(True, -s[:, None, None] * (cK[:, :, None] * cK[:, None, :]))  # (m, nx, nx), one per λ_j
    dK = Rinv @ (p.Bu.T @ dX + s[:, None, None] * (Du[:, :, None] * cK[:, None, :]))  # (m, na, nx)
    S = p.Bu @ dK @ P
    dP = solve(False, S + S.transpose(0, 2, 1))  # (m, nx, nx)
    # ∂var_i/∂λ_j = level·(c_iK dP_j c_iKᵀ − 2 D_i dK_j P c_iKᵀ)
    quad = np.einsum("ia,jab,ib->ij", cK, dP, cK)
    cross = np.einsum("ic,jca,ab,ib->ij", Du, dK, P, cK)
    return np.asarray(level * (quad - 2.0 * cross) / np.asarray(bounds, dtype=float)[:, None], dtype=np.float64)


def care(A: Array, B: Array, Q: Array, R: Array, N: Array, refine: int = 2) -> tuple[Array, Array]:
    """Stabilising solution X of ``AᵀX + XA − (XB + N)R⁻¹(BᵀX + Nᵀ) + Q = 0`` and ``K = R⁻¹(BᵀX + Nᵀ)``.

    The ordered real Schur form of the Hamiltonian (stable invariant subspace, after a diagonal
    state scaling that balances A), then ``refine`` Newton–Kleinman steps, each a
    closed-loop Lyapunov solve. The tests compare it with ``scipy.linalg.solve_continuous_are``
    (same equation, another algorithm); it is used here because, for these small matrices, scipy's
    is dominated by thread start-up in its triangular solves (about 15 ms against 1 ms).
    Raises ``numpy.linalg.LinAlgError`` if there is no stabilising solution.
    """
    import scipy.linalg as sla

    n = A.shape[0]
    # diagonal similarity x = D x̃ balancing A (LAPACK gebal, powers of 2, no permutation)
    _, (d, _perm) = sla.matrix_balance(A, permute=False, separate=True)
    As = (A * d[None, :]) / d[:, None]
    Bs = B / d[:, None]
    Qs = Q * np.outer(d, d)
    Ns = N * d[:, None]
    Rinv = np.linalg.inv(R)
    A_ = As - Bs @ Rinv @ Ns.T
    Q_ = Qs - Ns @ Rinv @ Ns.T
    H = np.block([[A_, -Bs @ Rinv @ Bs.T], [-0.5 * (Q_ + Q_.T), -A_.T]])
    T, U, sdim = sla.schur(H, output="real", sort="lhp")
    if sdim != n:
        raise np.linalg.LinAlgError("the Hamiltonian has eigenvalues on the imaginary axis: no stabilising solution")
    U11, U21 = U[:n, :n], U[n:, :n]
    Xs = np.linalg.solve(U11.T, U21.T).T
    Xs = 0.5 * (Xs + Xs.T)
    X = Xs / np.outer(d, d)  # back to the original states: X = D⁻ᵀ X̃ D⁻¹
    K = Rinv @ (B.T @ X + N.T)
    for _ in range(refine):
        Ak = A - B @ K
        if np.max(np.linalg.eigvals(Ak).real) >= 0:
            raise np.linalg.LinAlgError("no stabilising Riccati solution")
        Qk = Q - N @ K - K.T @ N.T + K.T @ R @ K
        X = lyapunov(Ak.T, -0.5 * (Qk + Qk.T))
        X = 0.5 * (X + X.T)
        K = Rinv @ (B.T @ X + N.T)
    return X, K


def passive_mount_gain(p: LQPlant, k3: float, c3: float) -> Array:
    """The gain K with ``−K x`` = the Kelvin–Voigt mount force k3(x1 − x3) + c3(ẋ1 − ẋ3) on the motor
    (the mount actuator; any other actuator's row is zero)."""
    names = [s for s in p.states if s.endswith("-road")]
    n = len(names)
    i1, i3 = names.index("x1-road"), names.index("x3-road")
    K = np.zeros((len(p.actuators), p.A.shape[0]))
    j = p.actuators.index("mount")
    K[j, i1], K[j, i3] = -k3, k3
    K[j, n + i1], K[j, n + i3] = -c3, c3
    return K


# ----- the limit under variance bounds -----------------------------------------------------------
@dataclass(frozen=True)
class ConstrainedLQ:
    """The result of :func:`solve_constrained` (SI units).

    Attributes
    ----------
    K : array (a, n)
        The optimal gain.
    variances : dict
        Every output's exact variance under ``f = −K x`` (closed-loop Lyapunov).
    multipliers : dict
        λ per bound (dimensionless: the weight on ``var/bound``); 0 where the bound is slack.
    bounds : dict
        The variance bounds (SI units²).
    cost : float
        ``Σ weights·var`` at the optimum (the dual value equals it at convergence).
    kkt_residual : float
        max over bounds of |var/b − 1| where λ > 0 and of max(var/b − 1, 0) where λ = 0.
    iterations : int
        Dual Newton iterations (both ascents, when the SDP restarted it).
    penalty : tuple of float
        The fixed force penalties per actuator (per N²).
    method : str
        ``"dual Newton"``, or ``"dual Newton from the SDP's multipliers"`` where the first ascent
        stalled above the tolerance and the SDP of the same program (:func:`lmi_limit`) restarted it.
    duality_gap : float
        ``−Σ λ (var/b − 1)`` over the cost: with every bound met, the relative distance to the
        optimum is at most this (weak duality).
    max_violation : float
        Largest ``var/b − 1`` over the bounds (≤ 0 where every bound holds).
    """

    K: Array
    variances: dict[str, float]
    multipliers: dict[str, float]
    bounds: dict[str, float]
    cost: float
    kkt_residual: float
    iterations: int
    penalty: tuple[float, ...] = field(default=())
    method: str = "dual Newton"
    duality_gap: float = float("nan")
    max_violation: float = float("nan")

    @property
    def converged(self) -> bool:
        """KKT residual ≤ 1e-8, or certified: every bound within :data:`FEASIBILITY_TOL` and the
        duality gap within :data:`GAP_TOL` of the cost (weak duality bounds the distance to the optimum)."""
        return self.kkt_residual <= 1e-8 or (self.max_violation <= FEASIBILITY_TOL and self.duality_gap <= GAP_TOL)


class InfeasibleLimit(InputError):
    """The variance bounds cannot be met by any state feedback (the dual is unbounded)."""


def solve_constrained(
    p: LQPlant,
    spectrum: RoadSpectrum,
    weights: Mapping[str, float],
    bounds: Mapping[str, float],
    penalty: Sequence[float] | None = None,
    start: Mapping[str, float] | None = None,
    tol: float = 1e-10,
    max_iter: int = 100,
) -> ConstrainedLQ:
    """Minimise ``Σ weights[y]·var(y)`` over state feedback subject to ``var(y_c) ≤ bounds[c]``.

    Parameters
    ----------
    p : LQPlant
    spectrum : RoadSpectrum
        White road velocity (w = 2, no band); the variances are at its level.
    weights : mapping
        Output name → weight (per unit variance, ≥ 0).
    bounds : mapping
        Output name → variance bound (SI units², > 0). An actuator force bound (an RMS budget)
        makes the problem regular; without one, ``penalty`` must be > 0 for every actuator not
        weighted through a direct feedthrough.
    penalty : sequence of float, optional
        Fixed weight per actuator on its mean-square force (per N²).
    start : mapping, optional
        Initial multipliers (a warm start from a neighbouring weight).
    tol : float
        KKT tolerance on ``var/b − 1``.

    Returns
    -------
    ConstrainedLQ

    Raises
    ------
    InfeasibleLimit
        When no feedback meets the bounds. The test: where the monotone dual ascent stalls above
        ``tol`` or its multipliers diverge, the SDP of the same program (:func:`lmi_limit`, Clarabel)
        is solved; its status ``infeasible`` (or, without a status, the diverging multipliers)
        decides. Otherwise the SDP's multipliers restart the ascent, and the result's ``method``
        says so; a point still above ``tol`` is returned with its residual (the caller decides).
    """
    if not spectrum.is_white_velocity:
        raise InputError("spectrum", spectrum.describe(), "have w = 2 and no band limits for the exact LQ limit")
    every = list(bounds)
    # bounds on the same output (rows C, Du proportional: one variance up to a factor) are one
    # constraint: only the tightest enters the dual (two would make its Hessian singular — the
    # study's mount_force bound next to the mount actuator's budget, both the actuator force once
    # k3 = c3 = 0); the others keep λ = 0 and are checked at the end
    same = _same_output_bounds(p, bounds)
    names = [k for k in every if same[k][0] == k]
    level = 0.5 * spectrum.white_velocity_psd
    b = np.array([bounds[k] for k in names], dtype=float)
    pen = np.asarray(penalty, dtype=float) if penalty is not None else np.zeros(len(p.actuators))

    def weighted(lam: Array) -> dict[str, float]:
        """The output weights at the road level with the multipliers' terms λ_j/b_j added."""
        w = dict(weights)
        for k, l, bk in zip(names, lam, b):
            w[k] = w.get(k, 0.0) + l / bk
        return {k: v * level for k, v in w.items()}

    def solve(lam: Array) -> tuple[Array, float, Array, float]:
        K, J = lq_gain(p, weighted(lam), pen * level)
        var = closed_loop_variances(p, K, spectrum, names)
        r = np.array([var[k] for k in names]) / b - 1.0
        g = J - float(lam.sum())  # the dual function (J includes the λ·var/b terms)
        return K, g, r, J

    def hessian(lam: Array, K: Array, fi: NDArray[np.intp]) -> Array:
        """∂r_i/∂λ_j over the free set ``fi`` at the optimal gain K of λ (exact: Riccati and
        Lyapunov sensitivities; see :func:`dual_hessian`)."""
        return dual_hessian(p, K, weighted(lam), pen * level, [names[i] for i in fi], b[fi], level)

    # bounds whose multiplier keeps the problem regular never reach λ = 0: an actuator's force
    # budget when it carries no penalty (else R is singular) and, with the mount actuator, the
    # rattle bound (else the free motor's position is unobservable and no stabilising gain is
    # optimal); both are active at the optimum, so the floor does not change it
    regular = {FORCE_OUTPUT[a] for a, r0 in zip(p.actuators, pen) if r0 == 0.0}
    if "mount" in p.actuators:
        regular.add("motor_rattle")
    regular = {same[k][0] if k in same else k for k in regular}  # a floor passes to the kept bound of its output
    if "mount" in p.actuators and "motor_rattle" not in every and weights.get("motor_rattle", 0.0) <= 0.0:
        raise InputError("bounds", sorted(bounds), "bound or weight 'motor_rattle' for the mount actuator (the free motor is otherwise unobservable)")
    floor = np.array([1e-8 if k in regular else 0.0 for k in names])
    lam0 = np.array([float((start or {}).get(k, 1.0)) for k in names])
    method = "dual Newton"
    lam, K, r, J, it, diverged = _dual_ascent(solve, np.maximum(lam0, floor), floor, tol, max_iter, hessian)
    if _kkt(lam, r, floor) > tol and not _certified(lam, r, J):
        # the stated feasibility test and the fallback: the same convex program as an SDP. Its
        # status decides feasibility; its bound multipliers restart the dual ascent next to λ*,
        # where Newton converges in a few steps whatever path the first ascent took
        try:
            sdp = _sdp_multipliers(p, spectrum, weights, bounds, names)
        except np.linalg.LinAlgError as e:
            sdp = None
            why = str(e)
        if sdp is None or sdp[0] != "optimal":
            if sdp is not None and sdp[0].startswith("infeasible"):
                raise InfeasibleLimit("bounds", dict(bounds), "be reachable by some state feedback (the SDP of the same program is infeasible)")
            if diverged:
                raise InfeasibleLimit("bounds", dict(bounds), "be reachable by some state feedback (the multipliers diverge)")
        else:
            lam1, K1, r1, J1, it1, _ = _dual_ascent(solve, np.maximum(sdp[1], floor), floor, tol, max_iter, hessian)
            it += it1
            if _certified(lam1, r1, J1) or _kkt(lam1, r1, floor) < _kkt(lam, r, floor):
                lam, K, r, J = lam1, K1, r1, J1
                method = "dual Newton from the SDP's multipliers"
    variances = closed_loop_variances(p, K, spectrum)
    cost = float(sum(weights.get(k, 0.0) * variances[k] for k in weights))
    # every bound in the result: the merged ones with λ = 0, checked against their own bound
    kept = dict(zip(names, map(float, lam)))
    lam_all = np.array([kept.get(k, 0.0) for k in every])
    floor_all = np.array([floor[names.index(k)] if k in kept else 0.0 for k in every])
    r_all = np.array([variances[k] / bounds[k] - 1.0 for k in every])
    gap = float(-np.sum(lam_all * r_all)) / abs(cost) if cost != 0.0 else float("inf")
    return ConstrainedLQ(
        K, variances, dict(zip(every, map(float, lam_all))), dict(bounds), cost, _kkt(lam_all, r_all, floor_all), it,
        tuple(map(float, pen)), method, gap, float(r_all.max(initial=-np.inf)),
    )


# a point is certified optimal when every bound holds to FEASIBILITY_TOL (relative, on variances)
# and its duality gap −Σ λ r (weak duality: g(λ) ≤ optimum ≤ cost at a feasible K) is at most
# GAP_TOL of the cost — a test that holds wherever the dual is too flat or too steep for the KKT
# residual to reach the solver's tolerance (a budget whose multiplier is 1e-6 of the cost)
FEASIBILITY_TOL = 1e-9
GAP_TOL = 1e-6  # of the cost (mean squares): the RMS objectives within 5e-7 relative


def duality_gap(lam: Array, r: Array, J: float) -> tuple[float, float]:
    """``(relative gap, largest violation)`` of a dual point: ``−Σλr / cost`` and ``max r``.

    ``J`` is the Riccati cost including the multiplier terms, so the primal cost is
    ``J − Σ λ (1 + r)``; the gap bounds the point's distance from the optimum when ``max r ≤ 0``.
    """
    cost = J - float(np.sum(lam * (1.0 + r)))
    viol = float(r.max(initial=-np.inf))
    gap = float(-np.sum(lam * r)) / abs(cost) if cost != 0.0 else float("inf")
    return gap, viol


def _certified(lam: Array, r: Array, J: float) -> bool:
    gap, viol = duality_gap(lam, r, J)
    return viol <= FEASIBILITY_TOL and gap <= GAP_TOL


def _dual_ascent(
    solve: Callable[[Array], tuple[Array, float, Array, float]], lam: Array, floor: Array, tol: float, max_iter: int,
    hessian: Callable[[Array, Array, NDArray[np.intp]], Array] | None = None,
) -> tuple[Array, Array, Array, float, int, bool]:
    """Projected Newton ascent of the concave dual ``g(λ)`` over ``λ ≥ floor``, monotone in g.

    ``solve(λ)`` returns ``(K, g, r, J)`` with ``r = var/b − 1``, the gradient of g. Each step is
    the Newton step on the free set (λ above its floor, or its bound broken) with the Hessian
    ``hessian(λ, K, free)`` (exact; a forward difference of ``solve`` where it is not given or not
    finite) made negative definite (g is concave; rounding can make it indefinite), then the
    scaled gradient, each with backtracking. A step is
    taken when g rises, or when the KKT residual falls while g stays within 1e-9 of its scale (near
    λ*, g is flat to its rounding): g never drops by more, so the path cannot wander off to another
    region on a rounding difference — the BLAS-dependent divergence this replaces. The ascent
    stops at KKT residual ``tol``; where it stalls above it (or reaches ``max_iter``), it returns
    the certified point (:data:`GAP_TOL`) of smallest gap among every λ it evaluated, if any.

    Returns
    -------
    lam, K, r : arrays
        The multipliers, their gain and their residuals (the certified point where there is one).
    J : float
        Their Riccati cost (with the multiplier terms).
    iterations : int
    diverged : bool
        True when the multipliers grew past 1e12 (the dual rising without bound: infeasible).
    """
    best: list[tuple[float, Array, Array, float]] = []  # the certified point of smallest gap seen

    def evaluate(lam_: Array) -> tuple[Array, float, Array, float]:
        K_, g_, r_, J_ = solve(lam_)
        if _certified(lam_, r_, J_):
            gap = duality_gap(lam_, r_, J_)[0]
            if not best or gap < best[0][0]:
                best[:] = [(gap, lam_.copy(), r_, J_)]
        return K_, g_, r_, J_

    def finish(lam_: Array, K_: Array, r_: Array, J_: float, it_: int, diverged: bool) -> tuple[Array, Array, Array, float, int, bool]:
        if _kkt(lam_, r_, floor) > tol and best:  # stalled above the tolerance: the best certified point
            _, lam_, r_, J_ = best[0]
            K_ = solve(lam_)[0]
        return lam_, K_, r_, J_, it_, diverged

    K, g, r, J = evaluate(lam)
    it = 0
    for it in range(1, max_iter + 1):
        resid = _kkt(lam, r, floor)
        if resid <= tol:
            break
        fi = np.flatnonzero((lam > floor) | (r > 0))
        H = np.full((fi.size, fi.size), np.nan)
        if hessian is not None:
            try:
                H = hessian(lam, K, fi)
            except (np.linalg.LinAlgError, ValueError):
                pass
        for col, i in enumerate(fi if not np.all(np.isfinite(H)) else ()):
            h = 1e-6 * max(lam[i], 1e-3 * float(lam[fi].max()), 1e-300)  # relative to the multipliers' scale
            for hh in (h, -h if lam[i] - h >= floor[i] else 0.1 * h):
                lp = lam.copy()
                lp[i] += hh
                try:
                    rp = evaluate(lp)[2]
                except (np.linalg.LinAlgError, ValueError):
                    H[:, col] = np.nan
                    continue
                H[:, col] = (rp[fi] - r[fi]) / hh
                break
        grad_step = r[fi] * float(np.abs(lam).max())
        directions = [grad_step]
        if np.all(np.isfinite(H)):
            ev, V = np.linalg.eigh(0.5 * (H + H.T))
            ev = np.minimum(ev, -1e-10 * max(float(np.abs(ev).max()), 1e-300))
            newton = -(V @ ((V.T @ r[fi]) / ev))
            if np.all(np.isfinite(newton)):
                directions.insert(0, newton)
        # g = J − Σλ is flat near λ* to below its rounding: there a fall of the KKT residual decides,
        # while g stays within 1e-9 of its scale (far larger falls are what let the old path wander)
        slack = 1e-9 * (abs(J) + float(lam.sum()))
        accepted = False
        for d in directions:
            t = 1.0
            while t > 1e-10 and not accepted:
                trial = lam.copy()
                trial[fi] = np.maximum(lam[fi] + t * d, floor[fi])
                try:
                    K2, g2, r2, J2 = evaluate(trial)
                except (np.linalg.LinAlgError, ValueError):
                    t *= 0.5
                    continue
                if g2 > g or (g2 >= g - slack and _kkt(trial, r2, floor) < resid):
                    lam, K, g, r, J = trial, K2, g2, r2, J2
                    accepted = True
                t *= 0.5
            if accepted:
                break
        if not accepted:
            break
        if float(lam.max(initial=0.0)) > 1e12:
            return finish(lam, K, r, J, it, True)
    return finish(lam, K, r, J, it, False)


def _sdp_multipliers(
    p: LQPlant, spectrum: RoadSpectrum, weights: Mapping[str, float], bounds: Mapping[str, float], names: Sequence[str]
) -> tuple[str, Array]:
    """The SDP's status and its multipliers of the bounds ``names``, in the dual ascent's convention."""
    status, _cost, _K, lam = _lmi(p, spectrum, weights, bounds)
    return status, np.array([max(lam.get(k, 0.0), 0.0) for k in names])


def _same_output_bounds(p: LQPlant, bounds: Mapping[str, float]) -> dict[str, tuple[str, float]]:
    """Group the bounded outputs that are one output up to a factor, and name each group's tightest bound.

    Outputs whose rows ``[C, Du]`` are proportional (``y_j = α_j y_i`` to 1e-12 relative) have
    variances in the fixed ratio ``α_j²``, so their bounds ``var_j ≤ b_j`` are one constraint,
    ``var_i ≤ min_j b_j/α_j²``.

    Parameters
    ----------
    p : LQPlant
        The plant whose rows ``C``, ``Du`` define the outputs.
    bounds : mapping
        Output name → variance bound (SI units²).

    Returns
    -------
    dict
        ``{name: (kept, α)}``: ``kept`` the group's tightest bound (the first listed on a tie),
        ``α`` the output's factor relative to the group's first output.
    """
    rows = {k: np.concatenate([p.C[k], p.Du[k]]) for k in bounds}
    groups: list[list[tuple[str, float]]] = []
    for k, v in rows.items():
        nv = float(np.linalg.norm(v))
        for g in groups:
            u = rows[g[0][0]]
            uu = float(u @ u)
            a = float(u @ v) / uu if uu > 0 else 0.0
            if nv > 0 and a != 0.0 and float(np.linalg.norm(v - a * u)) <= 1e-12 * nv:
                g.append((k, a))
                break
        else:
            groups.append([(k, 1.0)])
    out: dict[str, tuple[str, float]] = {}
    for g in groups:
        keep = min(g, key=lambda m: bounds[m[0]] / m[1] ** 2)[0]
        for k, a in g:
            out[k] = (keep, a)
    return out


def _kkt(lam: Array, r: Array, floor: Array | None = None) -> float:
    if r.size == 0:
        return 0.0
    act = lam > (floor if floor is not None else 0.0)
    parts = [np.abs(r[act]).max(initial=0.0), np.maximum(r[~act], 0.0).max(initial=0.0)]
    return float(max(parts))


def lmi_limit(
    p: LQPlant,
    spectrum: RoadSpectrum,
    weights: Mapping[str, float],
    bounds: Mapping[str, float],
    solver: str = "CLARABEL",
) -> tuple[float, dict[str, float]]:
    """The same constrained H2 problem as :func:`solve_constrained`, as an SDP in cvxpy.

    Variables ``X = Xᵀ ≻ 0`` (the closed-loop covariance per unit density) and ``Y = K X``;
    ``A X + X Aᵀ − Bu Y − Yᵀ Buᵀ + B_w B_wᵀ ⪯ 0``; each output's variance is bounded by ``Z_y`` in
    ``[[Z_y, c X − d Y], [·, X]] ⪰ 0``. Minimises ``Σ w Z_y`` with ``Z_c ≤ b_c``. Interior-point
    accuracy (the solver's tolerances; 1e-9 relative observed on the default study), not
    the Riccati path's; returns (cost, variances at K = Y X⁻¹). Raises
    ``numpy.linalg.LinAlgError`` when the solver returns no solution.
    """
    status, cost, K, _lam = _lmi(p, spectrum, weights, bounds, solver)
    if K is None:
        raise np.linalg.LinAlgError(f"the SDP did not solve ({status})")
    return cost, closed_loop_variances(p, K, spectrum)


def _lmi(
    p: LQPlant,
    spectrum: RoadSpectrum,
    weights: Mapping[str, float],
    bounds: Mapping[str, float],
    solver: str = "CLARABEL",
) -> tuple[str, float, Array | None, dict[str, float]]:
    """Solve the SDP of :func:`lmi_limit`: ``(status, cost, K or None, λ per bound)``.

    λ is in :func:`solve_constrained`'s convention (the weight on ``var/b − 1`` in
    ``Σ w var + Σ λ (var/b − 1)``): each bound is written ``z v0/b ≤ 1`` in the objective
    normalised by ``total``, so its dual value μ gives ``λ = μ·total``.
    """
    import cvxpy as cp
    import scipy.linalg as sla

    level = 0.5 * spectrum.white_velocity_psd
    nx, na = p.Bu.shape
    # conditioning only: states scaled by the RMS of a reference closed loop (an LQR gain with each
    # bounded output weighted by 1/bound) and each output by its variance there
    names = sorted(set(weights) | set(bounds))
    K0, _ = lq_gain(p, {k: level / bounds[k] for k in bounds} | {k: level * 1e-3 * w for k, w in weights.items()})
    v0 = closed_loop_variances(p, K0, spectrum, names)
    P0 = sla.solve_continuous_lyapunov(p.A - p.Bu @ K0, -p.Bw @ p.Bw.T)
    t = np.sqrt(np.maximum(np.diag(P0), 1e-300))
    A = p.A * t[None, :] / t[:, None]
    Bw = p.Bw / t[:, None]
    Bu = p.Bu / t[:, None]
    X = cp.Variable((nx, nx), symmetric=True)
    Y = cp.Variable((na, nx))
    cons = [A @ X + X @ A.T - Bu @ Y - Y.T @ Bu.T + Bw @ Bw.T << 0, X >> 0]
    zs = {}
    bound_rows: dict[str, int] = {}
    for k in names:
        z = cp.Variable()  # var_k / v0_k
        sc = 1.0 / math.sqrt(v0[k] / level)
        row = (sc * p.C[k] * t)[None, :] @ X - (sc * p.Du[k])[None, :] @ Y
        cons.append(cp.bmat([[cp.reshape(z, (1, 1), order="C"), row], [row.T, X]]) >> 0)
        zs[k] = z
        if k in bounds:
            bound_rows[k] = len(cons)
            cons.append(z * (v0[k] / bounds[k]) <= 1.0)
    total = sum(w * v0[k] for k, w in weights.items())
    obj = cp.Minimize(sum((w * v0[k] / total) * zs[k] for k, w in weights.items()))
    prob = cp.Problem(obj, cons)
    try:
        prob.solve(solver=solver)
    except cp.error.SolverError as e:
        return f"solver error: {e}", float("nan"), None, {}
    status = str(prob.status)
    if X.value is None or Y.value is None:
        return status, float("nan"), None, {}
    Kt = np.asarray(Y.value) @ np.linalg.inv(np.asarray(X.value))
    K = Kt / t[None, :]
    lam = {k: float(np.asarray(cons[i].dual_value, dtype=float).ravel()[0]) * total for k, i in bound_rows.items()}
    return status, float(prob.value) * total, K, lam
