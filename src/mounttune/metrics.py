"""Response metrics of quarter cars: sine-road frequency responses, peaks, RMS over a road spectrum.

Every function takes a :class:`~mounttune.quarter.QuarterCar` whose parameters may be arrays over a
batch of designs, and returns arrays over that batch: no Python loop per design or per frequency.

How each number is obtained, and how accurate it is:

* frequency responses: the transfer polynomials evaluated at s = j2πf (exact to rounding);
* peaks: the maximum over a log-spaced grid, refined by four rounds of bracketed grid search on
  the same exact response (frequency resolution ≈ 1e-8 relative; the value is exact to rounding
  at that frequency);
* RMS under white road velocity (ISO 8608, w = 2, no band): **exact** H2 integrals
  (:func:`mounttune.polynomials.h2_integral`), agreeing with scipy's Lyapunov solution to ~1e-12;
* RMS under band-limited or w ≠ 2 spectra: **approximate**, Gauss–Legendre quadrature on
  log-frequency panels, doubled until two successive estimates agree; the stated relative error
  bound is that difference plus any power-law tail estimate beyond the integration range.

The tyre damper c1 passes road velocity straight into the total tyre force and the wheel
acceleration, so under *white* road velocity their variance is infinite. mounttune never
truncates that silently: ``contact_force`` is the tyre *spring* force k1·(x1 − x0), the dynamic tyre
load of the classic quarter-car literature (finite, exact); ``contact_force_total`` (the seed's Ft)
and ``wheel_accel`` are reported as ``inf`` under a white spectrum and are finite (quadrature)
under a band-limited one. With the seed's c1 = 50 N·s/m the damper part is ~1 % of the variance in
the ISO band at 20 m/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterator, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .comfort import comfort_reaction, wk_polynomials
from .errors import InputError, check_positive
from .network import Output, Transfer
from .polynomials import Poly, h2_integral
from .quarter import PARAMETERS, QuarterCar
from .road import RoadSpectrum

WK_OUTPUT = "body_accel_wk"
WK_SOURCE = "body_accel"
EXACT = "exact H2"
QUADRATURE = "quadrature"


# ----- helpers ----------------------------------------------------------------------------------
def _batch_shape(car: QuarterCar) -> tuple[int, ...]:
    return np.broadcast_shapes(*(np.shape(getattr(car, k)) for k in PARAMETERS))


def _expanded(car: QuarterCar, axes: int = 1) -> QuarterCar:
    """The car with a trailing broadcast axis on every parameter (for a frequency axis)."""
    return car.with_(**{k: np.asarray(getattr(car, k), dtype=float)[(...,) + (None,) * axes] for k in PARAMETERS})


def _select(car: QuarterCar, names: Sequence[str] | None) -> tuple[list[Output], Transfer]:
    net = car.network()
    outs = car.outputs(net)
    if names is not None:
        known = {o.name for o in outs}
        wanted = [n for n in names if n != WK_OUTPUT]
        if WK_OUTPUT in names and WK_SOURCE not in wanted:
            wanted.append(WK_SOURCE)
        for n in wanted:
            if n not in known:
                raise InputError("output", n, f"be one of {', '.join(sorted(known | {WK_OUTPUT}))} for the {car.motor} motor")
        outs = [o for o in outs if o.name in wanted]
    return outs, net.transfer(outs)


def _chunks(car: QuarterCar, size: int) -> Iterator[tuple[slice, QuarterCar]]:
    """Split a 1-D batch of designs into chunks small enough to stay in cache."""
    shape = _batch_shape(car)
    n = int(np.prod(shape)) if shape else 1
    if len(shape) > 1:
        flat = car.with_(**{k: np.broadcast_to(getattr(car, k), shape).ravel() for k in PARAMETERS})
        yield from _chunks(flat, size)
        return
    if n <= size or not shape:
        yield slice(None), car
        return
    arrays = {k: np.broadcast_to(np.asarray(getattr(car, k), dtype=float), shape) for k in PARAMETERS}
    for start in range(0, n, size):
        sl = slice(start, min(n, start + size))
        yield sl, car.with_(**{k: v[sl] for k, v in arrays.items()})


# ----- frequency response -----------------------------------------------------------------------
@dataclass(frozen=True)
class Peak:
    """Largest steady-state amplitude in the swept band and the frequency where it occurs."""

    value: NDArray[np.float64]
    frequency_hz: NDArray[np.float64]
    at_band_edge: NDArray[np.bool_]


@dataclass(frozen=True)
class FrequencyResponse:
    """Steady-state amplitudes for a sine road of amplitude ``road_amplitude`` (m).

    ``amplitude[name]`` has shape ``batch + (F,)``, SI units given by ``units[name]``.
    """

    freqs_hz: NDArray[np.float64]
    road_amplitude: float
    amplitude: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    car: QuarterCar
    transfer: Transfer = field(repr=False)

    def gain(self, name: str, freqs_hz: ArrayLike) -> NDArray[np.float64]:
        """Amplitude of ``name`` at arbitrary frequencies; freqs broadcast against ``batch + (F,)``."""
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        src = WK_SOURCE if name == WK_OUTPUT else name
        with np.errstate(all="ignore"):
            g = np.abs(self.transfer.num[src](s) / self.transfer.den(s)) * self.road_amplitude
        if name == WK_OUTPUT:
            wn, wd = wk_polynomials()
            g = g * np.abs(wn(s) / wd(s))
        return g

    def peaks(self, rounds: int = 4, points: int = 33) -> dict[str, Peak]:
        """Peak amplitude and its frequency for every output, refined around the grid maximum."""
        f = self.freqs_hz
        out: dict[str, Peak] = {}
        for name, amp in self.amplitude.items():
            i = np.argmax(np.where(np.isnan(amp), -np.inf, amp), axis=-1)
            edge = (i == 0) | (i == f.size - 1)
            lo = f[np.maximum(i - 1, 0)]
            hi = f[np.minimum(i + 1, f.size - 1)]
            best_f = f[i]
            best_v = np.take_along_axis(amp, i[..., None], axis=-1)[..., 0]
            u = np.linspace(0.0, 1.0, points)
            for _ in range(rounds):
                grid = lo[..., None] * (hi / lo)[..., None] ** u  # log-spaced bracket
                vals = self.gain(name, grid)
                j = np.argmax(np.where(np.isnan(vals), -np.inf, vals), axis=-1)
                best_f = np.take_along_axis(grid, j[..., None], axis=-1)[..., 0]
                best_v = np.take_along_axis(vals, j[..., None], axis=-1)[..., 0]
                lo = np.take_along_axis(grid, np.maximum(j - 1, 0)[..., None], axis=-1)[..., 0]
                hi = np.take_along_axis(grid, np.minimum(j + 1, points - 1)[..., None], axis=-1)[..., 0]
            shape = _batch_shape(self.car)
            out[name] = Peak(best_v.reshape(shape), best_f.reshape(shape), edge.reshape(shape))
        return out


def frequency_response(
    car: QuarterCar,
    freqs_hz: ArrayLike | None = None,
    amplitude: float = 0.005,
    outputs: Sequence[str] | None = None,
    fmin: float = 0.5,
    fmax: float = 30.0,
    points: int = 2000,
) -> FrequencyResponse:
    """Steady-state output amplitudes for a sine road of ``amplitude`` (m), the seed's 5 mm default.

    Frequencies are ``freqs_hz`` (Hz) or ``points`` log-spaced values in [fmin, fmax]. Returns
    amplitudes of shape ``batch + (F,)``; an unstable design gives its (meaningless but finite)
    forced response, so use :func:`is_stable` to filter.
    """
    check_positive("amplitude", amplitude, "m")
    if freqs_hz is None:
        fmin = check_positive("fmin", fmin, "Hz")
        fmax = check_positive("fmax", fmax, "Hz")
        if not fmin < fmax:
            raise InputError("fmin", fmin, f"be < fmax ({fmax} Hz)")
        freqs = np.geomspace(fmin, fmax, int(points))
    else:
        freqs = np.asarray(freqs_hz, dtype=float)
    names = [n for n in outputs] if outputs is not None else None
    outs, tr = _select(_expanded(car), names)
    s = 2j * np.pi * freqs
    with np.errstate(all="ignore"):
        den = tr.den(s)
        amp = {o.name: np.abs(tr.num[o.name](s) / den) * amplitude for o in outs}
    if names is None or WK_OUTPUT in names:
        wn, wd = wk_polynomials()
        amp[WK_OUTPUT] = amp[WK_SOURCE] * np.abs(wn(s) / wd(s))
    if names is not None:
        amp = {n: amp[n] for n in names}
    shape = _batch_shape(car) + freqs.shape
    amp = {n: np.broadcast_to(a, shape) for n, a in amp.items()}
    units = {o.name: o.unit for o in outs} | {WK_OUTPUT: "m/s²"}
    return FrequencyResponse(freqs, amplitude, amp, {n: units[n] for n in amp}, car, tr)


def modes(car: QuarterCar) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Natural frequencies (Hz) and damping ratios of a single design, sorted by frequency."""
    net = car.network()
    ss = net.state_space(car.outputs(net)[:1])
    lam = np.linalg.eigvals(ss.A)
    lam = lam[np.imag(lam) >= 0]
    wn = np.abs(lam)
    order = np.argsort(wn)
    return wn[order] / (2 * np.pi), -np.real(lam[order]) / wn[order]


# ----- RMS over a road spectrum -----------------------------------------------------------------
@dataclass(frozen=True)
class RmsResult:
    """RMS values (SI units) of outputs over a road spectrum, with how each was obtained.

    ``method[name]`` is ``"exact H2"`` or ``"quadrature"``; ``rel_error[name]`` bounds the relative
    error of quadrature values (0 for exact ones, which are accurate to ~1e-12).
    """

    values: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    method: dict[str, str]
    rel_error: dict[str, float]
    spectrum: RoadSpectrum
    static_load: NDArray[np.float64]

    def road_holding(self) -> dict[str, NDArray[np.float64]]:
        """RMS dynamic tyre load over the static load and the Gaussian probability of lift-off.

        Lift-off happens when the dynamic load falls below −(static load); for a zero-mean
        Gaussian dynamic load of standard deviation σ that has probability Φ(−F_static/σ).
        Uses ``contact_force`` (the tyre spring force; see the module docstring).
        """
        sigma = self.values["contact_force"]
        ratio = sigma / self.static_load
        with np.errstate(divide="ignore"):
            p = 0.5 * np.vectorize(math.erfc)(1.0 / (ratio * math.sqrt(2.0)))
        return {"dynamic_load_ratio": ratio, "lift_off_probability": p}

    def comfort(self) -> str | list[str]:
        """ISO 2631-1 comfort reaction for ``body_accel_wk`` (one label or one per design)."""
        aw = np.asarray(self.values[WK_OUTPUT])
        if aw.ndim == 0:
            return comfort_reaction(float(aw))
        return [comfort_reaction(float(a)) for a in aw.ravel()]


def rms(
    car: QuarterCar,
    spectrum: RoadSpectrum,
    outputs: Sequence[str] | None = None,
    chunk: int = 16384,
    rtol: float = 1e-9,
) -> RmsResult:
    """RMS of the outputs of ``car`` (any batch shape) over ``spectrum``; see the module docstring.

    ``outputs`` defaults to every output of the structure plus ``body_accel_wk``.
    """
    names = list(outputs) if outputs is not None else car.output_names() + [WK_OUTPUT]
    outs, _ = _select(car.with_(**{k: float(np.ravel(getattr(car, k))[0]) for k in PARAMETERS}), names)
    units = {o.name: o.unit for o in outs} | {WK_OUTPUT: "m/s²"}
    shape = _batch_shape(car)
    values = {n: np.empty(int(np.prod(shape)) if shape else 1) for n in names}
    rel_error = {n: 0.0 for n in names}
    for sl, sub in _chunks(car, chunk):
        if spectrum.is_white_velocity:
            part = _exact_variance(sub, spectrum, names)
        else:
            part, err = quadrature_variance(sub, spectrum, names, rtol)
            for n in names:
                rel_error[n] = max(rel_error[n], err[n])
        for n in names:
            values[n][sl] = np.sqrt(np.ravel(part[n]))
    method = {n: EXACT if spectrum.is_white_velocity else QUADRATURE for n in names}
    out = {n: v.reshape(shape) if shape else v[0] for n, v in values.items()}
    return RmsResult(out, {n: units[n] for n in names}, method, rel_error, spectrum, np.asarray(car.static_load))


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


def quadrature_variance(
    car: QuarterCar, spectrum: RoadSpectrum, names: Sequence[str], rtol: float
) -> tuple[dict[str, NDArray[np.float64]], dict[str, float]]:
    """∫ |H(j2πf)|² Gq(f) df by Gauss–Legendre on log-f panels, doubling until converged."""
    f_lo, f_hi = spectrum.frequency_band
    tails = not math.isfinite(f_hi)
    if tails:
        f_lo, f_hi = 1e-3, 1e3
    big = _expanded(car)
    outs, tr = _select(big, names)
    wn, wd = wk_polynomials()
    x_nodes, w_nodes = np.polynomial.legendre.leggauss(16)

    def integrate(panels: int) -> tuple[dict[str, NDArray[np.float64]], dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]]]:
        edges = np.linspace(math.log(f_lo), math.log(f_hi), panels + 1)
        half = 0.5 * np.diff(edges)
        x = (edges[:-1, None] + half[:, None] * (x_nodes[None, :] + 1.0)).ravel()
        wts = (half[:, None] * w_nodes[None, :]).ravel()
        f = np.exp(x)
        s = 2j * np.pi * f
        psd = spectrum.displacement_psd(f)
        with np.errstate(all="ignore"):
            den = tr.den(s)
            wk2 = np.abs(wn(s) / wd(s)) ** 2
            out, ends = {}, {}
            for n in names:
                src = WK_SOURCE if n == WK_OUTPUT else n
                g = np.abs(tr.num[src](s) / den) ** 2 * psd
                if n == WK_OUTPUT:
                    g = g * wk2
                out[n] = np.sum(g * f * wts, axis=-1)
                ends[n] = (g[..., :2], g[..., -2:])
        return out, ends

    panels = 64
    prev, _ = integrate(panels)
    while True:
        panels *= 2
        cur, ends = integrate(panels)
        err = {n: float(np.nanmax(np.abs(cur[n] - prev[n]) / np.abs(cur[n]))) if np.size(cur[n]) else 0.0 for n in names}
        if all(e <= rtol for e in err.values()) or panels >= 8192:
            break
        prev = cur
    if tails:
        edges = np.linspace(math.log(f_lo), math.log(f_hi), panels + 1)
        f_first = np.exp(edges[0] + 0.5 * (edges[1] - edges[0]) * (x_nodes[:2] + 1))
        f_last = np.exp(edges[-2] + 0.5 * (edges[-1] - edges[-2]) * (x_nodes[-2:] + 1))
        for n in names:
            lo_g, hi_g = ends[n]
            with np.errstate(all="ignore"):
                p_lo = np.log(lo_g[..., 1] / lo_g[..., 0]) / math.log(f_first[1] / f_first[0])
                p_hi = np.log(hi_g[..., 1] / hi_g[..., 0]) / math.log(f_last[1] / f_last[0])
                t_lo = np.where(p_lo > -1, lo_g[..., 0] * f_first[0] / (p_lo + 1), np.inf)
                t_hi = np.where(p_hi < -1, hi_g[..., 1] * f_last[1] / (-p_hi - 1), np.inf)
                tail = t_lo + t_hi
                cur[n] = cur[n] + tail
                # an infinite value is exact (a divergent tail), so it adds no error
                rel = np.where(np.isfinite(cur[n]), tail / cur[n], 0.0)
            err[n] = err[n] + float(np.nanmax(rel)) if np.size(rel) else err[n]
    return cur, err
