"""Exact whole-vehicle variances under white road velocity with the wheelbase delay.

On each track (left, right) the rear wheel meets the road the front wheel met ``τ = L/v`` earlier
(wheelbase L, speed v). A delay is not rational, so the vehicle's transfer function from one
track's road velocity, ``H_f(s) + H_r(s)·e^{−sτ}``, has no state-space realisation of finite
order; its variance under white road velocity nevertheless has an exact finite form.

Derivation
----------
Take one track with white road velocity w(t), two-sided density ``σ² = S_u/2`` (``S_u`` the
single-sided ISO 8608 level of :attr:`mounttune.road.spectrum.RoadSpectrum.white_velocity_psd`),
``E[w(t)w(t')] = σ² δ(t − t')``. It reaches the inputs of ``ẋ = A x + B u`` through the column
weights ``a`` (front, at time t) and ``b`` (rear, at t − τ): ``u(t) = a·w(t) + b·w(t − τ)``. The
outputs are ``y = C x + D u + E x0`` (:meth:`mounttune.models.network.Network.output_matrices`;
E is the static part of absolute outputs such as the pitch angle). With ``b_f = B a``,
``b_r = B b``, ``e_f = E a``, ``e_r = E b`` one output is ``y(t) = ∫ κ(s) w(t − s) ds`` with kernel

    κ(s) = h_f(s) + 1[s ≥ τ]·h_r(s − τ) + e_f·1[0 ≤ s < τ]  (+ D a·δ(s) + D b·δ(s − τ)),
    h_f(s) = C e^{As} b_f,   h_r(s) = C e^{As} b_r,

where the window term is ``e_f·x0(t) + e_r·x0(t − τ) = e_f·∫_0^τ w(t − s) ds``; it needs
``e_f + e_r = 0`` (the output is then stationary although the road displacement is a random walk:
the pitch angle follows the height difference between the axles, which is). Then
``Var y = σ² ∫_0^∞ κ(s)² ds`` term by term (the supports of the window and of the delayed rear
response are disjoint):

    Var y / σ² = ‖h_f‖² + ‖h_r‖²                      = C P Cᵀ,   A P + P Aᵀ + b_f b_fᵀ + b_r b_rᵀ = 0
               + 2 ∫_0^∞ h_f(s + τ) h_r(s)ᵀ ds        = 2 C e^{Aτ} X Cᵀ,   A X + X Aᵀ + b_f b_rᵀ = 0
               + e_f² τ + 2 e_f ∫_0^τ h_f(s) ds       = e_f² τ + 2 e_f C A⁻¹(e^{Aτ} − I) b_f.

The cross term is the impulse-response cross-covariance at lag τ: the response to the front
input must have run τ longer (``h_f(s + τ)``) when the rear input of the same road point arrives;
X is the cross-Gramian ``∫ e^{As} b_f b_rᵀ e^{Aᵀs} ds`` of the front and rear columns, so
``e^{Aτ}`` multiplies its *front* side. At τ = 0 the three terms are the H2 norm of the in-phase
input ``b_f + b_r``; as τ → ∞ the cross term decays like ``e^{−σ_min τ}`` (``σ_min`` the slowest
modal decay rate) and the two axles add as independent inputs. Any direct term D a or D b ≠ 0
(the tyre damper c1's road velocity in the total tyre force or the wheel acceleration) makes the
variance infinite: ``inf`` (as the quarter car reports). So does ``e_f + e_r ≠ 0`` (e.g. the roll
angle under independent tracks, whose static part follows the height difference between two
independent random walks) and an unstable design; NaN matrices give NaN.

Left and right tracks: *correlated* (one signal, weights fl + fr at the front, rl + rr at the
rear) or *independent* (two signals; their variances add). Both are exact.

Computation
-----------
Batched over designs by the eigen-decomposition ``A = V Λ V⁻¹``: with ``g = (C V)·diag(V⁻¹ b_f)``
and ``r = (C V)·diag(V⁻¹ b_r)`` (the modal residues ``h_f(s) = Σ_i g_i e^{λ_i s}``),

    ‖h_f‖² = −Σ_ij g_i g_j /(λ_i + λ_j),   ∫ h_f(s+τ) h_r(s) ds = −Σ_ij g_i e^{λ_i τ} r_j /(λ_i + λ_j),
    ∫_0^τ h_f(s) ds = Σ_i g_i (e^{λ_i τ} − 1)/λ_i,

i.e. the Bartels–Stewart solution in the eigenbasis (``X = V Y Vᵀ``, ``Y_ij = −q̃_ij/(λ_i + λ_j)``)
and ``e^{Aτ} = V e^{Λτ} V⁻¹``, contracted with C at once. The rounding error of these sums is
estimated per design and output as ``n·ε·cond(V)·Σ|terms| / |Var|`` (``rel_error``; large only
where the variance itself is near zero, e.g. the roll of a symmetric car on correlated tracks).
Designs whose eigenvector matrix is ill-conditioned (``‖V‖_F‖V⁻¹‖_F ≥ 1e8``, the limit of
:mod:`mounttune.simulate.engine`'s modal path; e.g. a near-defective critically damped mode) use
the real Gramian form above per design (``scipy.linalg.solve_continuous_lyapunov``, ``expm``,
``solve``), with ``rel_error`` the relative residual of its Lyapunov equation times ``cond(A)``.
A variance that rounding makes negative, by no more than its error estimate, is reported as 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, check_choice, check_nonnegative

__all__ = [
    "DelayedVariance",
    "delayed_white_variance",
    "EXACT_DELAY",
    "Track",
    "TRACKS",
    "track_weights",
]

EXACT_DELAY = "exact H2 (Gramian, wheelbase delay)"
TRACKS: tuple[str, ...] = ("correlated", "independent")

_COND_LIMIT = 1e8  # eigenvector condition number above which the real Gramian path is used


@dataclass(frozen=True)
class Track:
    """One white road-velocity signal w: input weights at the front (time t) and rear (t − τ).

    ``front`` and ``rear`` have one weight per system input (for the vehicle: fl, fr, rl, rr).
    """

    front: tuple[float, ...]
    rear: tuple[float, ...]


def track_weights(tracks: str) -> list[Track]:
    """The white road-velocity signals of a four-wheeled car (inputs fl, fr, rl, rr).

    ``"correlated"``: left and right tracks are the same signal (one :class:`Track`);
    ``"independent"``: two independent signals, left (fl, rl) and right (fr, rr).
    """
    check_choice("tracks", tracks, TRACKS)
    if tracks == "correlated":
        return [Track((1.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 1.0))]
    return [Track((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0)), Track((0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))]


@dataclass(frozen=True)
class DelayedVariance:
    """Variances (SI units²) of outputs under white road velocity with a front–rear delay.

    Attributes
    ----------
    variance : array (..., p)
        ``direct + cross`` summed over the tracks; ``inf`` where infinite (direct road-velocity
        term, non-stationary output, unstable design), NaN for non-finite matrices.
    direct : array (..., p)
        ``σ²·(‖h_f‖² + ‖h_r‖² + window terms)``: what the variance would be if the front and rear
        inputs were independent white signals (plus the absolute outputs' window term).
    cross : array (..., p)
        ``2σ²·∫ h_f(s + τ) h_r(s) ds``, the front–rear cross-covariance term.
    rel_error : array (..., p)
        Estimated relative rounding error of ``variance`` (see the module docstring); 0 for
        ``inf`` and NaN values.
    modal : array (...) of bool
        True where the eigen-decomposition path was used, False for the real Gramian path.
    """

    variance: NDArray[np.float64]
    direct: NDArray[np.float64]
    cross: NDArray[np.float64]
    rel_error: NDArray[np.float64]
    modal: NDArray[np.bool_]


def delayed_white_variance(
    a: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    d: ArrayLike,
    e: ArrayLike,
    tracks: Sequence[Track],
    tau: float,
    level: float,
    chunk: int = 2048,
    static_scale: ArrayLike | None = None,
) -> DelayedVariance:
    """Exact output variances of ``ẋ = A x + B u, y = C x + D u + E x0`` under delayed white input.

    Parameters
    ----------
    a : array (..., n, n)
        State matrix (1/s), batch of designs in the leading axes.
    b : array (..., n, r)
        Input matrix from road velocity (m/s) to the state derivative.
    c : array (..., p, n)
        Output matrix on the states (no NaN rows: use :meth:`Network.output_matrices`).
    d : array (..., p, r)
        Direct road-velocity term.
    e : array (..., p, r)
        Static part on the road displacement x0 (m), nonzero for absolute outputs.
    tracks : sequence of :class:`Track`
        Independent white road-velocity signals, each with its front and rear input weights.
    tau : float
        Front–rear delay τ (s), ``wheelbase / speed``; ``0`` gives in-phase inputs.
    level : float
        Two-sided density σ² of each signal ((m/s)²·s), ``S_u/2``.
    chunk : int
        Designs per vectorised step (memory ~ chunk·(p + n)·n complex numbers).
    static_scale : array (..., p), optional
        Magnitude of the terms whose cancellation makes ``E(a + b)`` zero for a stationary
        output; ``|E(a + b)| ≤ 1e-9·static_scale`` counts as zero. Default: the largest ``|E|``
        of the design (all outputs); the vehicle passes ``|C_q|·|G| + |E|`` per output.

    Returns
    -------
    DelayedVariance
        Shapes ``batch + (p,)`` (``batch`` the broadcast batch shape of the matrices).
    """
    tau = check_nonnegative("tau", tau, "s")
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    c = np.asarray(c, dtype=float)
    d = np.asarray(d, dtype=float)
    e = np.asarray(e, dtype=float)
    r, p = b.shape[-1], c.shape[-2]
    for t in tracks:
        if len(t.front) != r or len(t.rear) != r:
            raise InputError("track weights", t, f"have one weight per input ({r})")
    batch = np.broadcast_shapes(a.shape[:-2], b.shape[:-2], c.shape[:-2], d.shape[:-2], e.shape[:-2])
    nd = int(np.prod(batch)) if batch else 1

    def flat(m: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.broadcast_to(m, batch + m.shape[-2:]).reshape((nd,) + m.shape[-2:])

    a, b, c, d, e = flat(a), flat(b), flat(c), flat(d), flat(e)
    wf = np.array([t.front for t in tracks], dtype=float).T  # (r, K)
    wr = np.array([t.rear for t in tracks], dtype=float).T
    with np.errstate(all="ignore"):
        ef, er = e @ wf, e @ wr  # (nd, p, K)
        df, dr = d @ wf, d @ wr
        if static_scale is None:
            scale = np.max(np.abs(e), axis=(-2, -1))[:, None, None]
        else:
            scale = np.broadcast_to(np.asarray(static_scale, dtype=float), batch + (p,)).reshape(nd, p, 1)
        infinite = np.any((df != 0) | (dr != 0) | (np.abs(ef + er) > 1e-9 * scale), axis=-1)  # (nd, p)
        finite = np.all(np.isfinite(a), axis=(-2, -1)) & np.all(np.isfinite(b), axis=(-2, -1))
        finite &= np.all(np.isfinite(c), axis=(-2, -1)) & np.all(np.isfinite(d) & np.isfinite(e), axis=(-2, -1))
    direct = np.full((nd, p), np.nan)
    cross = np.full((nd, p), np.nan)
    variance = np.full((nd, p), np.nan)
    err = np.zeros((nd, p))
    modal = np.zeros(nd, dtype=bool)
    stable = np.zeros(nd, dtype=bool)
    step = max(1, int(chunk))
    good = np.flatnonzero(finite)
    for start in range(0, good.size, step):
        idx = good[start : start + step]
        part = _modal_terms(a[idx], b[idx] @ wf, b[idx] @ wr, c[idx], tau)
        ok = part["ok"]
        redo = ~ok & part["stable"]
        if np.any(redo):
            slow = _gramian_terms(a[idx[redo]], b[idx[redo]] @ wf, b[idx[redo]] @ wr, c[idx[redo]], tau)
            for k in ("norms", "cross", "window", "abs_error"):
                part[k][redo] = slow[k]
        modal[idx] = ok
        stable[idx] = part["stable"]
        with np.errstate(all="ignore"):
            e_idx = np.where(infinite[idx][..., None], 0.0, ef[idx])
            win = e_idx**2 * tau + 2.0 * e_idx * part["window"]  # (m, p, K)
            direct[idx] = level * (part["norms"] + np.sum(win, axis=-1))
            cross[idx] = level * 2.0 * part["cross"]
            total = direct[idx] + cross[idx]
            abs_err = level * part["abs_error"]
            err[idx] = np.where(np.abs(total) > 0, abs_err / np.abs(total), 0.0)
            # exact variances are >= 0: a rounding-negative value within its error estimate is 0
            variance[idx] = np.where((total < 0) & (-total <= abs_err), 0.0, total)
    variance = np.where(infinite | ~stable[:, None], np.inf, variance)
    variance = np.where(finite[:, None], variance, np.nan)
    err = np.where(np.isfinite(variance), err, 0.0)
    shape = batch + (p,)
    return DelayedVariance(
        variance.reshape(shape), direct.reshape(shape), cross.reshape(shape), err.reshape(shape), modal.reshape(batch)
    )


def _modal_terms(
    a: NDArray[np.float64], bf: NDArray[np.float64], br: NDArray[np.float64], c: NDArray[np.float64], tau: float
) -> dict[str, NDArray]:
    """The variance terms by the eigen-decomposition, for m designs and K tracks (unit level).

    a (m, n, n), bf and br (m, n, K), c (m, p, n). Returns, summed over the tracks,
    ``norms`` = Σ ‖h_f‖² + ‖h_r‖² and ``cross`` = Σ ∫ h_f(s+τ) h_r(s) ds, each (m, p); per track
    ``window`` = ∫_0^τ h_f(s) ds (m, p, K); ``abs_error`` (m, p) the rounding-error estimate of
    ``norms + 2 cross``; ``ok`` (m,) whether the modal path is used; ``stable`` (m,) whether
    every eigenvalue has a negative real part.

    With C̃ = C V and t = V⁻¹ b the quadratic forms are ``diag(C̃ (M ∘ Σ_k t_f t_fᵀ + …) C̃ᵀ)``,
    ``M_ij = −1/(λ_i + λ_j)``: the tracks are summed in the n × n matrices first, so each design
    costs two complex (p × n)·(n × n) products whatever the number of tracks.
    """
    m, n = a.shape[0], a.shape[-1]
    p, k = c.shape[-2], bf.shape[-1]
    lam, v = np.linalg.eig(a)
    scale = np.maximum(np.max(np.abs(lam), axis=-1), 1e-300)
    stable = np.max(np.real(lam), axis=-1) < -1e-12 * scale
    finite_v = np.all(np.isfinite(v), axis=(-2, -1))
    cond = np.full(m, np.inf)
    vinv = np.zeros_like(v)
    with np.errstate(all="ignore"):
        try:
            vinv[finite_v] = np.linalg.inv(v[finite_v])
        except np.linalg.LinAlgError:  # an exactly singular eigenvector matrix somewhere: one by one
            for one in np.flatnonzero(finite_v):
                try:
                    vinv[one] = np.linalg.inv(v[one])
                except np.linalg.LinAlgError:
                    finite_v[one] = False
        # ‖V‖_F ‖V⁻¹‖_F: an upper bound of the 2-norm condition number (by at most a factor n)
        cond[finite_v] = np.linalg.norm(v[finite_v], axis=(-2, -1)) * np.linalg.norm(vinv[finite_v], axis=(-2, -1))
    ok = stable & np.isfinite(cond) & (cond < _COND_LIMIT)
    norms = np.zeros((m, p))
    cross = np.zeros((m, p))
    window = np.zeros((m, p, k))
    abs_error = np.zeros((m, p))
    if not np.any(ok):
        return {"norms": norms, "cross": cross, "window": window, "abs_error": abs_error, "ok": ok, "stable": stable}
    i = np.flatnonzero(ok)
    lam, v, vinv = lam[i], v[i], vinv[i]
    cv = c[i] @ v  # C̃, (m, p, n)
    tf = vinv @ bf[i]  # (m, n, K)
    tr = vinv @ br[i]
    neg_inv = -1.0 / (lam[:, :, None] + lam[:, None, :])  # M_ij = −1/(λ_i + λ_j), (m, n, n)
    decay = np.exp(lam * tau)[:, :, None]  # e^{λ_i τ} on the front side, (m, n, 1)
    qn = neg_inv * (tf @ np.swapaxes(tf, -1, -2) + tr @ np.swapaxes(tr, -1, -2))
    qx = neg_inv * ((decay * tf) @ np.swapaxes(tr, -1, -2))
    norms[i] = np.sum((cv @ qn) * cv, axis=-1).real
    cross[i] = np.sum((cv @ qx) * cv, axis=-1).real
    lt = lam * tau
    with np.errstate(all="ignore"):
        phi = np.where(np.abs(lt) < 1e-8, tau * (1.0 + 0.5 * lt), np.expm1(lt) / lam)  # (e^{λτ} − 1)/λ
    window[i] = ((cv * phi[:, None, :]) @ tf).real
    # rounding: n·ε·cond(V) times the sum of the magnitudes of every term of the sums
    atf, atr, acv = np.abs(tf), np.abs(tr), np.abs(cv)
    mag = np.abs(neg_inv) * (
        atf @ np.swapaxes(atf, -1, -2) + atr @ np.swapaxes(atr, -1, -2) + 2.0 * (np.abs(decay) * atf) @ np.swapaxes(atr, -1, -2)
    )
    abs_error[i] = n * np.finfo(float).eps * cond[i, None] * np.sum((acv @ mag) * acv, axis=-1)
    return {"norms": norms, "cross": cross, "window": window, "abs_error": abs_error, "ok": ok, "stable": stable}


def _gramian_terms(
    a: NDArray[np.float64], bf: NDArray[np.float64], br: NDArray[np.float64], c: NDArray[np.float64], tau: float
) -> dict[str, NDArray[np.float64]]:
    """The same terms as :func:`_modal_terms` by the real Gramian form, one design at a time.

    ``A P + P Aᵀ + b_f b_fᵀ + b_r b_rᵀ = 0`` and ``A X + X Aᵀ + b_f b_rᵀ = 0`` by
    ``scipy.linalg.solve_continuous_lyapunov`` (Bartels–Stewart on the real Schur form),
    ``e^{Aτ}`` by ``scipy.linalg.expm``, ``A⁻¹(e^{Aτ} − I) b_f`` by a solve. ``abs_error`` is the
    Lyapunov residual relative to ``2‖A‖‖P‖`` times ``cond(A)·|C P Cᵀ|`` (an estimate).
    """
    import scipy.linalg  # here: a 0.3 s import that the modal path does not need

    m, p, k = a.shape[0], c.shape[-2], bf.shape[-1]
    norms = np.zeros((m, p))
    cross = np.zeros((m, p))
    window = np.zeros((m, p, k))
    abs_error = np.zeros((m, p))
    for j in range(m):
        aj, cj = a[j], c[j]
        ex = scipy.linalg.expm(aj * tau)
        for col in range(k):
            f, r = bf[j, :, col : col + 1], br[j, :, col : col + 1]
            q = f @ f.T + r @ r.T
            pm = scipy.linalg.solve_continuous_lyapunov(aj, -q)
            x = scipy.linalg.solve_continuous_lyapunov(aj, -(f @ r.T))
            nj = np.einsum("pi,ij,pj->p", cj, pm, cj)
            xj = np.einsum("pi,ij,pj->p", cj @ ex, x, cj)
            norms[j] += nj
            cross[j] += xj
            window[j, :, col] = (cj @ np.linalg.solve(aj, (ex - np.eye(aj.shape[0])) @ f))[:, 0]
            res = float(np.linalg.norm(aj @ pm + pm @ aj.T + q)) / max(2.0 * float(np.linalg.norm(aj) * np.linalg.norm(pm)), 1e-300)
            rel = max(res, float(np.finfo(float).eps)) * float(np.linalg.cond(aj))
            abs_error[j] += rel * (np.abs(nj) + 2.0 * np.abs(xj))
    return {"norms": norms, "cross": cross, "window": window, "abs_error": abs_error}
