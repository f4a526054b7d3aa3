"""Exact variances under white road velocity: the H2 integral by Åström's recursion, numeric and casadi."""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..models.polynomials import Poly
from ..models.quarter import QuarterCar
from ..road.spectrum import RoadSpectrum
from .comfort import WK_OUTPUT, WK_SOURCE, wk_polynomials
from .selection import select_outputs

__all__ = ["astrom_recursion", "EXACT", "exact_variance", "h2_integral", "h2_integral_casadi", "hurwitz", "regular", "rescaled_descending", "steady_or_unbounded", "symbolic_variances"]


def _routh(den: NDArray[np.float64]) -> tuple[list[Any], Any, Any, Any]:
    """Åström's normalised descending coefficients of A (and the scale factors) for a batch.

    Returns ``(a, scale, w, lead)``: ``a`` as :func:`astrom_recursion` takes it, for A(wσ)/(lead·wⁿ)
    with the frequency scale ``w = |A(0)/a_lead|^(1/n)`` per design (1 where that is not finite or 0).
    """
    n = den.shape[-1] - 1
    lead = den[..., n]
    w = np.abs(den[..., 0] / lead) ** (1.0 / n)
    w = np.where((w > 0) & np.isfinite(w), w, 1.0)
    # dividing by the leading coefficient itself (not its magnitude) makes a_0 = 1 > 0 whatever its
    # sign, as Routh's test requires; B is scaled alike, so |B/A|² is unchanged
    a, _ = rescaled_descending([den[..., i] for i in range(n + 1)], [0.0] * n, 1.0 / lead, w)
    return a, 1.0 / lead, w, lead


def _all_positive(pivots: Sequence[Any], shape: tuple[int, ...]) -> NDArray[np.bool_]:
    stable = np.ones(shape, dtype=bool)
    for pivot in pivots:
        stable &= np.asarray(pivot > 0)
    return stable


def regular(den: ArrayLike) -> NDArray[np.bool_]:
    """True (batch shape) where a transfer denominator A (ascending coefficients, (..., n+1)) is usable.

    False where a coefficient is not finite (a NaN or inf parameter, or overflow), the leading
    coefficient is 0 (a zero mass: the network's order drops) or A(0) = 0 (a singular stiffness
    matrix, e.g. k3 = 0: the network has no static position). Such designs get NaN from every
    metric; ``~regular`` is the "cannot be computed" case, :func:`hurwitz` the "unstable" one.
    """
    den = np.asarray(den, dtype=float)
    with np.errstate(all="ignore"):
        return np.all(np.isfinite(den), axis=-1) & (den[..., -1] != 0) & (den[..., 0] != 0)


def hurwitz(den: ArrayLike) -> NDArray[np.bool_]:
    """True (batch shape) where every root of A(s) lies in the open left half plane.

    ``den`` (..., n+1) holds ascending coefficients. The test is Routh's: every pivot of the Routh
    table (the same pivots as in :func:`h2_integral`'s recursion, on the same frequency-rescaled
    coefficients) is > 0. Non-finite coefficients and a zero leading coefficient (the degree is
    that of the array) give False. O(n²) elementwise operations.

    >>> hurwitz(np.array([[2.0, 3.0, 1.0], [-2.0, -1.0, 1.0]]))  # (s+1)(s+2), (s+1)(s-2)
    array([ True, False])
    """
    den = np.asarray(den, dtype=float)
    with np.errstate(all="ignore"):
        a, _, _, _ = _routh(den)
        _, pivots = astrom_recursion(a, [0.0] * len(a))
        return _all_positive(pivots, den.shape[:-1]) & np.all(np.isfinite(den), axis=-1) & (den[..., -1] != 0)


def steady_or_unbounded(values: ArrayLike, den: ArrayLike) -> NDArray[np.float64]:
    """``values`` where the design of ``den`` is stable, ``inf`` where it is unstable, NaN where it
    is not :func:`regular`: the one rule by which every quarter-car metric path (exact, quadrature,
    frequency response) reports designs that have no steady state or cannot be computed.

    ``den`` (..., n+1) broadcasts against ``values`` by its batch shape (leading axes).
    """
    den = np.asarray(den, dtype=float)
    v = np.asarray(values)
    ok, stable = regular(den), hurwitz(den)
    extra = (None,) * (v.ndim - ok.ndim)
    return np.asarray(np.where(ok[(...,) + extra], np.where(stable[(...,) + extra], v, np.inf), np.nan))


def h2_integral(num: NDArray[np.float64], den: NDArray[np.float64]) -> NDArray[np.float64]:
    """Exact ``(1/2π)∫|B(jω)/A(jω)|² dω`` for batches of rational functions, by Åström's recursion.

    Parameters
    ----------
    num : array (..., m+1)
        Numerator coefficients B, ascending powers of s; leading axes are a batch of designs.
    den : array (..., n+1)
        Denominator coefficients A, ascending powers of s, leading coefficient nonzero. The batch
        axes of ``num`` and ``den`` broadcast against each other.

    Returns
    -------
    array (...)
        The integral, **exact** (to rounding; no quadrature), over the broadcast batch shape. Its
        unit is that of (B/A)² times rad/s (1/s when B/A is dimensionless). ``inf`` where A is not
        Hurwitz (a Routh pivot <= 0, see :func:`hurwitz`: no finite integral exists) or where B/A is
        not strictly proper with a nonzero direct term; NaN where A is not :func:`regular`
        (non-finite, zero leading coefficient, A(0) = 0) or B is not finite. Each design of the batch
        is decided on its own.

    Notes
    -----
    The frequency axis is first rescaled per design by ``ω_s = |A(0)/a_lead|^(1/n)`` (the geometric mean
    of the pole magnitudes) so that every coefficient is of order one; this keeps the recursion
    accurate to ~1e-13 relative for the degree-14 systems of the Wk-weighted 3-DOF quarter car.

    Examples
    --------
    ``1/(s + 1)`` has ‖H‖₂² = 1/2; ``1/(s − 1)`` is unstable (inf); ``1/s`` has A(0) = 0 (NaN).
    For ``1/(s² + 2ζω s + ω²)`` the integral is ``1/(4ζω³)``:

    >>> import numpy as np
    >>> from mounttune import h2_integral
    >>> h2_integral(np.array([1.0]), np.array([[1.0, 1.0], [-1.0, 1.0], [0.0, 1.0]]))
    array([0.5, inf, nan])
    >>> round(float(h2_integral(np.array([1.0]), np.array([4.0, 0.4, 1.0]))), 12)  # ζ = 0.1, ω = 2
    0.3125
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
        a, scale, w, _ = _routh(den)
        _, b = rescaled_descending([den[..., i] for i in range(n + 1)], [num[..., i] for i in range(n)], scale, w)
        total, pivots = astrom_recursion(a, b)
        stable = _all_positive(pivots, batch)
        result = np.where(stable & ~direct, total * w, np.inf)
        bad = ~regular(den) | ~np.all(np.isfinite(num), axis=-1)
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
EXACT = "exact H2"


def exact_variance(car: QuarterCar, spectrum: RoadSpectrum, outputs: Sequence[str]) -> dict[str, NDArray[np.float64]]:
    """Exact variances (SI units squared) under white road velocity; ``inf`` where unstable.

    Each variance is ``(S_u/2)·‖H_u‖₂²`` with S_u the spectrum's single-sided road-velocity PSD
    (:attr:`RoadSpectrum.white_velocity_psd`) and ‖H_u‖₂² the :func:`h2_integral` of the output's
    transfer function from road velocity. ``body_accel_wk`` is the body acceleration weighted by
    the ISO 2631-1 Wk filter.

    Parameters
    ----------
    car : QuarterCar
        The quarter car; each parameter (kg, N/m, N·s/m) a scalar or an array over a batch of
        designs, the batch shape being their broadcast shape (...).
    spectrum : RoadSpectrum
        A white-velocity spectrum (waviness w = 2, no band limits; :attr:`RoadSpectrum.is_white_velocity`).
    outputs : sequence of str
        Output names of the car's structure (:meth:`QuarterCar.output_names`) and/or ``body_accel_wk``.

    Returns
    -------
    dict of str to array (...)
        Per output, the variance in its SI unit squared (N², m², (m/s²)²), over the batch shape
        (a 0-d value for a single design). **Exact** (H2 by Åström's recursion, ~1e-12 relative).
        ``inf`` for a design that is unstable (no stationary response), and for every computable
        design for an output whose variance is infinite under white road velocity
        (``contact_force_total`` and ``wheel_accel``: the tyre damper feeds road velocity straight
        through); NaN for a design that cannot be computed (a NaN or inf parameter, a zero mass,
        k3 = 0). The other designs of the batch are unaffected.

    Raises
    ------
    InputError
        If ``spectrum`` is not white in road velocity (use :func:`rms`, which switches to
        quadrature), or an output name is unknown for the car's motor position.

    Examples
    --------
    >>> import numpy as np
    >>> from mounttune import RoadSpectrum, exact_variance, preset
    >>> car = preset("seed-low", "suspended", k3=np.array([32000.0, -1000.0, 0.0]))
    >>> var = exact_variance(car, RoadSpectrum.iso("C", 20.0), ["contact_force", "wheel_accel"])
    >>> np.round(np.sqrt(var["contact_force"]), 3)  # RMS (N): stable, unstable, k3 = 0
    array([679.041,     inf,     nan])
    >>> var["wheel_accel"]
    array([inf, inf, nan])
    """
    if not spectrum.is_white_velocity:
        raise InputError("spectrum", spectrum.describe(), "have w = 2 and no band limits for an exact H2 RMS")
    return _exact_variance(car, spectrum, outputs)


def _exact_variance(car: QuarterCar, spectrum: RoadSpectrum, names: Sequence[str]) -> dict[str, NDArray[np.float64]]:
    _, tr = select_outputs(car, names)
    shape = tr.den.dense().shape[:-1]
    # h2_integral itself returns inf for a design whose numerator keeps a direct term
    return _variances(tr.velocity_numerator, tr.den, names, spectrum, lambda num, den: h2_integral(num.dense(), den.dense()), np.full(shape, np.inf))


def _variances(
    numerator: Callable[[str], Poly | None],
    den: Poly,
    names: Sequence[str],
    spectrum: RoadSpectrum,
    integral: Callable[[Poly, Poly], Any],
    infinite: Any,
) -> dict[str, Any]:
    """The one loop behind the numeric and the casadi variances: ``(S_u/2)·‖H‖₂²`` per output.

    ``numerator(name)`` is the output's numerator over road velocity, or None where its variance
    under white road velocity is infinite (then ``infinite`` is returned); ``integral(num, den)`` is
    the H2 integral in the caller's arithmetic. ``body_accel_wk`` is the body acceleration with the
    ISO 2631-1 Wk filter appended (numerator and denominator multiplied by the filter's).
    """
    level = 0.5 * spectrum.white_velocity_psd  # two-sided density of the road velocity
    wn, wd = wk_polynomials()
    out: dict[str, Any] = {}
    for n in names:
        num = numerator(WK_SOURCE if n == WK_OUTPUT else n)
        if num is None:
            out[n] = infinite
        elif n == WK_OUTPUT:
            out[n] = level * integral(num * wn, den * wd)
        else:
            out[n] = level * integral(num, den)
    return out


# ----- symbolic H2 ---------------------------------------------------------------------------------
def h2_integral_casadi(num: Sequence[Any], den: Sequence[Any]) -> Any:
    """``(1/2π)∫|B(jω)/A(jω)|² dω`` for casadi coefficients (ascending powers; None = 0).

    The same recursion and frequency rescaling as :func:`mounttune.metrics.exact.h2_integral`; the
    caller guarantees a Hurwitz A (IPOPT stays inside the bounds, where the network is damped) and a
    strictly proper B/A (higher numerator coefficients are dropped: check them first).
    """
    import casadi as ca

    den = [0.0 if c is None else c for c in den]
    n = len(den) - 1
    num = [0.0 if c is None else c for c in num][:n]
    num = num + [0.0] * (n - len(num))
    lead = den[n]
    w = ca.fabs(den[0] / lead) ** (1.0 / n)
    total, _ = astrom_recursion(*rescaled_descending(den, num, 1.0 / lead, w))
    return total * w


def symbolic_variances(car: QuarterCar, nominal: QuarterCar, spectrum: RoadSpectrum, names: Sequence[str]) -> dict[str, Any]:
    """Variances (SI units²) of outputs ``names`` of a car with casadi parameters, white road velocity.

    ``nominal`` (numeric, same structure) supplies the stationarity of each output and the check
    that no numerator has a direct term.
    """
    wanted = sorted({WK_SOURCE if n == WK_OUTPUT else n for n in names})
    nnet = nominal.network()
    ntr = nnet.transfer([o for o in nominal.outputs(nnet) if o.name in wanted])
    net = car.network()
    tr = net.transfer([o for o in car.outputs(net) if o.name in wanted], stationary=ntr.stationary)
    deg = ntr.den.degree

    def numerator(src: str) -> Poly | None:
        num, nominal_num = tr.velocity_numerator(src), ntr.velocity_numerator(src)
        if num is None or nominal_num is None:
            return None
        if any(c is not None and abs(float(np.ravel(c)[0])) > 0 for c in nominal_num.c[deg:]):
            return None  # a direct road-velocity term: infinite variance
        # coefficients at and above the denominator's degree are structurally present but zero for
        # this topology (checked on the nominal design): drop them before the recursion
        return Poly(num.c[:deg])

    return _variances(numerator, tr.den, names, spectrum, lambda num, den: h2_integral_casadi(list(num.c), list(den.c)), math.inf)
