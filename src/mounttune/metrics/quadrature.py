"""Variances under band-limited or w ≠ 2 road spectra by Gauss–Legendre quadrature with an error bound."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from ..models.quarter import QuarterCar
from ..road.spectrum import RoadSpectrum
from .comfort import WK_OUTPUT, WK_SOURCE, wk_polynomials
from .exact import hurwitz, regular, steady_or_unbounded
from .selection import select_outputs, with_frequency_axis

__all__ = ["QUADRATURE", "quadrature_variance"]

QUADRATURE = "quadrature"


def quadrature_variance(
    car: QuarterCar, spectrum: RoadSpectrum, names: Sequence[str], rtol: float
) -> tuple[dict[str, NDArray[np.float64]], dict[str, float]]:
    """∫ |H(j2πf)|² Gq(f) df by Gauss–Legendre on log-f panels, doubling until converged.

    Returns the variances (SI units², batch shape) and per output the relative error bound (the
    largest over the stable designs). An unstable design has no stationary response: its variance
    is ``inf`` although the integrand over a finite band is finite; a design that cannot be
    computed (:func:`mounttune.metrics.exact.regular`) is NaN. Both are decided per design by the
    Routh test on the transfer denominator (:func:`mounttune.metrics.exact.hurwitz`) and take no
    part in the convergence test.
    """
    f_lo, f_hi = spectrum.frequency_band
    tails = not math.isfinite(f_hi)
    if tails:
        f_lo, f_hi = 1e-3, 1e3
    big = with_frequency_axis(car)
    outs, tr = select_outputs(big, names)
    den_coefs = tr.den.dense()[..., 0, :]  # batch + (n+1,): the frequency axis has length 1
    good = regular(den_coefs) & hurwitz(den_coefs)

    def rel_change(cur: NDArray[np.float64], prev: NDArray[np.float64]) -> float:
        with np.errstate(all="ignore"):
            r = np.abs(cur - prev) / np.abs(cur)
        r = np.broadcast_to(r, good.shape)[good]
        r = r[~np.isnan(r)]
        return float(np.max(r)) if r.size else 0.0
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
        err = {n: rel_change(cur[n], prev[n]) for n in names}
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
                rel = np.broadcast_to(np.where(np.isfinite(cur[n]), tail / cur[n], 0.0), good.shape)[good]
            rel = rel[~np.isnan(rel)]
            err[n] = err[n] + (float(np.max(rel)) if rel.size else 0.0)
    return {n: steady_or_unbounded(v, den_coefs) for n, v in cur.items()}, err
