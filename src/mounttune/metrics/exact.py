"""Exact variances under white road velocity: the H2 integral by Åström's recursion, numeric and casadi.

Speed: a call forms nothing that depends only on the structure. The car's network and outputs
(``mounttune.metrics.selection.car_structure``), the transfer polynomials
(``mounttune.models.network.TransferStructure``) and the recursion for the denominator's
degree and the numerators' structural zeros (``_h2_program``) are recorded once as
straight-line programs (``mounttune.models.straightline``) and cached; a batch is replayed in
chunks of 8192 designs into rows allocated once per call, one design on Python floats.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InputError
from ..models.polynomials import Poly
from ..models.straightline import Program, Tape, Workspace
from ..models.quarter import QuarterCar
from ..road.spectrum import RoadSpectrum
from .comfort import WK_OUTPUT, WK_SOURCE, wk_polynomials
from .selection import CarStructure, car_structure

__all__ = ["astrom_recursion", "EXACT", "exact_variance", "h2_integral", "h2_integrals", "h2_integral_casadi", "hurwitz", "regular", "rescaled_descending", "steady_or_unbounded", "symbolic_variances"]


def _routh(den: NDArray[np.float64]) -> tuple[list[Any], Any, Any, Any]:
    """Åström's normalised descending coefficients of A (and the scale factors) for a batch.

    Returns ``(a, scale, w, lead)``: ``a`` as :func:`astrom_recursion` takes it, for A(wσ)/(lead·wⁿ)
    with the frequency scale ``w`` of :func:`_frequency_scale` per design.
    """
    n = den.shape[-1] - 1
    lead = den[..., n]
    w, _ = _frequency_scale(den[..., 0], lead, n)
    # dividing by the leading coefficient itself (not its magnitude) makes a_0 = 1 > 0 whatever its
    # sign, as Routh's test requires; B is scaled alike, so |B/A|² is unchanged
    a, _ = rescaled_descending([den[..., i] for i in range(n + 1)], [], 1.0 / lead, w)
    return a, 1.0 / lead, w, lead


def _frequency_scale(a0: Any, lead: Any, n: int) -> tuple[Any, Any]:
    """``(w, 1/w)``: the frequency scale w (rad/s) per design, the power of two nearest
    ``|A(0)/a_lead|^(1/n)`` (the geometric mean of the pole magnitudes) on a log scale; 1 where
    ``A(0)/a_lead`` is 0 or not finite.

    A power of two makes the rescaling of the coefficients exact (no rounding); being off the
    geometric mean by at most a factor √2·2^(1/n) costs nothing in accuracy. It is looked up by
    the binary exponent of the ratio (:func:`_scale_table`), ~5× cheaper than a fractional power.
    """
    x = np.asarray(np.abs(a0 / lead), dtype=np.float64)
    if x.ndim == 0:
        v = float(x)
        one = _scale_of(v, n) if 0.0 < v <= _MAX_FLOAT else 1.0
        return np.float64(one), np.float64(1.0 / one)
    w_of, inv_of = _scale_table(n)
    field = x.view(np.int64) >> 52  # the biased exponent (and the sign bit of a negative NaN: masked)
    field &= 0x7FF
    w, inv_w = w_of[field], inv_of[field]
    tiny = (field == 0) & (x > 0)  # a subnormal ratio (rare): its exponent from frexp
    if np.any(tiny):
        w[tiny] = [_scale_of(float(v), n) for v in x[tiny]]
        inv_w[tiny] = 1.0 / w[tiny]
    return w, inv_w


def _scale_of(x: float, n: int) -> float:
    """The frequency scale of one positive finite ratio ``x`` (:func:`_frequency_scale`), as a
    normal power of two."""
    e = math.frexp(x)[1] - 1  # floor(log2 x)
    return math.ldexp(1.0, max(-1022, math.floor(e / n + 0.5)))


@functools.lru_cache(maxsize=32)
def _scale_table(n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per biased binary exponent f of |A(0)/a_lead| (0 … 2047): w = 2^round((f − 1023)/n) and 1/w;
    1 for f = 0 (zero; a subnormal ratio is handled by :func:`_frequency_scale`) and f = 2047
    (inf, NaN)."""
    w = np.ones(2048)
    e = np.arange(1, 2047) - 1023  # the normal numbers: 2^-1022 … 2^1023
    w[1:2047] = np.ldexp(1.0, np.floor(e / n + 0.5).astype(int))
    return w, 1.0 / w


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
    metric; ``~regular`` is the "cannot be computed" case, ``hurwitz`` the "unstable" one.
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
    is not ``regular``: the one rule by which every quarter-car metric path (exact, quadrature,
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
        Hurwitz (a Routh pivot <= 0, see ``hurwitz``: no finite integral exists) or where B/A is
        not strictly proper with a nonzero direct term; NaN where A is not ``regular``
        (non-finite, zero leading coefficient, A(0) = 0) or B is not finite. Each design of the batch
        is decided on its own.

    Notes
    -----
    The frequency axis is first rescaled per design by ω_s, the power of two nearest (on a log
    scale) to ``|A(0)/a_lead|^(1/n)``, the geometric mean of the pole magnitudes, so that every
    coefficient is of order one; a power of two makes the rescaling itself exact. This keeps the
    recursion accurate to ~1e-13 relative for the degree-14 systems of the Wk-weighted 3-DOF
    quarter car (the 3-DOF car's variances equal an exact rational Lyapunov solution to ~2e-16,
    ``tests/test_exact_kernel.py``). Many designs at once: ``h2_integrals``.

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
    return h2_integrals([[num[..., i] for i in range(num.shape[-1])]], [den[..., i] for i in range(den.shape[-1])])[0]


def _numeric(c: Any) -> Any:
    """A coefficient for numpy arithmetic: arrays as they are, scalars as np.float64 (which, unlike
    Python floats, divide by zero to inf and overflow to inf under ``np.errstate``)."""
    return c if isinstance(c, np.ndarray) else np.float64(c)


def h2_integrals(
    nums: Sequence[Sequence[Any]], den: Sequence[Any], work: Workspace | None = None, factor: float | None = None
) -> list[NDArray[np.float64]]:
    """:func:`h2_integral` of several numerators B_j over one denominator A, from coefficient lists.

    Parameters
    ----------
    nums : sequence of sequences
        Per numerator, its coefficients in ascending powers of s: arrays over a batch of designs,
        scalars, or None for a structural zero (e.g. :attr:`Poly.c
        <mounttune.models.polynomials.Poly.c>`).
    den : sequence
        The denominator's coefficients alike (its last entry is the leading coefficient).
    work : Workspace, optional
        With 1-D float arrays of one length (scalars allowed), the recursion writes into the
        workspace's rows (no allocation per operation; a batch's chunks share one workspace).
    factor : float, optional
        A factor applied to every finite integral (e.g. a road level, to return variances).

    Returns
    -------
    list of array (...)
        One integral per numerator (times ``factor``) over the broadcast batch shape, with :func:`h2_integral`'s
        values, inf and NaN rules; the arithmetic is the same, operation by operation.

    Notes
    -----
    The frequency rescaling and Åström's recursion (:func:`astrom_recursion`) for a denominator
    of degree n and numerators with the given structural zeros form one straight-line program
    (``mounttune.models.straightline``), recorded once and cached: the Routh part (the
    reduction of A and its pivots) is shared by the numerators, structural zeros of B cost
    nothing, and replaying it costs one NumPy operation per arithmetic operation.
    """
    if len(den) < 2:
        raise ValueError("h2_integral: the denominator must have degree >= 1")
    if not any(getattr(c, "ndim", 0) for c in den) and not any(getattr(c, "ndim", 0) for num in nums for c in num):
        return _h2_one(nums, den, factor)
    with np.errstate(all="ignore"):
        a_c = [np.float64(0.0) if c is None else _numeric(c) for c in den]
        n = len(a_c) - 1
        arrays = [c for c in a_c if c.ndim] + [c for num in nums for c in num if getattr(c, "ndim", 0)]
        shapes = {c.shape for c in arrays}
        batch = shapes.pop() if len(shapes) == 1 else np.broadcast_shapes(*shapes)
        buffered = work is not None and len(batch) == 1 and not shapes
        lead = a_c[n]
        w, inv_w = _frequency_scale(a_c[0], lead, n)
        leaves: list[Any] = a_c + [inv_w]
        present: list[tuple[bool, ...]] = []
        direct: list[Any] = []
        coefs: list[list[Any]] = []
        for num in nums:
            c = [None if x is None else _numeric(x) for x in num]
            drop: Any = False
            for x in c[n:]:  # a direct term makes the integral infinite unless it vanishes for that design
                if x is not None:
                    drop = drop | (x != 0.0)
            c = c[:n] + [None] * (n - len(c))
            present.append(tuple(x is not None for x in c))
            leaves += [x for x in c if x is not None]
            direct.append(drop)
            coefs.append(c)
        if buffered:
            assert work is not None
            scalars = frozenset(i for i, v in enumerate(leaves) if not getattr(v, "ndim", 0))
            program = _h2_program(n, tuple(present), scalars)
            totals, pivots = program.function(leaves, work.rows(program.registers, batch[0]))
        else:
            totals, pivots = _h2_program(n, tuple(present), None).function(leaves)
        stable = pivots[0] > 0
        total_pivots = pivots[0]
        for p in pivots[1:]:
            stable &= p > 0  # a NaN pivot is not > 0
            total_pivots = total_pivots + p
        # Designs that pass this cheap screen need no further check: a non-finite coefficient of A
        # reaches the Routh table as a non-finite pivot (or a zero one), a zero leading coefficient
        # makes every pivot NaN and A(0) = 0 the last pivot 0; a non-finite coefficient of B makes
        # the total non-finite (IEEE arithmetic keeps NaN and inf through the recursion). The others
        # (few: the screen is conservative) get the rules of h2_integral one by one.
        screened = stable & np.isfinite(total_pivots)
        out = []
        for total, drop, c in zip(totals, direct, coefs):
            value = total * w  # a new array (total may be a row of the workspace)
            if not (isinstance(value, np.ndarray) and value.shape == batch):
                value = np.array(np.broadcast_to(value, batch), dtype=np.float64)
            if factor is not None:
                value *= factor
            good = screened & np.isfinite(value)
            if drop is not False:
                good &= ~drop
            if not np.all(good):
                _classify(value, ~np.broadcast_to(good, batch), a_c, c, stable, drop)
            out.append(value)
        return out


def _classify(value: NDArray[np.float64], rows: NDArray[np.bool_], den: Sequence[Any], num: Sequence[Any], stable: Any, drop: Any) -> None:
    """Set ``value[rows]`` by :func:`h2_integral`'s rules: NaN where A is not ``regular`` or a
    coefficient of B (``num``, its first n) is not finite, else inf where A is not Hurwitz
    (``stable`` False) or B has a direct term (``drop``), else the value as it is."""
    shape = value.shape

    def at(x: Any) -> Any:
        return np.broadcast_to(x, shape)[rows]

    lead, a0 = at(den[-1]), at(den[0])
    nan = ~((lead != 0) & (a0 != 0))
    for c in list(den) + [x for x in num if x is not None]:
        nan |= ~np.isfinite(at(c))
    infinite = ~at(stable) | at(drop)
    value[rows] = np.where(nan, np.nan, np.where(infinite, np.inf, value[rows]))


def _h2_one(nums: Sequence[Sequence[Any]], den: Sequence[Any], factor: float | None) -> list[NDArray[np.float64]]:
    """``h2_integrals`` for one design (every coefficient a scalar): the same program and the
    same rules, run on Python floats (a NumPy call per scalar would cost more than the integral).

    Python floats follow IEEE arithmetic like NumPy's (overflow to inf, inf − inf = NaN) except
    that a division by zero raises; then the program is run again on NumPy scalars.
    """
    a_c = [0.0 if c is None else float(c) for c in den]
    n = len(a_c) - 1
    lead, a0 = a_c[n], a_c[0]
    regular_den = all(math.isfinite(c) for c in a_c) and lead != 0.0 and a0 != 0.0
    x = abs(a0 / lead) if lead != 0.0 else math.inf
    w = _scale_of(x, n) if 0.0 < x <= _MAX_FLOAT else 1.0
    inv_w = 1.0 / w
    leaves: list[Any] = a_c + [inv_w]
    present: list[tuple[bool, ...]] = []
    infinite: list[bool] = []
    finite_num: list[bool] = []
    for num in nums:
        c = [None if v is None else float(v) for v in num]
        infinite.append(any(v is not None and v != 0.0 for v in c[n:]))
        c = c[:n] + [None] * (n - len(c))
        present.append(tuple(v is not None for v in c))
        leaves += [v for v in c if v is not None]
        finite_num.append(all(math.isfinite(v) for v in c if v is not None))
    program = _h2_program(n, tuple(present), None)
    try:
        totals, pivots = program.function(leaves)
    except ZeroDivisionError:
        with np.errstate(all="ignore"):
            totals, pivots = program.function([np.float64(v) for v in leaves])
    stable = all(p > 0 for p in pivots)
    out = []
    for total, drop, finite in zip(totals, infinite, finite_num):
        if not (regular_den and finite):
            value = math.nan
        elif not stable or drop:
            value = math.inf
        else:
            value = float(total) * w
            if factor is not None:
                value = value * factor
        out.append(np.array(value))
    return out


_MAX_FLOAT = float(np.finfo(np.float64).max)


@functools.lru_cache(maxsize=128)
def _h2_program(n: int, present: tuple[tuple[bool, ...], ...], scalars: frozenset[int] | None) -> Program:
    """The recorded H2 recursion for a denominator of degree ``n`` and numerators whose ascending
    coefficients 0..n−1 are present (True) or structural zeros (False).

    Leaves: A's coefficients (ascending, n + 1), 1/w (w the frequency scale, a power of two, so
    that multiplying by 1/w is dividing by w exactly), then each numerator's present coefficients
    (ascending). Returns ``(totals, pivots)``: per numerator Σ β_k²/(2α_k) (the integral over w,
    for a Hurwitz A), and the Routh pivots of A.
    """
    tape = Tape()
    den = [tape.leaf() for _ in range(n + 1)]
    inv_w = tape.leaf()
    nums = [[tape.leaf() if p else None for p in pattern] for pattern in present]
    a, bs = rescaled_descending(den, nums, 1.0 / den[n], inv_w, multiply=True)
    totals = []
    _, pivots = astrom_recursion(a, [None] * (n + 1))
    for b in bs:
        total, _ = astrom_recursion(a, b)  # the reduction of A is the same: shared on the tape
        totals.append(total)
    return tape.compile((totals, pivots), "h2", scalars)


def rescaled_descending(
    den: Sequence[Any], nums: Sequence[Sequence[Any]], scale: Any, w: Any, multiply: bool = False
) -> tuple[list[Any], list[list[Any]]]:
    """Åström's coefficient lists for A(wσ)·scale/wⁿ and each B_j(wσ)·scale/wⁿ (any arithmetic).

    ``den`` (n+1) and each of ``nums`` (n) are ascending coefficients (None: a structural zero);
    returns ``a`` = [a_0 … a_n] and per numerator ``b`` = [None, b_1 … b_n] in descending powers,
    as :func:`astrom_recursion` takes them. With ``multiply``, ``w`` is given as its reciprocal.
    """
    n = len(den) - 1
    a: list[Any] = []
    bs: list[list[Any]] = [[None] for _ in nums]  # placeholder for b_0 (unused)
    for i in range(n + 1):
        a.append(den[n - i] * scale)
        if i >= 1:
            for b, num in zip(bs, nums):
                b.append(None if num[n - i] is None else num[n - i] * scale)
        scale = scale * w if multiply else scale / w
    return a, bs


def astrom_recursion(a: list[Any], b: list[Any]) -> tuple[Any, list[Any]]:
    """The core of Åström's recursion, for any arithmetic (numpy arrays, casadi expressions or the
    symbols of ``mounttune.models.straightline``).

    ``a`` = [a_0 … a_n] are the descending coefficients of A with a_0 > 0, ``b`` = [unused, b_1 … b_n]
    those of B (degree ≤ n − 1; None for a structural zero). Returns ``(Σ β_k²/(2 α_k), pivots)``:
    the integral (1/2π)∫|B/A|²dω if A is Hurwitz, which holds exactly when every Routh pivot is
    positive.
    """
    n = len(a) - 1
    total: Any = None
    pivots: list[Any] = []
    for k in range(n, 0, -1):
        a1 = a[1]
        pivots.append(a1)
        alpha = a[0] / a1
        beta = None if b[1] is None else b[1] / a1
        if beta is not None:
            term = beta * beta / (2.0 * alpha)
            total = term if total is None else total + term
        a, b = (
            [a[i + 1] if i % 2 == 0 or i + 2 > k else a[i + 1] - alpha * a[i + 2] for i in range(k)],
            [b[0]] + [b[i + 1] if i % 2 == 1 or beta is None else _minus(b[i + 1], beta * a[i + 1]) for i in range(1, k)],
        )
    pivots.append(a[0])
    return (0.0 if total is None else total), pivots


def _minus(x: Any, y: Any) -> Any:
    """``x − y`` with None a structural zero."""
    return -y if x is None else x - y


EXACT = "exact H2"


def exact_variance(car: QuarterCar, spectrum: RoadSpectrum, outputs: Sequence[str], chunk: int = 16384) -> dict[str, NDArray[np.float64]]:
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
    chunk : int
        Most designs evaluated at once (memory and cache only; the values do not depend on it).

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
    return _exact_variance(car, spectrum, outputs, chunk)


def _exact_variance(car: QuarterCar, spectrum: RoadSpectrum, names: Sequence[str], chunk: int = 16384) -> dict[str, NDArray[np.float64]]:
    """:func:`exact_variance` without the spectrum check, ``chunk`` designs at a time (shapes and
    values as there; the chunking is for the cache only)."""
    return structure_variances(car_structure(car, names), spectrum, names, chunk)


def structure_variances(
    car: CarStructure, spectrum: RoadSpectrum, names: Sequence[str], chunk: int = 16384
) -> dict[str, NDArray[np.float64]]:
    """:func:`exact_variance` of the car given by its ``mounttune.metrics.selection.car_structure``
    for ``names``."""
    structure, values, outs, units = car
    batch, chunks = structure.chunks(values, outs, units, min(chunk, _CHUNK), buffered=True)
    work = Workspace()  # the recursion's rows, shared by the chunks

    def integrals(nums: list[Poly], den: Poly, level: float) -> list[Any]:
        # h2_integrals itself returns inf for a design whose numerator keeps a direct term
        return h2_integrals([p.c for p in nums], den.c, work, level)

    if math.prod(batch) == 1:  # one design: scalar coefficients
        _, tr = next(chunks)
        part = _variances(tr.velocity_numerator, tr.den, names, spectrum, integrals, np.inf)
        return {n: np.asarray(part[n], dtype=np.float64).reshape(batch) for n in names}
    out = {n: np.empty(math.prod(batch)) for n in names}
    for sl, tr in chunks:
        part = _variances(tr.velocity_numerator, tr.den, names, spectrum, integrals, np.inf)
        for n in names:
            out[n][sl] = np.ravel(part[n]) if np.ndim(part[n]) else part[n]
    return {n: v.reshape(batch) for n, v in out.items()}


# designs per replay of the transfer program and the recursion: the ~50 arrays alive at a time stay
# in a core's 1 MiB cache (measured on the 3-DOF car: 4096–8192 is fastest, 16384 ~1.5× slower)
_CHUNK = 8192


def _variances(
    numerator: Callable[[str], Poly | None],
    den: Poly,
    names: Sequence[str],
    spectrum: RoadSpectrum,
    integrals: Callable[[list[Poly], Poly, float], list[Any]],
    infinite: Any,
) -> dict[str, Any]:
    """The one loop behind the numeric and the casadi variances: ``(S_u/2)·‖H‖₂²`` per output.

    ``numerator(name)`` is the output's numerator over road velocity, or None where its variance
    under white road velocity is infinite (then ``infinite`` is returned); ``integrals(nums, den,
    level)`` are ``level`` times the H2 integrals of the numerators over one denominator, in the
    caller's arithmetic.
    ``body_accel_wk`` is the body acceleration with the ISO 2631-1 Wk filter appended (numerator
    and denominator multiplied by the filter's).
    """
    level = 0.5 * spectrum.white_velocity_psd  # two-sided density of the road velocity
    out: dict[str, Any] = {}
    plain: list[tuple[str, Poly]] = []
    weighted: list[tuple[str, Poly]] = []
    for n in names:
        num = numerator(WK_SOURCE if n == WK_OUTPUT else n)
        if num is None:
            out[n] = infinite
        elif n == WK_OUTPUT:
            weighted.append((n, num * wk_polynomials()[0]))
        else:
            plain.append((n, num))
    for group, d in ((plain, den), (weighted, den * wk_polynomials()[1] if weighted else den)):
        if group:
            for (n, _), value in zip(group, integrals([p for _, p in group], d, level)):
                out[n] = value
    return {n: out[n] for n in names}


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
    a, (b,) = rescaled_descending(den, [num], 1.0 / lead, w)
    total, _ = astrom_recursion(a, b)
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

    return _variances(numerator, tr.den, names, spectrum, lambda nums, den, level: [level * h2_integral_casadi(list(p.c), list(den.c)) for p in nums], math.inf)
