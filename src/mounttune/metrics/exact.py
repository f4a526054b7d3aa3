"""Exact variances under white road velocity: the H2 integral by Åström's recursion, numeric and casadi."""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from ..models.network import Network, Output
from ..models.quarter import QuarterCar
from ..road.spectrum import RoadSpectrum
from .comfort import WK_OUTPUT, WK_SOURCE, wk_polynomials
from .selection import _select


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
EXACT = "exact H2"


def exact_variance(car: QuarterCar, spectrum: RoadSpectrum, outputs: Sequence[str]) -> dict[str, NDArray[np.float64]]:
    """Exact variances (SI units squared) under white road velocity; ``inf`` where unstable."""
    if not spectrum.is_white_velocity:
        raise InputError("spectrum", spectrum.describe(), "have w = 2 and no band limits for an exact H2 RMS")
    return _exact_variance(car, spectrum, outputs)


def _exact_variance(car: QuarterCar, spectrum: RoadSpectrum, names: Sequence[str]) -> dict[str, NDArray[np.float64]]:
    outs, tr = _select(car, names)
    level = 0.5 * spectrum.white_velocity_psd  # two-sided density of the road velocity
    den = tr.den.dense()
    result: dict[str, NDArray[np.float64]] = {}
    for n in names:
        src = WK_SOURCE if n == WK_OUTPUT else n
        num = tr.velocity_numerator(src)
        if num is None:
            result[n] = np.full(den.shape[:-1], np.inf)
            continue
        if n == WK_OUTPUT:
            wn, wd = wk_polynomials()
            result[n] = level * h2_integral((num * wn).dense(), (tr.den * wd).dense())
        else:
            result[n] = level * h2_integral(num.dense(), den)
    return result


# ----- symbolic H2 ---------------------------------------------------------------------------------
def h2_integral_casadi(num: Sequence[Any], den: Sequence[Any]) -> Any:
    """``(1/2π)∫|B(jω)/A(jω)|² dω`` for casadi coefficients (ascending powers; None = 0).

    The same recursion and frequency rescaling as :func:`mounttune.polynomials.h2_integral`; the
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


class _FlaggedNetwork(Network):
    """A network with symbolic parameter values whose output stationarity is given, not computed."""

    flags: dict[str, bool] = {}

    def stationary_flags(self, outputs: Sequence[Output]) -> list[bool]:  # noqa: D102
        return [self.flags[o.name] for o in outputs]


def transfer_with_flags(net: Network, outputs: Sequence[Output], flags: Mapping[str, bool]) -> Any:
    """``net.transfer(outputs)`` for symbolic values, with stationarity flags from a numeric design."""
    sym = _FlaggedNetwork(dict(net.coordinates), net.inputs, list(net.links))
    sym.flags = dict(flags)
    return sym.transfer(outputs)


def symbolic_variances(car: QuarterCar, nominal: QuarterCar, spectrum: RoadSpectrum, names: Sequence[str]) -> dict[str, Any]:
    """Variances (SI units²) of outputs ``names`` of a car with casadi parameters, white road velocity.

    ``nominal`` (numeric, same structure) supplies the stationarity of each output and the check
    that no numerator has a direct term.
    """
    wanted = sorted({WK_SOURCE if n == WK_OUTPUT else n for n in names})
    nnet = nominal.network()
    nouts = [o for o in nominal.outputs(nnet) if o.name in wanted]
    flags = dict(zip((o.name for o in nouts), nnet.stationary_flags(nouts)))
    ntr = nnet.transfer(nouts)
    net = car.network()
    outs = [o for o in car.outputs(net) if o.name in wanted]
    tr = transfer_with_flags(net, outs, flags)
    level = 0.5 * spectrum.white_velocity_psd
    wn, wd = wk_polynomials()
    out: dict[str, Any] = {}
    for n in names:
        src = WK_SOURCE if n == WK_OUTPUT else n
        num = tr.velocity_numerator(src)
        if num is None:
            out[n] = math.inf
            continue
        den = tr.den
        nnum = ntr.velocity_numerator(src)
        if nnum is None:
            raise RuntimeError(f"output {src!r}: the nominal car has no velocity numerator but the symbolic network has one (inconsistent stationarity flags)")
        deg = ntr.den.degree
        extra = [c for c in nnum.c[deg:] if c is not None]
        if any(abs(float(np.ravel(c)[0])) > 0 for c in extra):
            out[n] = math.inf
            continue
        num = type(num)(num.c[:deg])
        if n == WK_OUTPUT:
            num, den = num * wn, den * wd
        out[n] = level * h2_integral_casadi(list(num.c), list(den.c))
    return out
