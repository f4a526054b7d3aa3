"""Time-domain simulation of linear networks by exact discretisation, vectorised over designs.

The state space of :meth:`mounttune.Network.state_space` has the road *velocity* u as input
and states ``x = [q − G x0, q̇]`` (deviations from the quasi-static position G x0). A road
displacement that is piecewise linear between samples (a first-order hold on x0) has a velocity
that is piecewise constant, so the zero-order-hold discretisation

    x[k+1] = Φ x[k] + Γ u[k],   Φ = e^{A Δt},   Γ = ∫₀^Δt e^{A s} ds · B,   u[k] = (x0[k+1] − x0[k])/Δt

is **exact** (to rounding) for that input: no integration error at all. Φ and Γ come from one matrix
exponential of the augmented matrix ``[[A, B], [0, 0]]·Δt`` per design (scipy's batched ``expm``).

Outputs are ``y[k] = C x[k] + D u[k] + E x0[k]``: E restores absolute quantities (pitch, roll) from
the deviation states via q = x + G x0, and is zero for relative outputs. Where an output has a
road-velocity feedthrough (tyre damper c1 in the contact force and wheel acceleration), u jumps at
the samples; we report the right limit (the velocity of the interval starting at t[k]), and for the
last sample the left limit.

Propagation is vectorised over designs and, within a design batch, over time blocks: the time axis
is cut into ~√T blocks whose zero-initial responses run side by side, then the block start states
are chained and each block's free response Φ^j x_block is added with one matrix product. That is
the same recursion reordered (exact in exact arithmetic), with ~2√T Python-level steps instead of T.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError, check_positive
from ..models.linalg import batched_eig, batched_solve, stable_matrix
from ..models.network import Network, Output, StateSpace, steady_state_only

if TYPE_CHECKING:
    pass

__all__ = ["check_time_grid", "discretise", "displacement_response", "output_map", "OutputMap", "road_velocity", "simulate", "simulate_network", "SimulationResult"]


_ELEMENTS_PER_BATCH = 3_000_000  # designs × samples × states kept in memory at once (~24 MB)


@dataclass(frozen=True)
class OutputMap:
    """``y = C x + D u + E x0`` for the states of :meth:`Network.state_space` (SI units).

    Shapes: C (..., p, 2n), D and E (..., p, r).
    """

    C: NDArray[np.float64]
    D: NDArray[np.float64]
    E: NDArray[np.float64]
    names: tuple[str, ...]
    units: tuple[str, ...]


def output_map(net: Network, outputs: Sequence[Output], ss: StateSpace) -> OutputMap:
    """Output matrices for any output, absolute ones (like pitch angle) included."""
    c, d, e = net.output_matrices(outputs, ss.A, ss.B)
    return OutputMap(c, d, e, tuple(o.name for o in outputs), tuple(o.unit for o in outputs))


def displacement_response(ss: StateSpace, omap: OutputMap, freqs_hz: ArrayLike) -> NDArray[np.complex128]:
    """Complex gain from road *displacement* to every output, shape (..., F, outputs, inputs).

    ``H(jω) = (C (jωI − A)⁻¹ B + D)·jω + E`` (exact, batched solves). Unlike
    :meth:`StateSpace.frequency_response` it covers outputs with a static part (pitch under a
    pitch input, wheel loads under warp), whose velocity-input rows are NaN.
    An unstable design gets ``inf`` (no steady state), a non-finite one NaN, as in
    :meth:`StateSpace.frequency_response`; the other designs are unaffected.
    """
    f = np.asarray(freqs_hz, dtype=float)
    w = 2j * np.pi * f
    n = ss.A.shape[-1]
    lhs = w[:, None, None] * np.eye(n) - ss.A[..., None, :, :]
    x = batched_solve(lhs, ss.B[..., None, :, :])
    with np.errstate(all="ignore"):
        hv = omap.C[..., None, :, :] @ x + omap.D[..., None, :, :]
        h = hv * w[:, None, None] + omap.E[..., None, :, :]
    return steady_state_only(np.asarray(h, dtype=np.complex128), ss.A, 3)


def discretise(a: NDArray[np.float64], b: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact zero-order-hold pair (Φ, Γ) for step ``dt`` (s); batch shape in front.

    Designs whose A or B is not finite (e.g. a singular mass matrix) get NaN matrices.
    """
    import scipy.linalg  # here: a 0.3 s import that only a simulation pays

    dt = check_positive("dt", dt, "s")
    nx, r = a.shape[-1], b.shape[-1]
    shape = a.shape[:-2]
    aug = np.zeros(shape + (nx + r, nx + r))
    aug[..., :nx, :nx] = a * dt
    aug[..., :nx, nx:] = b * dt
    ok = np.all(np.isfinite(aug), axis=(-2, -1))
    aug = np.where(ok[..., None, None], aug, 0.0)
    with np.errstate(all="ignore"):
        ex = scipy.linalg.expm(aug)
    ex = np.where(ok[..., None, None], ex, np.nan)
    return ex[..., :nx, :nx], ex[..., :nx, nx:]


def _propagate(phi: NDArray[np.float64], g: NDArray[np.float64]) -> NDArray[np.float64]:
    """States x[0..S] of x[k+1] = Φ x[k] + g[k], x[0] = 0. phi (b, N, N), g (b, S, N) -> (b, S+1, N)."""
    nb, steps, nx = g.shape
    block = max(1, int(math.ceil(math.sqrt(steps))))
    nblk = -(-steps // block)
    gp = np.zeros((nb, nblk * block, nx))
    gp[:, :steps] = g
    gp = gp.reshape(nb, nblk, block, nx)
    phit = np.swapaxes(phi, -1, -2)
    # zero-initial responses of all blocks side by side: s[:, c, j] = state j steps into block c
    s = np.zeros((nb, nblk, block + 1, nx))
    for j in range(block):
        s[:, :, j + 1] = s[:, :, j] @ phit + gp[:, :, j]
    # chain the block start states: X[c+1] = Φ^block X[c] + s[:, c, block]
    powers = np.empty((nb, block + 1, nx, nx))
    powers[:, 0] = np.eye(nx)
    for j in range(block):
        powers[:, j + 1] = powers[:, j] @ phi
    starts = np.zeros((nb, nblk, nx))
    for c in range(1, nblk):
        starts[:, c] = (powers[:, block] @ starts[:, c - 1, :, None])[..., 0] + s[:, c - 1, block]
    # free responses Φ^j X[c], j < block, as one batched product
    free = powers[:, :block].reshape(nb, block * nx, nx) @ np.swapaxes(starts, -1, -2)  # (b, block·N, nblk)
    free = free.reshape(nb, block, nx, nblk).transpose(0, 3, 1, 2)
    x = (free + s[:, :, :block]).reshape(nb, nblk * block, nx)
    last = (powers[:, block] @ starts[:, -1, :, None])[..., 0] + s[:, -1, block]
    x = np.concatenate([x, last[:, None]], axis=1)
    return x[:, : steps + 1]


_MODAL_COND_LIMIT = 1e8  # eigenvector condition number above which the real-matrix path is used


def _modal(a: NDArray[np.float64], b: NDArray[np.float64], dt: float):  # type: ignore[no-untyped-def]
    """Modal form of a batch: eigenvalues λ, V, V⁻¹B and the per-design eigenvector condition.

    Returns ``(mu, beta, v, cond)`` with ``mu = e^{λΔt}`` and ``beta = V⁻¹Γ`` computed as
    ``(e^{λΔt} − 1)/λ · V⁻¹B`` (Δt where λ = 0), i.e. the same exact Φ = V e^{ΛΔt} V⁻¹, Γ.
    """
    lam, v = batched_eig(a)
    with np.errstate(all="ignore"):
        finite = np.all(np.isfinite(v), axis=(-2, -1))
        cond = np.full(finite.shape, np.inf)
        cond[finite] = np.linalg.cond(v[finite])
    ok = cond < _MODAL_COND_LIMIT
    vinv = np.where(ok[..., None, None], batched_solve(v, np.eye(v.shape[-1]), check_condition=False), 0.0)
    ldt = lam * dt
    mu = np.exp(ldt)
    with np.errstate(all="ignore"):
        factor = np.where(lam == 0, dt, np.expm1(ldt) / np.where(lam == 0, 1.0, lam))
    beta = factor[..., :, None] * (vinv @ b)
    return lam, mu, beta, v, ok


def _modal_states(
    mu: NDArray[np.complex128], beta: NDArray[np.complex128], u: NDArray[np.float64]
) -> tuple[NDArray[np.complex128], int, int]:
    """Modal states of z[k+1] = μ ⊙ z[k] + β u[k], z[0] = 0, for k = 1..S (S = u.shape[-1]).

    mu (b, K), beta (b, K, r), u (r, S). The S steps are cut into ``nblk`` blocks of ``block``
    steps (zero-padded at the end). Returns ``(zb, block, nblk)`` with
    ``zb[j, :, :, c] = z[c·block + j + 1]`` of shape (block, b, K, nblk): the within-block index
    comes first so that each step of the loops touches contiguous memory.
    """
    r, steps = u.shape
    block = max(1, int(math.ceil(math.sqrt(steps))))
    nblk = -(-steps // block)
    up = np.zeros((r, nblk * block))
    up[:, :steps] = u
    ub = np.ascontiguousarray(up.reshape(r, nblk, block).transpose(2, 0, 1))  # (block, r, nblk), small
    zb = beta[None] @ ub[:, None]  # inputs β u, (block, b, K, nblk)
    m = mu[:, :, None]
    for j in range(1, block):  # zero-initial responses of all blocks side by side, in place
        zb[j] += m * zb[j - 1]
    powers = mu[None] ** np.arange(1, block + 1)[:, None, None]  # μ^(j+1), (block, b, K)
    starts = np.empty((nblk, mu.shape[0], mu.shape[1]), dtype=complex)  # z at each block start
    starts[0] = 0.0
    last = zb[block - 1].transpose(2, 0, 1)  # zero-initial state at each block end, (nblk, b, K)
    for c in range(1, nblk):
        starts[c] = powers[block - 1] * starts[c - 1] + last[c - 1]
    zb += powers[..., None] * starts.transpose(1, 2, 0)[None]  # free responses μ^(j+1) z_c
    return zb, block, nblk


@dataclass(frozen=True)
class SimulationResult:
    """Time traces and their statistics. SI units per ``units``.

    ``peak`` (``max |y|``) and ``rms`` (√mean y²) have shape ``batch + (outputs,)`` and are taken over
    the samples with ``t >= t_from``; they are exact for the sampled trace (no interpolation
    between samples). ``traces`` is ``batch + (outputs, samples)`` or None when not kept.
    ``stable`` is False for a design with a pole in the right half plane or non-finite matrices:
    its values are NaN.

    The traces are the **exact** response (to rounding) to the piecewise-linear interpolant of
    the sampled road (see the module docstring); undamped (marginal) modes are simulated.

    Attributes
    ----------
    t : array (T,)
        Uniform sample times (s).
    road : array (r, T)
        Road displacement at each input (m).
    inputs, names, units : tuple of str
        Road input names, output names and the outputs' SI units.
    peak : array (..., p)
        ``max |y|`` over the window ``t >= t_from``, per design and output (SI units).
    rms : array (..., p)
        √mean y² over the same samples (SI units).
    stable : array of bool (...)
        False where the design was not simulated (unstable or non-finite; NaN values).
    t_from : float
        Start of the statistics window (s).
    traces : array (..., p, T) or None
        The output traces, None when run with ``keep_traces=False``.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import Network, Output, Term, simulate_network
    >>> net = Network().coordinate("x", 100.0).spring("k", "x", "road", 1e4).damper("c", "x", "road", 200.0)
    >>> accel = Output("accel", "m/s²", (Term({"x": 1.0}, 2),))
    >>> t = np.arange(2001) * 1e-3
    >>> res = simulate_network(net, [accel], t, np.interp(t, [0.1, 0.15], [0.0, 0.01])[None])
    >>> res.peak.shape, res.trace("accel").shape, bool(res.stable)
    ((1,), (2001,), True)
    >>> round(float(res.peak[res.index("accel")]), 4)  # m/s²
    1.2152
    """

    t: NDArray[np.float64]
    road: NDArray[np.float64]
    inputs: tuple[str, ...]
    names: tuple[str, ...]
    units: tuple[str, ...]
    peak: NDArray[np.float64]
    rms: NDArray[np.float64]
    stable: NDArray[np.bool_]
    t_from: float
    traces: NDArray[np.float64] | None = field(default=None, repr=False)

    def index(self, name: str) -> int:
        """Position of output ``name`` along the last axis of ``y``, ``peak`` and ``rms``."""
        return self.names.index(name)

    def trace(self, name: str) -> NDArray[np.float64]:
        """The trace of output ``name``, shape ``batch + (samples,)``."""
        if self.traces is None:
            raise ValueError("traces were not kept (keep_traces=False)")
        return self.traces[..., self.index(name), :]


def _unstable(a: NDArray[np.float64]) -> NDArray[np.bool_]:
    """A pole in the right half plane (marginal, undamped modes stay bounded and are simulated)."""
    return ~stable_matrix(a, marginal_ok=True)


def road_velocity(t: NDArray[np.float64], road: NDArray[np.float64]) -> NDArray[np.float64]:
    """Piecewise-constant road velocity (m/s) at each sample: right limits, last sample left limit."""
    u = np.diff(road, axis=-1) / np.diff(t)
    return np.concatenate([u, u[..., -1:]], axis=-1)


def check_time_grid(t: ArrayLike) -> tuple[NDArray[np.float64], float]:
    """The uniform sample times (s) and their step; InputError otherwise."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise InputError("t", t.shape, "be a 1-D array of at least 2 sample times (s)")
    dt = float(t[1] - t[0])
    if not np.all(np.isfinite(t)) or dt <= 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-9 * max(dt, abs(t[-1])):
        raise InputError("t", f"[{t[0]}, ..., {t[-1]}]", "be uniformly spaced, increasing and finite (s)")
    return t, dt


def simulate(
    ss: StateSpace,
    omap: OutputMap,
    t: ArrayLike,
    road: ArrayLike,
    *,
    t_from: float = 0.0,
    keep_traces: bool = True,
) -> SimulationResult:
    """Exact response of a batch of linear systems to piecewise-linear road displacements.

    Parameters
    ----------
    ss : state space from :meth:`Network.state_space` (road-velocity input), batch shape ``B``.
    omap : output matrices from :func:`output_map`.
    t : uniform sample times (s), shape (T,).
    road : road displacement at each input (m), shape (r, T), shared by all designs; the system
        starts at rest in its static position on ``road[:, 0]``.
    t_from : start of the statistics window (s).
    keep_traces : keep the traces (memory ``B × outputs × T`` floats) or only peak and RMS.

    Designs go through the modal recursion (:func:`_outputs_modal`) unless their eigenvector
    matrix is ill-conditioned (cond ≥ 1e8, e.g. a near-defective critically damped mode); those
    use the real recursion with Φ, Γ from :func:`discretise`. Both are the same exact solution.
    """
    t, dt = check_time_grid(t)
    road = np.asarray(road, dtype=float)
    r = ss.B.shape[-1]
    if road.shape != (r, t.size):
        raise InputError("road", road.shape, f"have shape (inputs={r}, samples={t.size})")
    if not np.all(np.isfinite(road)):
        raise InputError("road", "non-finite values", "be finite (m)")
    batch = ss.A.shape[:-2]
    nx = ss.A.shape[-1]
    nd = int(np.prod(batch)) if batch else 1
    a = ss.A.reshape(nd, nx, nx)
    bmat = ss.B.reshape(nd, nx, r)
    p = omap.C.shape[-2]
    c = np.broadcast_to(omap.C, batch + omap.C.shape[-2:]).reshape(nd, p, nx)
    d = np.broadcast_to(omap.D, batch + omap.D.shape[-2:]).reshape(nd, p, r)
    e = np.broadcast_to(omap.E, batch + omap.E.shape[-2:]).reshape(nd, p, r)
    window = t >= t_from - 1e-12 * max(1.0, abs(t_from))
    if not np.any(window):
        raise InputError("t_from", t_from, f"be at most the last sample time {t[-1]:g} s")
    finite = np.all(np.isfinite(a), axis=(-2, -1)) & np.all(np.isfinite(bmat), axis=(-2, -1))
    finite &= np.all(np.isfinite(c), axis=(-2, -1)) & np.all(np.isfinite(d) & np.isfinite(e), axis=(-2, -1))
    a_safe = np.where(finite[:, None, None], a, 0.0)
    bad = ~finite | _unstable(a_safe)
    u = road_velocity(t, road)  # (r, T)
    peak = np.full((nd, p), np.nan)
    rms = np.full((nd, p), np.nan)
    traces = np.full((nd, p, t.size), np.nan) if keep_traces else None
    per = max(1, _ELEMENTS_PER_BATCH // (t.size * max(nx, p)))
    with np.errstate(all="ignore"):
        lam, mu, beta, vec, modal_ok = _modal(a_safe, np.where(finite[:, None, None], bmat, 0.0), dt)
        groups = (np.flatnonzero(~bad & modal_ok), np.flatnonzero(~bad & ~modal_ok))
        for path, good in enumerate(groups):
            for start in range(0, good.size, per):
                idx = good[start : start + per]
                if path == 0:
                    y = _outputs_modal(lam[idx], mu[idx], beta[idx], vec[idx], c[idx], d[idx], e[idx], u, road)
                else:
                    phi, gam = discretise(a[idx], bmat[idx], dt)
                    x = _propagate(phi, (gam @ u[:, :-1]).transpose(0, 2, 1))  # (b, T, N)
                    y = c[idx] @ np.swapaxes(x, 1, 2) + d[idx] @ u + e[idx] @ road
                yw = y[..., window]
                peak[idx] = np.maximum(np.max(yw, axis=-1), -np.min(yw, axis=-1))
                rms[idx] = np.sqrt(np.einsum("bpt,bpt->bp", yw, yw) / yw.shape[-1])
                if traces is not None:
                    traces[idx] = y
    return SimulationResult(
        t=t,
        road=road,
        inputs=ss.inputs,
        names=omap.names,
        units=omap.units,
        peak=peak.reshape(batch + (p,)),
        rms=rms.reshape(batch + (p,)),
        stable=(~bad).reshape(batch),
        t_from=float(t_from),
        traces=None if traces is None else traces.reshape(batch + (p, t.size)),
    )


def _outputs_modal(lam, mu, beta, vec, c, d, e, u, road):  # type: ignore[no-untyped-def]
    """Outputs y (b, p, T) via the modal recursion, one mode of each conjugate pair.

    For a real system the modes come in conjugate pairs (LAPACK returns exact conjugates), so
    C x = Σ_{Im λ=0} C v z + 2·Re Σ_{Im λ>0} C v z: half the work of the full complex sum. The
    modal states, road velocity and road displacement are stacked so that the outputs (with their
    feedthrough D u + E x0) come from one matrix product per design.
    """
    nb, nx = lam.shape
    r, nt = u.shape
    steps = nt - 1
    order = np.argsort(np.imag(lam) < 0, axis=-1, kind="stable")  # Im λ >= 0 first
    lam = np.take_along_axis(lam, order, axis=-1)
    mu = np.take_along_axis(mu, order, axis=-1)
    beta = np.take_along_axis(beta, order[..., None], axis=-2)
    vec = np.take_along_axis(vec, order[:, None, :], axis=-1)
    nk = int(np.max(np.sum(np.imag(lam) >= 0, axis=-1)))
    weight = np.where(np.imag(lam) > 0, 2.0, np.where(np.imag(lam) == 0, 1.0, 0.0))[:, :nk]
    w = (c @ vec[:, :, :nk]) * weight[:, None, :]  # (b, p, K)
    zb, block, nblk = _modal_states(mu[:, :nk], beta[:, :nk], u[:, :steps])
    stack = np.empty((nb, 2 * nk + 2 * r, nt))
    stack[:, : 2 * nk, 0] = 0.0
    for part, rows in ((zb.real, slice(0, nk)), (zb.imag, slice(nk, 2 * nk))):
        stack[:, rows, 1:] = part.transpose(1, 2, 3, 0).reshape(nb, nk, nblk * block)[:, :, :steps]
    stack[:, 2 * nk : 2 * nk + r] = u
    stack[:, 2 * nk + r :] = road
    weights = np.concatenate([w.real, -w.imag, d, e], axis=-1)  # (b, p, 2K + 2r)
    return weights @ stack


def simulate_network(
    net: Network, outputs: Sequence[Output], t: ArrayLike, road: ArrayLike, **kwargs: object
) -> SimulationResult:
    """``simulate`` for a network and its outputs (builds state space and output map).

    Parameters
    ----------
    net : Network
        The network; parameters scalars or arrays over a batch of designs (...).
    outputs : sequence of Output
        Outputs to report, absolute ones (like a pitch angle) included.
    t : array_like (T,)
        Uniform, increasing sample times (s), at least 2.
    road : array_like (r, T)
        Road displacement (m) at each of the network's r inputs and sample, shared by all designs;
        linear between samples. The system starts at rest in its static position on ``road[:, 0]``.
    **kwargs
        ``t_from`` (float, s: start of the peak/RMS window, default 0) and ``keep_traces``
        (bool, default True) of ``simulate``.

    Returns
    -------
    SimulationResult
        Peak and RMS of shape ``batch + (p,)`` and traces ``batch + (p, T)``, SI units: **exact**
        (to rounding) for the piecewise-linear road, peak and RMS exact for the sampled trace. A
        design with a pole in the right half plane or non-finite matrices has ``stable = False``
        and NaN values (not inf: there is no trace to report); the other designs are unaffected.

    Raises
    ------
    InputError
        If ``t`` is not uniform, ``road`` has the wrong shape or non-finite values, or ``t_from`` is
        after the last sample.

    Examples
    --------
    A batch of three tyre stiffnesses (the last negative: unstable) over a 1 cm ramp:

    >>> import numpy as np
    >>> from mounttune import Network, Output, Term, simulate_network
    >>> k = np.array([1e4, 4e4, -1e4])
    >>> net = Network().coordinate("x", 100.0).spring("k", "x", "road", k).damper("c", "x", "road", 200.0)
    >>> travel = Output("deflection", "m", (Term({"x": 1.0, "road": -1.0}, 0),))
    >>> t = np.arange(2001) * 1e-3
    >>> res = simulate_network(net, [travel], t, np.interp(t, [0.1, 0.15], [0.0, 0.01])[None], keep_traces=False)
    >>> res.stable, res.peak.shape, res.traces is None
    (array([ True,  True, False]), (3, 1), True)
    >>> res.peak[:, 0].round(6)  # m
    array([0.009125, 0.008234,      nan])
    """
    ss = net.state_space(outputs)
    return simulate(ss, output_map(net, outputs, ss), t, road, **kwargs)  # type: ignore[arg-type]

